"""rsl-rl PPO training of a batched bfc env, with bfc's run directory and safe checkpoints.

rsl-rl's own runner trains; bfc adds what it lacks (STYLE.md): checkpoints written atomically and
loaded with ``torch.load(weights_only=True)``, the config handed over as a deep copy (the runner
consumes it), and every finished episode's barrier terms in ``episodes.jsonl``. Under torchrun
(``bfc train --gpus K``) it runs as one of K ranks of rsl-rl's own multi-GPU training, with a gloo
backend added for CPU ranks (:mod:`bfc.train.distributed`).
"""

from __future__ import annotations

import copy
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from bfc import __version__
from bfc.compiler.compile import CompiledSpec
from bfc.errors import BfcSpecError
from bfc.store.atomic import durable_save
from bfc.store.rundir import RunDir
from bfc.train import distributed
from bfc.train.config import TrainerSpec
from bfc.train.deadline import Deadline, DeadlineReached
from bfc.train.distributed import World

__all__ = ["DEFAULT_RSL_RL_CFG", "rsl_rl_config", "train_rsl_rl"]

DEFAULT_RSL_RL_CFG: dict[str, Any] = {
    # legged_gym / Isaac Lab rough-terrain PPO defaults (rsl-rl 5.x layout).
    "num_steps_per_env": 24,
    "save_interval": 10**9,  # bfc writes the checkpoints itself
    "obs_groups": {"actor": ["policy"], "critic": ["policy"]},
    "actor": {
        "class_name": "MLPModel",
        "hidden_dims": [512, 256, 128],
        "activation": "elu",
        "obs_normalization": True,
        "distribution_cfg": {"class_name": "GaussianDistribution", "init_std": 1.0},
    },
    "critic": {
        "class_name": "MLPModel",
        "hidden_dims": [512, 256, 128],
        "activation": "elu",
        "obs_normalization": True,
    },
    "algorithm": {
        "class_name": "PPO",
        "num_learning_epochs": 5,
        "num_mini_batches": 4,
        "clip_param": 0.2,
        "gamma": 0.99,
        "lam": 0.95,
        "value_loss_coef": 1.0,
        "entropy_coef": 0.01,
        "learning_rate": 1.0e-3,
        "max_grad_norm": 1.0,
        "schedule": "adaptive",
        "desired_kl": 0.01,
    },
}


def _merge(base: dict[str, Any], override: dict[str, Any]) -> dict[str, Any]:
    merged = copy.deepcopy(base)
    for key, value in override.items():
        merged[key] = (
            _merge(merged[key], value) if isinstance(value, dict) and isinstance(merged.get(key), dict) else value
        )
    return merged


def _imported_names(cfg: Any, path: str = "trainer.hyperparameters") -> list[tuple[str, str]]:
    """Every ``class_name`` (and logger name) of an rsl-rl cfg that rsl-rl would import from a module.

    rsl-rl resolves a bare name (``PPO``, ``MLPModel``) inside its own package, but ``"module:Attr"`` and
    ``"module.path.Class"`` by importing the module: code named by the file.
    """
    found = []
    if isinstance(cfg, dict):
        for key, value in cfg.items():
            where = f"{path}.{key}"
            if key in {"class_name", "logger"} and isinstance(value, str) and (":" in value or "." in value):
                found.append((where, value))
            else:
                found += _imported_names(value, where)
    elif isinstance(cfg, list):
        for i, value in enumerate(cfg):
            found += _imported_names(value, f"{path}.{i}")
    return found


def rsl_rl_config(trainer: TrainerSpec, file: str | Path | None = None) -> dict[str, Any]:
    """The rsl-rl train config: :data:`DEFAULT_RSL_RL_CFG` deep-merged with the spec's hyperparameters.

    Raises:
        BfcSpecError: A ``class_name`` names a module to import and imports from files are not allowed
            (``bfc --allow-imports``).
    """
    from bfc.trust import imports_allowed

    cfg = _merge(DEFAULT_RSL_RL_CFG, dict(trainer.hyperparameters))
    imported = _imported_names(trainer.hyperparameters)
    if imported and not imports_allowed():
        from bfc.errors import BfcSpecError

        where, name = imported[0]
        raise BfcSpecError(
            f"{name!r} would be imported from a module, running code named by the file; rsl-rl's own classes are "
            "named without a module (PPO, MLPModel, GaussianDistribution)",
            file=file,
            field=where,
            fix="use a class of rsl-rl by its bare name, or run `bfc --allow-imports train ...` if you trust the file",
        )
    return cfg


def _check_obs_groups(obs_groups: dict[str, list[str]], available: tuple[str, ...], spec: Path) -> None:
    """Every group the config's observation sets name must be one the env provides (rsl-rl raises otherwise).

    Raises:
        BfcSpecError: A set names a group the env lacks, or the actor reads a privileged group.
    """
    field = "trainer.hyperparameters.obs_groups"
    for obs_set, groups in obs_groups.items():
        missing = [g for g in groups if g not in available]
        if missing:
            raise BfcSpecError(
                f"{obs_set} reads observation group(s) {missing}, and this env provides {list(available)}",
                file=spec,
                field=f"{field}.{obs_set}",
                fix=f"use groups from {list(available)}",
            )
    if obs_groups.get("actor", ["policy"]) != ["policy"]:
        raise BfcSpecError(
            f"the actor reads {obs_groups['actor']}: a deployed policy can only be fed the 'policy' group",
            file=spec,
            field=f"{field}.actor",
            fix="set actor: [policy]; give privileged groups to the critic only",
        )


def _save_checkpoint(runner: Any, path: Path, extra: dict[str, Any]) -> None:  # OnPolicyRunner
    """Write the runner's state durably (temp file, fsync, rename; see :func:`bfc.store.atomic.durable_save`).

    Raises:
        BfcError: The disk is full (or another OSError); no temp file is left.
    """
    import torch

    state = runner.alg.save() | {"iter": runner.current_learning_iteration} | extra

    def save(tmp: Path) -> None:
        # Through a Python file: torch.save(path) reports a failed write as a RuntimeError, this as the OSError.
        with tmp.open("wb") as f:
            torch.save(state, f)

    durable_save(path, save)


def train_rsl_rl(
    compiled: CompiledSpec,
    trainer: TrainerSpec,
    run: RunDir,
    shaping: bool,
    seed: int,
    timesteps: int,
    deadline: Deadline | None = None,
) -> Path:
    """Train (or resume) rsl-rl PPO into ``run``; return the final checkpoint's path.

    Under torchrun (``bfc train --gpus K``, see :mod:`bfc.train.distributed`) this is one of K ranks, each with
    ``trainer.num_envs // K`` envs, seeded with ``seed + rank`` (Isaac Lab's convention: different data per
    rank, one policy kept in sync by rsl-rl's own broadcast and all-reduces). ``timesteps`` and the checkpoint
    steps count the envs of every rank, so a budget means the same with or without ``--gpus``. Only rank 0
    writes into ``run``; the other ranks' finished episodes reach its ``episodes.jsonl`` (tagged ``rank``)
    at every checkpoint, gathered where all ranks meet anyway: after each ``learn()`` chunk.

    Raises:
        DeadlineReached: ``deadline`` came first; a checkpoint of the last whole iteration was written.
    """
    import torch
    from rsl_rl.runners import OnPolicyRunner

    from bfc.inject.factory import make_rsl_rl_env

    world = World.from_env()
    num_envs = distributed.envs_per_rank(trainer.num_envs, world.size, compiled.loaded.path)
    device = distributed.rank_device(trainer.device, world)
    if world.distributed:
        distributed.exit_with_launcher()
    torch.manual_seed(seed + world.rank)
    if device == "cpu":
        torch.set_num_threads(1)  # runs share the cores with each other and with the physics threads
    cfg = rsl_rl_config(trainer, compiled.loaded.path)
    steps_per_iteration = trainer.num_envs * cfg["num_steps_per_env"]  # all ranks' envs together
    iterations = max(1, -(-timesteps // steps_per_iteration))
    every = max(1, trainer.checkpoint_every // steps_per_iteration)
    pending: list[dict[str, Any]] = []  # a rank's finished episodes since the last gather

    def sink(rows: list[dict[str, Any]]) -> None:
        now = time.time()
        rows = [row | {"wall_time": now} for row in rows]
        if world.distributed:
            pending.extend(rows)  # no collective here: it runs inside the rollout, at different steps per rank
        else:
            run.append_episodes(rows)

    def gather_episodes() -> None:
        """Every rank's pending rows into rank 0's episodes.jsonl (a collective: all ranks call it together)."""
        if not world.distributed:
            return
        # The ranks step in lockstep with equal env counts, so a rank's own step count times K is the global one.
        rows = [row | {"timesteps": row["timesteps"] * world.size, "rank": world.rank} for row in pending]
        pending.clear()
        gathered = distributed.gather_to_main(rows, world)
        if gathered is not None:
            run.append_episodes(
                sorted((r for ranks in gathered for r in ranks), key=lambda r: (r["timesteps"], r["rank"]))
            )

    class Runner(OnPolicyRunner):
        """rsl-rl's runner, minus its own checkpoint files, and with a CPU (gloo) path for multi-process runs."""

        def save(self, path: str, infos: dict | None = None) -> None:
            """Do nothing: bfc writes checkpoints itself, atomically, into checkpoints/."""

        def _configure_multi_gpu(self) -> None:
            """rsl-rl's own on CUDA (NCCL); on the CPU the same fields, with gloo (rsl-rl hard-codes NCCL)."""
            if not world.distributed or str(self.device).startswith("cuda"):
                super()._configure_multi_gpu()
                return
            self.gpu_world_size, self.is_distributed = world.size, True
            self.gpu_local_rank, self.gpu_global_rank = world.local_rank, world.rank
            # PPO reads the ranks from here: it all-reduces gradients and KL, rank 0 broadcasts the learning rate.
            self.cfg["multi_gpu"] = {
                "global_rank": world.rank,
                "local_rank": world.local_rank,
                "world_size": world.size,
            }
            distributed.init_cpu_process_group(world)

    env = make_rsl_rl_env(compiled, shaping=shaping, num_envs=num_envs, device=device)
    _check_obs_groups(cfg["obs_groups"], env.groups, compiled.loaded.path)
    if world.distributed:
        # Every rank's env starts from its own seed (the envs seed their generator with 0 when built).
        env.env.reset(seed=seed + world.rank)
        env.reset()
    env.episode_sink = sink
    log_dir = str(run.tensorboard) if world.is_main else None  # rsl-rl logs from rank 0 only, too
    try:
        runner = Runner(env, copy.deepcopy(cfg), log_dir=log_dir, device=device)  # joins the other ranks
        evaluator = _PeriodicEval(compiled, trainer, shaping, run, device) if world.is_main else None
        return _learn(
            runner, env, compiled, run, world, device, iterations, every, steps_per_iteration, gather_episodes,
            evaluator, deadline,
        )  # fmt: skip
    finally:
        distributed.shutdown()


class _PeriodicEval:
    """Deterministic episodes of the current policy every ``trainer.eval_every`` steps, into evals.jsonl.

    Runs on rank 0 only, on its own env in evaluation mode (``trainer.eval_episodes`` envs, one episode each,
    the same seeds every time), so training envs and their episode bookkeeping are untouched.
    """

    def __init__(self, compiled: CompiledSpec, trainer: TrainerSpec, shaping: bool, run: RunDir, device: str) -> None:
        self.compiled, self.trainer, self.shaping, self.run, self.device = compiled, trainer, shaping, run, device
        self.every = trainer.eval_every
        self.next_step: int | None = None
        self.env: Any = None

    def iterations_to_next(self, done: int, steps_per_iteration: int) -> int:
        """Iterations until the step count reaches the next multiple of ``eval_every`` (huge when never)."""
        if self.every is None:
            return 1 << 62
        step = done * steps_per_iteration
        if self.next_step is None:
            self.next_step = (step // self.every + 1) * self.every
        return max(1, -(-(self.next_step - step) // steps_per_iteration))

    def due(self, step: int) -> bool:
        """Whether ``step`` reached the next multiple of ``eval_every`` (then the one after becomes next)."""
        if self.next_step is None or step < self.next_step:
            return False
        self.next_step = (step // self.every + 1) * self.every
        return True

    def __call__(self, runner: Any, step: int) -> None:  # OnPolicyRunner
        """Evaluate the runner's current policy and append the rows (then put the policy back in train mode)."""
        from bfc.envs.registry import make_eval_batched_env
        from bfc.inject.rsl_rl import RslRlVecEnv, run_policy_episodes
        from bfc.metrics.episode import EVAL_SEED  # the seeds of SB3's periodic evaluations too

        if self.env is None:
            env_spec = self.compiled.resolved.env
            batched = make_eval_batched_env(env_spec, num_envs=self.trainer.eval_episodes, device=self.device)
            self.env = RslRlVecEnv(batched, self.compiled.barrier, shaping=self.shaping)
        policy = runner.get_inference_policy(device=self.device)
        now = time.time()
        rows = run_policy_episodes(self.env, policy, EVAL_SEED)
        runner.alg.train_mode()
        self.run.append_evals(
            [r | {"timesteps": step, "wall_time": now, "episode": r["env"], "seed": EVAL_SEED} for r in rows]
        )


def _learn(
    runner: Any,  # OnPolicyRunner
    env: Any,  # RslRlVecEnv
    compiled: CompiledSpec,
    run: RunDir,
    world: World,
    device: str,
    iterations: int,
    every: int,
    steps_per_iteration: int,
    gather_episodes: Callable[[], None],
    evaluator: _PeriodicEval | None = None,
    deadline: Deadline | None = None,
) -> Path:
    """The checkpointed learn loop of :func:`train_rsl_rl` (every rank runs it; rank 0 writes).

    With a ``deadline``, each ``learn()`` chunk is cut to the iterations that end before it, at the seconds an
    iteration has taken so far in this process (the first chunk, one iteration, measures it); when none fits,
    the last whole iteration is checkpointed and :class:`DeadlineReached` raised. Rank 0 decides for every rank.
    """
    import torch

    deadline = deadline or Deadline()
    devices = distributed.gather_to_main(device, world)
    if world.is_main:
        run.update_info(world_size=world.size, envs_per_rank=env.num_envs, devices=devices)
    extra = {"bfc_version": __version__, "spec_hash": compiled.resolved.content_hash()}
    done = 0  # completed iterations; rsl-rl leaves current_learning_iteration at the last index, not the count
    # Rank 0 picks the checkpoint and every rank loads that same file (learn() broadcasts rank 0's weights too).
    # The newest intact checkpoint: corrupt newer ones are set aside with a warning (RunDir.resume_checkpoint).
    latest = distributed.broadcast_from_main(run.resume_checkpoint() if world.is_main else None, world)
    if latest is not None:
        step, path = latest
        state = torch.load(path, weights_only=True, map_location=device)
        runner.alg.load(state, None, True)
        done = int(state["iterations_done"])
        env.total_steps = step // world.size  # the env counts its own rank's steps
        if world.is_main:
            run.truncate_episodes(step)
    elif world.is_main:
        # The rows and curves of an attempt stopped before its first checkpoint: trained again. Before the first
        # learn(), where rsl-rl's logger opens its event file.
        run.start_over()
    saved = done  # the iterations of the newest checkpoint on disk
    accounted = time.time()

    def checkpoint() -> None:
        nonlocal accounted, saved
        gather_episodes()  # before the checkpoint, so a resume from it keeps exactly the rows up to it
        step = done * steps_per_iteration
        if world.is_main:
            state = extra | {"timesteps": step, "iterations_done": done}
            run.unseal_checkpoint(step)
            _save_checkpoint(runner, run.checkpoint_path(step, suffix=".pt"), state)
            run.seal_checkpoint(step, [run.checkpoint_path(step, suffix=".pt")])  # last: a resume trusts the hashes
            run.prune_checkpoints(keep=2)
            run.write_csv()
            run.update_info(timesteps_done=step, status="running")
            run.add_wall_time(time.time() - accounted)
        accounted = time.time()
        saved = done

    timed_iterations, timed_seconds = 0, 0.0  # this process's iterations (learning and evaluation) and their time
    while done < iterations:
        chunk = min(every - done % every, iterations - done)
        if evaluator is not None:
            chunk = min(chunk, evaluator.iterations_to_next(done, steps_per_iteration))
        if deadline.active:
            each = timed_seconds / timed_iterations if timed_iterations else None
            fit = distributed.broadcast_from_main(deadline.fits(each), world)  # one decision for every rank
            if fit == 0:
                if saved != done:
                    checkpoint()
                raise DeadlineReached(done * steps_per_iteration)
            chunk = min(chunk, fit)
        started = time.time()
        runner.current_learning_iteration = done
        runner.learn(chunk, init_at_random_ep_len=done == 0)
        done += chunk
        step = done * steps_per_iteration
        if evaluator is not None and evaluator.due(step):
            evaluator(runner, step)
        timed_iterations, timed_seconds = timed_iterations + chunk, timed_seconds + time.time() - started
        if done % every and done < iterations:
            continue  # an evaluation (or a deadline) stop between checkpoints
        checkpoint()
    if world.distributed:
        # Each rank hashes its own live model: equal digests prove the all-reduces kept the ranks in sync.
        digests = distributed.gather_to_main(distributed.model_digest(runner.alg.save()), world)
        if world.is_main:
            run.update_info(rank_model_digests=digests, ranks_in_sync=len(set(digests or [])) == 1)
    final = run.root / "final" / "model.pt"
    if world.is_main:
        _save_checkpoint(runner, final, extra | {"timesteps": done * steps_per_iteration, "iterations_done": done})
        run.write_csv()
        run.add_wall_time(time.time() - accounted)
    return final
