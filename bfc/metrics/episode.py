"""A Gymnasium wrapper that sums the paper's metrics over each episode and reports them at its end.

Put it outside :class:`bfc.inject.gym.BarrierReward` (it reads that wrapper's ``info`` keys). On the last
step of an episode ``info["bfc_episode"]`` holds one row of metrics (see :data:`EPISODE_FIELDS`);
the trainers write those rows to ``episodes.csv`` / ``episodes.jsonl``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from bfc.barrier.compiled import Barrier
from bfc.metrics.energy import energy_meter_for
from bfc.metrics.formulas import actuation_coefficient

__all__ = ["EPISODE_FIELDS", "EVAL_SEED", "EpisodeMetrics", "episode_row", "run_episodes"]

EPISODE_FIELDS = (
    "length",
    "return_shaped",
    "return_vanilla",
    "return_barrier",
    "return_barrier_gamma_h",
    "return_barrier_hdot",
    "energy",
    "energy_abs",
    "mean_velocity",
    "actuation_coefficient",
    "action_change",
    "action_max",
    "violation_fraction",
    "max_excess",
    "barrier_share",
)
"""Fields of every episode row, before the per-term ``return_barrier/<name>`` columns."""


def episode_row(
    *,
    length: int,
    returns: Mapping[str, float],
    energy: float | None,
    energy_abs: float | None,
    velocity_sum: float,
    velocity_steps: int,
    action_change_sum: float,
    action_max: float,
    violating_steps: int | float,
    max_excess: float,
    abs_barrier_sum: float,
    abs_vanilla_sum: float,
) -> dict[str, Any]:
    """One episode's row in :data:`EPISODE_FIELDS` order, then its ``return_barrier/<name>`` columns.

    The one schema of the Gymnasium wrapper (:class:`EpisodeMetrics`) and the rsl-rl adapter
    (:class:`bfc.inject.rsl_rl.RslRlVecEnv`), so training, periodic and final evaluations read alike.

    Args:
        length: Steps of the episode.
        returns: ``return_shaped``, ``return_vanilla``, ``return_barrier``, ``return_barrier_gamma_h``,
            ``return_barrier_hdot`` and ``return_barrier/<name>`` per term.
        energy: ``sum_t sum_j dtheta_j tau_j``, or nan / None when the env has no energy meter.
        energy_abs: The same of ``|dtheta_j tau_j|``.
        velocity_sum: Sum over steps of the forward velocity (0 when the env reports none).
        velocity_steps: Steps that reported a velocity.
        action_change_sum: Sum over steps after the first of ``mean_j |a_t - a_{t-1}|``.
        action_max: Largest ``|a_j|`` of the episode.
        violating_steps: Steps with a constrained entry outside its bounds.
        max_excess: Largest distance outside the bounds.
        abs_barrier_sum: Sum over steps of ``|r_BF|`` (logged under vanilla too, which does not train on it).
        abs_vanilla_sum: Sum over steps of ``|r_task|``. Their ratio, ``barrier_share``, is what ``weight: auto``
            sets to its target under random actions, here measured where the policy goes.
    """
    velocity = velocity_sum / velocity_steps if velocity_steps else math.nan
    known_energy = energy is not None and math.isfinite(energy)
    row = {
        "length": length,
        **{key: returns[key] for key in EPISODE_FIELDS[1:6]},
        "energy": energy,
        "energy_abs": energy_abs,
        "mean_velocity": velocity,
        "actuation_coefficient": actuation_coefficient(energy, velocity) if known_energy else math.nan,
        "action_change": action_change_sum / max(length - 1, 1),
        "action_max": action_max,
        "violation_fraction": violating_steps / max(length, 1),
        "max_excess": max_excess,
        "barrier_share": abs_barrier_sum / abs_vanilla_sum if abs_vanilla_sum > 0 else math.nan,
    }
    return row | {key: value for key, value in returns.items() if key.startswith("return_barrier/")}


class EpisodeMetrics(gym.Wrapper):
    """Accumulate per-episode returns (vanilla, shaped, per barrier term), energy, velocity, smoothness, violations.

    Args:
        env: A shaped env (``bfc.make_env(...)``).
        barrier: Its compiled barrier (for the bounds of the constrained entries).
        velocity_key: ``info`` key of the forward velocity (``x_velocity`` in Gymnasium's walkers), if any.
    """

    def __init__(self, env: gym.Env, barrier: Barrier, velocity_key: str = "x_velocity") -> None:
        super().__init__(env)
        self.barrier = barrier
        self.velocity_key = velocity_key
        self.meter = energy_meter_for(env)
        self._term_keys = [f"reward_barrier/{n}" for n in barrier.names]
        self._reset_sums()

    def _reset_sums(self) -> None:
        keys = ("shaped", "vanilla", "barrier", "gamma_h", "hdot", "energy", "energy_abs", "velocity")
        keys += ("abs_barrier", "abs_vanilla")
        self._sums = dict.fromkeys(keys, 0.0)
        self._terms = dict.fromkeys(self._term_keys, 0.0)
        self._length = 0
        self._velocity_steps = 0
        self._violating_steps = 0
        self._max_excess = 0.0
        self._action_change = 0.0
        self._action_max = 0.0
        self._prev_action: np.ndarray | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        """Reset the env and the sums."""
        self._reset_sums()
        return self.env.reset(seed=seed, options=options)

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """Step and accumulate; on the episode's last step add ``info["bfc_episode"]``."""
        if self.meter is not None:
            self.meter.before()
        obs, reward, terminated, truncated, info = self.env.step(action)
        s = self._sums
        s["shaped"] += float(reward)
        s["vanilla"] += info["reward_vanilla"]
        s["barrier"] += info["reward_barrier"]
        s["abs_vanilla"] += abs(info["reward_vanilla"])
        s["abs_barrier"] += abs(info["reward_barrier"])
        s["gamma_h"] += info["reward_barrier_gamma_h"]
        s["hdot"] += info["reward_barrier_hdot"]
        for key in self._term_keys:
            self._terms[key] += info[key]
        if self.meter is not None:
            work, work_abs = self.meter.after(action)
            s["energy"] += work
            s["energy_abs"] += work_abs
        if self.velocity_key in info:
            s["velocity"] += float(info[self.velocity_key])
            self._velocity_steps += 1
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if self._prev_action is not None:
            self._action_change += float(np.abs(a - self._prev_action).mean())
        self._prev_action = a
        self._action_max = max(self._action_max, float(np.abs(a).max()))
        excess = float(self.barrier.excess(np.asarray(obs, dtype=np.float64).reshape(1, -1))[0])
        if excess > 0:
            self._violating_steps += 1
            self._max_excess = max(self._max_excess, excess)
        self._length += 1
        if terminated or truncated:
            info["bfc_episode"] = self.summary()
        return obs, reward, terminated, truncated, info

    def summary(self) -> dict[str, float]:
        """The current episode's row (see :data:`EPISODE_FIELDS`)."""
        s = self._sums
        returns = {f"return_{key}": s[key] for key in ("shaped", "vanilla", "barrier")}
        returns |= {"return_barrier_gamma_h": s["gamma_h"], "return_barrier_hdot": s["hdot"]}
        returns |= {key.replace("reward_", "return_"): value for key, value in self._terms.items()}
        metered = self.meter is not None
        return episode_row(
            length=self._length,
            returns=returns,
            energy=s["energy"] if metered else math.nan,
            energy_abs=s["energy_abs"] if metered else math.nan,
            velocity_sum=s["velocity"],
            velocity_steps=self._velocity_steps,
            action_change_sum=self._action_change,
            action_max=self._action_max,
            violating_steps=self._violating_steps,
            max_excess=self._max_excess,
            abs_barrier_sum=s["abs_barrier"],
            abs_vanilla_sum=s["abs_vanilla"],
        )


EVAL_SEED = 20_000
"""Seed of the first episode of every periodic evaluation (the same starts each time, so points compare)."""


def run_episodes(model: Any, env: gym.Env, episodes: int, seed: int = EVAL_SEED) -> list[dict[str, Any]]:
    """Run ``episodes`` deterministic episodes of ``model`` in an :class:`EpisodeMetrics`-wrapped env.

    Returns:
        One row per episode: ``episode``, ``seed`` and the :data:`bfc.metrics.episode.EPISODE_FIELDS`.
    """
    rows = []
    for k in range(episodes):
        obs, _ = env.reset(seed=seed + k)
        while True:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                rows.append({"episode": k, "seed": seed + k} | info["bfc_episode"])
                break
    return rows
