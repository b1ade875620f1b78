"""``bfc train``: one training run of a spec (or of one of its variants) into a run directory."""

from __future__ import annotations

import contextlib
import re
import time
from pathlib import Path

from bfc import __version__
from bfc.compiler.compile import CompiledSpec, compile_spec
from bfc.compiler.lock import read_lock
from bfc.errors import BfcError
from bfc.spec.load import LoadedSpec, load_spec, override_section
from bfc.store.atomic import atomic_write_text, write_json_atomic
from bfc.store.rundir import RunDir, package_versions
from bfc.train.config import TrainerSpec
from bfc.train.config_check import parse_trainer
from bfc.train.deadline import Deadline, DeadlineReached, format_stop_at
from bfc.train.distributed import LaunchFailedError, World, check_world, in_worker, launch
from bfc.train.variants import Variant, make_variant

__all__ = ["default_run_dir", "train"]


def default_run_dir(env_id: str, spec_path: Path, variant: str, seed: int) -> Path:
    """``runs/{env}__{spec}__{variant}__s{seed}__{time}`` (cleanrl-style run identity)."""
    env = re.sub(r"[^A-Za-z0-9_.-]+", "-", env_id)
    return Path("runs") / f"{env}__{spec_path.stem}__{variant}__s{seed}__{time.strftime('%Y%m%d-%H%M%S')}"


def train(
    spec: str | Path,
    *,
    shaping: bool | None = None,
    variant: str | None = None,
    seed: int | None = None,
    timesteps: int | None = None,
    out: str | Path | None = None,
    resume: bool = False,
    gpus: int = 1,
    backend: str | None = None,
    device: str | None = None,
    stop_at: float | None = None,
) -> RunDir:
    """Train the spec's trainer on the spec's env, shaped or vanilla, into a run directory.

    The process that writes the run directory (rank 0) holds its lock (:meth:`RunDir.hold`) from the checks to
    the end, so a second ``bfc train`` into the same directory is refused instead of mixing its rows in.

    Args:
        spec: Spec path (its ``trainer:`` section says how to train).
        shaping: Add the barrier reward (None: as the spec's ``shaping:`` says; ignored when ``variant`` is given).
        variant: ``vanilla`` | ``quadratic`` | ``exponential`` | ``spec`` (see :mod:`bfc.train.variants`).
        seed: Seed (default: the trainer section's).
        timesteps: Budget (default: the trainer section's).
        out: Run directory (default: ``runs/<identity>``).
        resume: Continue the run in ``out`` from its last checkpoint.
        gpus: Ranks of an rsl-rl training (:mod:`bfc.train.distributed`): above 1, outside a torchrun worker,
            this re-launches ``bfc train`` under torchrun on that many ranks and waits; inside a worker, the
            ranks come from torchrun (``WORLD_SIZE``) and only rank 0 writes the run directory.
        backend: Physics backend (``env.backend``: ``mujoco`` or ``warp``), replacing the spec's.
        device: Torch device of the policy (``trainer.device``: ``cpu``, ``cuda``, ``cuda:1``), replacing the
            spec's; with ``backend: warp`` the physics runs there too. Both overrides are written into the run
            directory's copy of the spec and into its lock.
        stop_at: Epoch seconds by which to checkpoint and stop (:mod:`bfc.train.deadline`); the run is then
            ``interrupted`` in run.json, and ``resume`` goes on from that checkpoint.

    Returns:
        The run directory.

    Raises:
        BfcError: Bad spec or trainer section, ``out`` holds another run and ``resume`` is not set, ``out`` is a
            directory that is not a run directory, another process is writing ``out``, or ``gpus`` does not fit
            the trainer (SB3, ``num_envs`` not divisible).
        LaunchFailedError: The torchrun re-launch exited with a non-zero code (:data:`EXIT_DEADLINE` when its
            ranks stopped for ``stop_at``).
        DeadlineReached: ``stop_at`` came before the budget's end (run.json says ``interrupted``; nothing was
            written when it had come before the training started).
    """
    loaded = load_spec(spec)
    if backend is not None:
        loaded = override_section(loaded, "env", backend=backend)
    if device is not None:
        loaded = override_section(loaded, "trainer", device=device)
    trainer = parse_trainer(loaded.spec.trainer, str(loaded.path))
    _check_device(trainer.device, loaded.path)
    if variant is None:
        variant = "spec" if (loaded.spec.shaping if shaping is None else shaping) else "vanilla"
    chosen: Variant = make_variant(loaded, variant)
    seed = trainer.seed if seed is None else seed
    timesteps = trainer.timesteps if timesteps is None else timesteps
    world = World.from_env()
    launcher = gpus > 1 and not in_worker()  # this process re-launches itself under torchrun, then waits
    if in_worker() and gpus not in (1, world.size):
        raise BfcError(
            f"--gpus {gpus} inside a torchrun worker of {world.size} rank(s)",
            field="--gpus",
            fix="let bfc launch torchrun (bfc train --gpus K), or pass the same --gpus as torchrun's --nproc_per_node",
        )
    world_size = gpus if launcher else world.size
    check_world(trainer.algo, trainer.device, trainer.num_envs, world_size, loaded.path)
    if world.distributed and out is None:
        raise BfcError(
            "under torchrun every rank needs the same run directory, and the default one has a time stamp",
            field="--out",
            fix="pass --out, or let bfc launch torchrun (bfc train --gpus K picks the directory once)",
        )
    compiled = compile_spec(chosen.loaded)
    run = RunDir(Path(out) if out else default_run_dir(compiled.resolved.env.id, Path(spec), chosen.name, seed))
    if world.is_main:
        run.check_usable()  # a user's own directory is refused before anything is written into it
    if launcher:
        # The checks run here once, so a user error is one message (exit 2), not one per rank; the workers' rank 0
        # takes the lock for the training itself.
        with run.hold():
            done = _already_done(run, world, compiled, seed, timesteps, resume)
        if done:
            return run
        args = _worker_args(spec, chosen.name, seed, timesteps, run.root, resume, gpus)
        args += (["--backend", backend] if backend else []) + (["--device", device] if device else [])
        args += ["--stop-at", format_stop_at(stop_at)] if stop_at is not None else []
        code = launch(gpus, args)
        if code != 0:
            raise LaunchFailedError(code)
        return run
    # Rank 0 alone writes the run directory, so it alone holds the lock; the other ranks only read run.json.
    with run.hold() if world.is_main else contextlib.nullcontext():
        if _already_done(run, world, compiled, seed, timesteps, resume):
            return run
        deadline = Deadline(stop_at)
        if deadline.reached() and not world.distributed:  # ranks agree on it in the learn loop (a collective)
            raise DeadlineReached(int(run.read_info().get("timesteps_done") or 0) if run.exists() else 0)
        if world.is_main:
            _open_run(run, world, loaded, chosen, compiled, trainer, seed, timesteps)
        try:
            if trainer.algo.startswith("sb3."):
                from bfc.train.sb3 import train_sb3

                final = train_sb3(compiled, trainer, run, chosen.shaping, seed, timesteps, deadline)
            else:
                from bfc.train.rsl_rl import train_rsl_rl

                final = train_rsl_rl(compiled, trainer, run, chosen.shaping, seed, timesteps, deadline)
        except DeadlineReached:
            if world.is_main:
                run.update_info(status="interrupted")  # what a killed run reads as, without the lost steps
            raise
        if world.is_main:
            info = run.read_info()  # the trainers add their wall time to run.json at every checkpoint
            run.update_info(
                status="finished",
                timesteps_done=max(int(info.get("timesteps_done", 0)), timesteps),
                final_model=str(final.relative_to(run.root)),
                final_sha256=run.final_policy_sha256(),  # what a later evaluation is checked against
                finished_at=time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            )
    return run


def _already_done(run: RunDir, world: World, compiled: CompiledSpec, seed: int, timesteps: int, resume: bool) -> bool:
    """Check an existing run against the request; True when it is finished with at least ``timesteps`` steps.

    Raises:
        BfcError: The directory holds a run and ``resume`` is not set, or the run has another spec or seed.
    """
    if not run.exists():
        return False
    info = run.read_info()  # its status checked against the files: a finished run without final policy resumes
    # Ranks other than 0 leave the checks to the launcher and to rank 0: rank 0 may have written this
    # run.json a moment ago. They only agree with rank 0 on whether the run is done already.
    if world.is_main and not resume:
        raise BfcError(
            f"the directory already holds a run ({info.get('status')}, {info.get('timesteps_done', 0)} steps)",
            file=run.root,
            field="--out",
            fix="pass --resume to continue it, or choose another --out",
        )
    if world.is_main and (info.get("seed") != seed or not _same_training(run, info, compiled)):
        raise BfcError(
            "--resume with a different spec or seed than the run was started with",
            file=run.root,
            fix="resume with the same spec, variant and seed, or start a new run",
        )
    return RunDir.is_done(info, timesteps)


def _same_training(run: RunDir, info: dict, compiled: CompiledSpec) -> bool:
    """Whether ``compiled`` trains what the run was started with.

    Equal hashes, or (for a spec whose text changed, e.g. an edited comment) a recorded ``lock.json`` whose resolved
    content equals this one apart from the spec text (:meth:`ResolvedSpec.trains_like`).
    """
    if info.get("spec_hash") == compiled.resolved.content_hash():
        return True
    if not run.lock.is_file():
        return False
    recorded = read_lock(run.lock)  # verified against its own hash: an edited lock is refused, not trusted
    return info.get("spec_hash") in recorded.accepted_hashes() and recorded.trains_like(compiled.resolved)


def _open_run(
    run: RunDir,
    world: World,
    loaded: LoadedSpec,
    chosen: Variant,
    compiled: CompiledSpec,
    trainer: TrainerSpec,
    seed: int,
    timesteps: int,
) -> None:
    """Mark a resumed run as running, or write a new run's spec.yaml, lock.json and run.json (rank 0 only)."""
    if run.exists():
        run.update_info(timesteps=timesteps, status="running", world_size=world.size)
        return
    atomic_write_text(run.spec, chosen.loaded.text)
    write_json_atomic(run.lock, compiled.resolved.lock())
    run.write_info(
        {
            "run_id": run.root.name,
            "bfc_version": __version__,
            "spec_file": str(loaded.path),
            "spec_hash": compiled.resolved.content_hash(),
            "env_id": compiled.resolved.env.id,
            "variant": chosen.name,
            "shaping": chosen.shaping,
            "seed": seed,
            "timesteps": timesteps,
            "trainer": trainer.model_dump(mode="json"),
            "versions": package_versions(),
            "started_at": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            "status": "running",
            "timesteps_done": 0,
            "world_size": world.size,
        }
    )


def _worker_args(
    spec: str | Path, variant: str, seed: int, timesteps: int, out: Path, resume: bool, gpus: int
) -> list[str]:
    """``bfc train`` arguments of the torchrun workers: everything resolved (variant, seed, budget, directory)."""
    args = [str(spec), "--variant", variant, "--seed", str(seed), "--timesteps", str(timesteps), "--out", str(out)]
    return args + ["--gpus", str(gpus)] + (["--resume"] if resume else [])


def _check_device(device: str, spec_file: Path | None) -> None:
    """Refuse a CUDA device on a machine without one before anything is written (torch would fail mid-start)."""
    if not device.startswith("cuda"):
        return
    import torch

    if not torch.cuda.is_available():
        raise BfcError(
            f"trainer.device is {device!r}, but torch sees no CUDA device here (torch {torch.__version__})",
            file=spec_file,
            field="trainer.device",
            fix="train with --device cpu here, or on a machine with a GPU and a CUDA build of torch",
        )
