"""Deterministic evaluation of an rsl-rl run on its batched env: ``K`` envs, one episode each, in parallel.

The env is built from the run's lock file in evaluation mode (``eval_mode=True`` where the env takes it:
domain randomisation, observation noise and pushes off), the policy is the actor's mean action, and
each env's first episode is one evaluation episode (rows as in training: returns, barrier terms, energy,
action change, violations).
"""

from __future__ import annotations

import copy
import inspect
from typing import Any

from bfc.compiler.compile import compile_barrier
from bfc.compiler.lock import read_lock
from bfc.errors import BfcError
from bfc.train.rundir import RunDir

__all__ = ["evaluate_batched"]


def _policy_path(run: RunDir) -> Any:  # noqa: ANN401 - a Path
    final = run.root / "final" / "model.pt"
    if final.is_file():
        return final
    latest = run.latest_checkpoint()
    if latest is None:
        raise BfcError("the run has no final model and no checkpoint", file=run.root, fix="train it first")
    return latest[1]


def evaluate_batched(
    run: RunDir, episodes: int, seed: int, backend: str | None = None
) -> tuple[list[dict[str, Any]], str]:
    """Roll out ``episodes`` envs of the run's batched env, one episode each.

    ``backend`` replaces the run's physics backend (``mujoco`` / ``warp``): e.g. a policy trained on the GPU
    with warp, evaluated on MuJoCo's CPU backend, which is faster on a CPU and a sim-to-sim check as well.

    Returns:
        The episode rows (env order) and the policy file used (relative to the run).
    """
    import torch
    from rsl_rl.runners import OnPolicyRunner

    from bfc.envs.registry import _BATCHED as registered  # noqa: N811 - the registry table
    from bfc.envs.registry import make_batched_env, resolve_entry_point
    from bfc.inject.rsl_rl import RslRlVecEnv
    from bfc.train.config import TrainerSpec
    from bfc.train.rsl_rl import rsl_rl_config

    info = run.read_info()
    resolved = read_lock(run.lock)
    barrier = compile_barrier(resolved)
    factory = resolve_entry_point(registered[resolved.env.id])
    extra = {"eval_mode": True} if "eval_mode" in inspect.signature(factory).parameters else {}
    env_spec = resolved.env if backend is None else resolved.env.model_copy(update={"backend": backend})
    batched = make_batched_env(env_spec, num_envs=episodes, **extra)
    rows: list[dict[str, Any]] = []
    seen: set[int] = set()

    def sink(finished: list[dict[str, Any]]) -> None:
        for row in finished:
            if row["env"] not in seen:
                seen.add(row["env"])
                rows.append(row)

    batched.reset(seed=seed)
    env = RslRlVecEnv(batched, barrier, shaping=bool(info["shaping"]), episode_sink=sink)
    trainer = TrainerSpec.model_validate(info["trainer"])
    runner = OnPolicyRunner(env, copy.deepcopy(rsl_rl_config(trainer)), log_dir=None, device="cpu")
    path = _policy_path(run)
    runner.alg.load(torch.load(path, weights_only=True, map_location="cpu"), None, True)
    policy = runner.get_inference_policy(device="cpu")
    obs = env.get_observations()
    with torch.inference_mode():
        for _ in range(int(batched.max_episode_length) + 1):
            obs, _, _, _ = env.step(policy(obs))
            if len(seen) == episodes:
                break
    close = getattr(batched, "close", None)
    if close is not None:
        close()
    rows.sort(key=lambda r: r["env"])
    return [{"episode": r["env"], "seed": seed} | r for r in rows], str(path.relative_to(run.root))
