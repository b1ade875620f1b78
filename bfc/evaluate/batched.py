"""Deterministic evaluation of an rsl-rl run on its batched env: ``K`` envs, one episode each, in parallel.

The env is built from the run's lock file in evaluation mode (``eval_mode=True`` where the env takes it:
domain randomisation, observation noise and pushes off), the policy is the actor's mean action, and
each env's first episode is one evaluation episode (rows as in training: returns, barrier terms, energy,
action change, violations).
"""

from __future__ import annotations

import contextlib
import copy
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from bfc.compiler.compile import compile_barrier
from bfc.compiler.lock import read_lock
from bfc.store.rundir import RunDir

__all__ = ["EVAL_LOG", "evaluate_batched", "load_rsl_rl_policy", "quiet_into"]

EVAL_LOG = Path("eval") / "eval.log"
"""Where, relative to the run, evaluation writes what rsl-rl prints (its model reprs, observation sets)."""


@contextlib.contextmanager
def quiet_into(log: Path) -> Iterator[None]:
    """Send what Python code prints to stdout into ``log`` (appended) instead of the terminal.

    rsl-rl prints its observation sets and both models' ``repr`` when an ``OnPolicyRunner`` is built: useful
    in a log, noise above ``bfc evaluate``'s table.
    """
    log.parent.mkdir(parents=True, exist_ok=True)
    with log.open("a", encoding="utf-8") as f, contextlib.redirect_stdout(f):
        yield


def load_rsl_rl_policy(info: dict[str, Any], env: Any, path: Path) -> Callable[[Any], Any]:
    """A run's rsl-rl inference policy (deterministic: the actor's mean) on ``env``, from weights only.

    rsl-rl prints its observation sets and models while its runner is built: wrap the call in
    :func:`quiet_into` (or another redirect) to keep them out of a command's output.

    Args:
        info: The run's run.json (its ``trainer`` section builds the runner).
        env: The :class:`bfc.inject.rsl_rl.RslRlVecEnv` the policy will act on.
        path: ``final/model.pt`` or a ``.pt`` checkpoint (:meth:`bfc.store.rundir.RunDir.rsl_rl_policy`).

    Returns:
        ``policy(obs) -> actions``, observations and actions ``[N, ...]`` tensors on the CPU.
    """
    import torch
    from rsl_rl.runners import OnPolicyRunner

    from bfc.train.config import TrainerSpec
    from bfc.train.rsl_rl import rsl_rl_config

    trainer = TrainerSpec.model_validate(info["trainer"])
    runner = OnPolicyRunner(env, copy.deepcopy(rsl_rl_config(trainer)), log_dir=None, device="cpu")
    runner.alg.load(torch.load(path, weights_only=True, map_location="cpu"), None, True)
    return runner.get_inference_policy(device="cpu")


def evaluate_batched(
    run: RunDir, episodes: int, seed: int, backend: str | None = None
) -> tuple[list[dict[str, Any]], str, dict[str, Any]]:
    """Roll out ``episodes`` envs of the run's batched env, one episode each.

    ``backend`` replaces the run's physics backend (``mujoco`` / ``warp``): e.g. a policy trained on the GPU
    with warp, evaluated on MuJoCo's CPU backend, which is faster on a CPU and a sim-to-sim check as well.
    An env that publishes a ``bfc_tracking_protocol`` (the three Go1 envs) is also run through it
    (:mod:`bfc.evaluate.tracking`), on a second env of one env per command.

    Returns:
        The episode rows (env order), the policy file used (relative to the run), and the summary's extra
        sections (``{"tracking": {...}}`` or ``{}``).
    """
    from bfc.envs.registry import make_eval_batched_env
    from bfc.inject.rsl_rl import RslRlVecEnv, run_policy_episodes

    info = run.read_info()
    resolved = read_lock(run.lock)
    barrier = compile_barrier(resolved)
    env_spec = resolved.env if backend is None else resolved.env.model_copy(update={"backend": backend})
    batched = make_eval_batched_env(env_spec, num_envs=episodes)
    env = RslRlVecEnv(batched, barrier, shaping=bool(info["shaping"]))
    path = run.rsl_rl_policy()
    with quiet_into(run.root / EVAL_LOG):
        print(f"== bfc evaluate: {path.relative_to(run.root)}, {episodes} episode(s), seed {seed}")
        policy = load_rsl_rl_policy(info, env, path)
    extra: dict[str, Any] = {}
    try:
        rows = run_policy_episodes(env, policy, seed)
        protocol = getattr(batched, "bfc_tracking_protocol", None)
        if protocol is not None:
            extra["tracking"] = _tracking(env_spec, barrier, policy, dict(protocol), seed)
    finally:
        _close(batched)
    return [{"episode": r["env"], "seed": seed} | r for r in rows], str(path.relative_to(run.root)), extra


def _close(batched: Any) -> None:
    close = getattr(batched, "close", None)
    if close is not None:
        close()


def _tracking(
    env_spec: Any, barrier: Any, policy: Callable[[Any], Any], protocol: dict[str, Any], seed: int
) -> dict[str, Any]:
    """The tracking protocol's summary section: the protocol itself and one row per command."""
    from bfc.envs.registry import make_eval_batched_env
    from bfc.evaluate.tracking import TrackingProtocol, run_tracking

    spec = TrackingProtocol(**protocol)
    batched = make_eval_batched_env(env_spec, num_envs=len(spec.commands), episode_length_s=spec.episode_length_s)
    try:
        rows = run_tracking(batched, barrier, policy, spec, seed)
        ranges = getattr(getattr(batched, "task", None), "command_ranges", None)
    finally:
        _close(batched)
    if ranges is not None:
        for row in rows:
            pairs = zip(row["command"], ranges, strict=True)
            row["inside_training_range"] = all(lo <= c <= hi for c, (lo, hi) in pairs)
    return {
        "quantity": spec.quantity,
        "unit": spec.unit,
        "settle_s": spec.settle_s,
        "duration_s": spec.duration_s,
        "tolerance": spec.tolerance,
        "rows": rows,
    }
