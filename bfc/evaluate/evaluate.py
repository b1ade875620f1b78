"""``bfc evaluate RUN``: deterministic rollouts of a trained policy, with the paper's metrics per episode.

Writes ``<run>/eval/episodes.csv`` and ``<run>/eval/summary.json``:

    {"episodes": K, "seed": s, "model": "final/model.zip", "model_sha256": "<SHA-256 of that file>",
     "mean": {metric: mean over episodes}, "std": {...}, "per_episode": [row, ...],
     "stabilise": {...},          # CartPole only: energy to stabilise vs initial angle
     "tracking": {...}}           # Go1 velocity only: tracking at fixed commands (bfc.evaluate.tracking)

Episodes use seeds ``seed, seed + 1, ...`` (default 10_000, away from the training seeds); the env is
built from the run's lock file, so evaluation needs neither the original spec nor its robot files. The policy
runs on one torch thread: the float sums of a forward pass depend on the thread count, a long rollout carries
the last bit into another trajectory, and one thread is what training used, so the same machine gives the same
summary whichever process (``bfc evaluate``, ``bfc compare``) evaluates.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from bfc.compiler.compile import compile_barrier
from bfc.compiler.lock import read_lock
from bfc.errors import BfcError
from bfc.metrics.episode import run_episodes
from bfc.store.atomic import write_json_atomic
from bfc.store.rundir import RunDir, file_sha256

__all__ = ["STABILISE_ANGLES", "energy_to_stabilise", "evaluate_run", "load_sb3_policy", "stabilise_protocol"]

STABILISE_ANGLES = tuple(float(a) for a in np.round(np.linspace(-0.18, 0.18, 13), 4))
"""Initial pole angles (rad) of the CartPole energy-to-stabilise curve (inside the +/- 0.2095 failure angle)."""


def load_sb3_policy(run: RunDir, env: Any) -> tuple[Any, Path]:  # an SB3 model, a gymnasium.Env
    """Load the run's final policy (or its latest checkpoint) from its weights only (no unpickling).

    The policy is rebuilt around ``env`` from the trainer section run.json records
    (:func:`bfc.train.sb3_weights.load_sb3_weights`).
    """
    info = run.read_info()
    algo = info["trainer"]["algo"]
    path = run.final_model if run.final_model.is_file() else None
    if path is None:
        latest = run.latest_checkpoint()
        if latest is None:
            raise BfcError("the run has no final model and no checkpoint", file=run.root, fix="train it first")
        path = latest[1]
    if not algo.startswith("sb3."):
        raise BfcError(f"bfc evaluate supports SB3 runs; this run used {algo}", file=run.root, field="trainer.algo")
    from bfc.train.sb3_weights import load_sb3_weights

    trainer = info["trainer"]
    model = load_sb3_weights(path, algo, env, trainer.get("policy_kwargs"), trainer.get("hyperparameters"))
    return model, path


def _env(run: RunDir) -> tuple[Any, Any]:
    from bfc.compiler.env_info import make_gym_env
    from bfc.inject.gym import BarrierReward
    from bfc.metrics.episode import EpisodeMetrics

    info = run.read_info()
    resolved = read_lock(run.lock)
    barrier = compile_barrier(resolved)
    env = EpisodeMetrics(BarrierReward(make_gym_env(resolved.env), barrier, shaping=info["shaping"]), barrier)
    return env, barrier


def _summarise(rows: list[dict[str, Any]]) -> tuple[dict[str, float], dict[str, float]]:
    mean, std = {}, {}
    for key in rows[0]:
        values = np.asarray([r.get(key) for r in rows if r.get(key) is not None], dtype=np.float64)
        values = values[np.isfinite(values)]
        mean[key] = float(values.mean()) if values.size else None
        std[key] = float(values.std()) if values.size else None
    return mean, std


def stabilise_protocol(env: Any) -> dict[str, Any] | None:  # a gymnasium.Env
    """The energy-to-stabilise protocol of a CartPole env (None for other envs).

    An env declares its own with a ``bfc_stabilise_protocol`` dict (``bfc/CartPoleContinuous-v0``: -40° to
    +40°); Gymnasium's CartPole gets :data:`STABILISE_ANGLES` and the default tolerances.
    """
    unwrapped = env.unwrapped
    own = getattr(unwrapped, "bfc_stabilise_protocol", None)
    if own is not None:
        return dict(own)
    return {} if type(unwrapped).__name__ == "CartPoleEnv" else None


def energy_to_stabilise(
    model: Any,  # anything with predict(obs, deterministic=True)
    env: Any,  # a CartPole env wrapped by EpisodeMetrics
    angles: tuple[float, ...] = STABILISE_ANGLES,
    angle_tol: float = 0.05,
    rate_tol: float = 0.5,
    hold_steps: int = 25,
    max_steps: int = 500,
) -> dict[str, list]:
    """CartPole: energy the policy spends until the pole is stabilised, from each initial angle.

    Stabilised: ``|theta| < angle_tol`` and ``|theta_dot| < rate_tol`` for ``hold_steps`` consecutive steps;
    the energy to stabilise is summed up to the first of those steps. Every start then runs on to
    ``max_steps`` (or a fall), because a policy can keep the pole up without meeting the tolerances (a
    continuous CartPole's TD3 policy wobbles a few degrees with a rate near 1 rad/s): such a start is
    ``recovered`` (still up after ``max_steps``, i.e. no termination) but not stabilised, and
    ``energy_abs_window`` (the whole window's ``sum |F dx|``) compares energies of policies over the same
    horizon. A start that falls is not recovered (even if it stabilised before), and its window energy is
    what it spent until the fall.

    Returns:
        Lists, one entry per angle: ``angles``, ``energy`` (sum of the meter's work until stabilised, or over
        the window for a start that never is), ``energy_abs`` (its ``|.|``), ``steps`` (to stabilise, or run),
        ``stabilised``, ``recovered`` and ``energy_abs_window``.
    """
    meter = env.meter
    keys = ("angles", "energy", "energy_abs", "steps", "stabilised", "recovered", "energy_abs_window")
    out: dict[str, list] = {key: [] for key in keys}
    for angle in angles:
        env.reset(seed=0)
        cartpole = env.unwrapped
        cartpole.state = np.array([0.0, 0.0, angle, 0.0])
        obs = np.asarray(cartpole.state, dtype=np.float32)
        energy = energy_abs = 0.0
        calm, fell, step, truncated = 0, False, 0, False
        first_calm_energy = (0.0, 0.0, 0)
        at_stabilised: tuple[float, float, int] | None = None
        while step < max_steps and not (fell or truncated):
            action, _ = model.predict(obs, deterministic=True)
            meter.before()
            obs, _, terminated, truncated, _ = env.step(action)
            work, work_abs = meter.after(action)
            energy += work
            energy_abs += work_abs
            step += 1
            fell = bool(terminated)  # truncation (the env's time limit) is the end of the window, not a fall
            if at_stabilised is not None:
                continue
            if abs(obs[2]) < angle_tol and abs(obs[3]) < rate_tol:
                if calm == 0:
                    first_calm_energy = (energy, energy_abs, step)
                calm += 1
                if calm >= hold_steps:
                    at_stabilised = first_calm_energy
            else:
                calm = 0
        e, e_abs, n = at_stabilised if at_stabilised is not None else (energy, energy_abs, step)
        row = (angle, e, e_abs, n, at_stabilised is not None, not fell, energy_abs)
        for key, value in zip(keys, row, strict=True):
            out[key].append(value)
    return out


@contextmanager
def one_torch_thread() -> Iterator[None]:
    """Run the block with torch's intra-op pool at one thread (as training), then restore the caller's count."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def evaluate_run(
    run_dir: str | Path, episodes: int | None = None, seed: int = 10_000, backend: str | None = None
) -> dict[str, Any]:
    """Roll out the run's policy deterministically and write ``eval/summary.json`` and ``eval/episodes.csv``.

    Args:
        run_dir: A run directory written by ``bfc train``.
        episodes: Episodes (default: the trainer section's ``eval_episodes``).
        seed: Seed of the first episode.
        backend: Physics backend replacing the run's (batched Go1 runs only: ``mujoco`` or ``warp``).

    Raises:
        BfcError: Not a run directory, no policy in it, or ``backend`` for a run whose env has a single one.
    """
    with one_torch_thread():
        return _evaluate(RunDir(Path(run_dir)), episodes, seed, backend)


def _evaluate(run: RunDir, episodes: int | None, seed: int, backend: str | None) -> dict[str, Any]:
    info = run.read_info()
    episodes = episodes or int(info["trainer"].get("eval_episodes", 5))
    if info["trainer"]["algo"].startswith("rsl_rl."):
        from bfc.evaluate.batched import evaluate_batched

        rows, model_name, sections = evaluate_batched(run, episodes, seed, backend=backend)
        physics = {"physics_backend": backend} if backend else {}
        return _write_summary(run, rows, episodes, seed, model_name, extra=physics | sections)
    if backend is not None:
        raise BfcError(
            f"--backend {backend} applies to batched bfc envs (rsl-rl runs); {info['env_id']} has its own physics",
            file=run.root,
            field="--backend",
            fix="drop --backend for this run",
        )
    env, _ = _env(run)
    model, model_path = load_sb3_policy(run, env)
    extra: dict[str, Any] = {}
    try:
        rows = run_episodes(model, env, episodes, seed)
        protocol = stabilise_protocol(env)
        if protocol is not None:
            extra["stabilise"] = energy_to_stabilise(model, env, **protocol)
    finally:
        env.close()
    return _write_summary(run, rows, episodes, seed, str(model_path.relative_to(run.root)), extra)


def _write_summary(
    run: RunDir, rows: list[dict[str, Any]], episodes: int, seed: int, model: str, extra: dict[str, Any]
) -> dict[str, Any]:
    """Write ``eval/summary.json`` and ``eval/episodes.csv``; return the summary."""
    if not rows:
        raise BfcError("no evaluation episode finished", file=run.root, fix="check the env's episode length")
    mean, std = _summarise(rows)
    summary: dict[str, Any] = {
        "episodes": episodes,
        "seed": seed,
        "model": model,
        "model_sha256": file_sha256(run.root / model),  # RunDir.eval_is_stale compares it with the final policy
        "mean": mean,
        "std": std,
        "per_episode": [{k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in r.items()}
                        for r in rows],
    } | extra  # fmt: skip
    eval_dir = run.root / "eval"
    eval_dir.mkdir(exist_ok=True)
    write_json_atomic(eval_dir / "summary.json", summary)
    with (eval_dir / "episodes.csv").open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return summary
