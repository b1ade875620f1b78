"""``bfc train``: one training run of a spec (or of one of its variants) into a run directory."""

from __future__ import annotations

import re
import time
from pathlib import Path

from bfc import __version__
from bfc.compiler.compile import compile_spec
from bfc.compiler.lock import write_json_atomic
from bfc.errors import BfcError
from bfc.spec.load import load_spec
from bfc.train.config import parse_trainer
from bfc.train.rundir import RunDir, atomic_write_text, package_versions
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
) -> RunDir:
    """Train the spec's trainer on the spec's env, shaped or vanilla, into a run directory.

    Args:
        spec: Spec path (its ``trainer:`` section says how to train).
        shaping: Add the barrier reward (None: as the spec's ``shaping:`` says; ignored when ``variant`` is given).
        variant: ``vanilla`` | ``quadratic`` | ``exponential`` | ``spec`` (see :mod:`bfc.train.variants`).
        seed: Seed (default: the trainer section's).
        timesteps: Budget (default: the trainer section's).
        out: Run directory (default: ``runs/<identity>``).
        resume: Continue the run in ``out`` from its last checkpoint.

    Returns:
        The run directory.

    Raises:
        BfcError: Bad spec or trainer section, or ``out`` holds another run and ``resume`` is not set.
    """
    loaded = load_spec(spec)
    trainer = parse_trainer(loaded.spec.trainer, str(loaded.path))
    if variant is None:
        variant = "spec" if (loaded.spec.shaping if shaping is None else shaping) else "vanilla"
    chosen: Variant = make_variant(loaded, variant)
    seed = trainer.seed if seed is None else seed
    timesteps = trainer.timesteps if timesteps is None else timesteps
    compiled = compile_spec(chosen.loaded)
    run = RunDir(Path(out) if out else default_run_dir(compiled.resolved.env.id, Path(spec), chosen.name, seed))

    if run.exists():
        info = run.read_info()
        if not resume:
            raise BfcError(
                f"the directory already holds a run ({info.get('status')}, {info.get('timesteps_done', 0)} steps)",
                file=run.root,
                field="--out",
                fix="pass --resume to continue it, or choose another --out",
            )
        if info.get("spec_hash") != compiled.resolved.content_hash() or info.get("seed") != seed:
            raise BfcError(
                "--resume with a different spec or seed than the run was started with",
                file=run.root,
                fix="resume with the same spec, variant and seed, or start a new run",
            )
        if info.get("status") == "finished" and info.get("timesteps_done", 0) >= timesteps:
            return run
        run.update_info(timesteps=timesteps, status="running")
    else:
        run.root.mkdir(parents=True, exist_ok=True)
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
            }
        )
    if trainer.algo.startswith("sb3."):
        from bfc.train.sb3 import train_sb3

        final = train_sb3(compiled, trainer, run, chosen.shaping, seed, timesteps)
    else:
        from bfc.train.rsl_rl import train_rsl_rl

        final = train_rsl_rl(compiled, trainer, run, chosen.shaping, seed, timesteps)
    info = run.read_info()  # the trainers add their wall time to run.json at every checkpoint
    run.update_info(
        status="finished",
        timesteps_done=max(int(info.get("timesteps_done", 0)), timesteps),
        final_model=str(final.relative_to(run.root)),
        finished_at=time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    )
    return run
