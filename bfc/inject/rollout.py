"""A short rollout of a shaped env with random actions: the quickest end-to-end check of a spec."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["RolloutSummary", "random_rollout"]


@dataclass
class RolloutSummary:
    """Sums over a rollout (all episodes together)."""

    steps: int
    episodes: int
    reward: float
    """Sum of the reward the agent saw (shaped, or vanilla with shaping off)."""
    reward_vanilla: float
    reward_barrier: float
    terms: dict[str, float] = field(default_factory=dict)
    """Sum of each term's ``r_BF``."""
    h_min: float = float("inf")
    """Smallest ``h`` seen."""
    steps_outside: int = 0
    """Steps with ``h < 0`` in any term (a bound violated, for the quadratic kernel exactly)."""


def random_rollout(spec: str | Path, steps: int = 200, seed: int = 0, shaping: bool | None = None) -> RolloutSummary:
    """Run ``steps`` random actions in the spec's shaped env, resetting at episode ends.

    Args:
        spec: Spec path.
        steps: Number of env steps.
        seed: Seeds the env and the action space.
        shaping: Add the barrier (True) or only log it (False); None: as the spec says.

    Returns:
        The sums of every reward term over the rollout.
    """
    from bfc.inject.factory import make_env

    env = make_env(spec, shaping=shaping)
    try:
        env.action_space.seed(seed)
        env.reset(seed=seed)
        summary = RolloutSummary(steps=steps, episodes=1, reward=0.0, reward_vanilla=0.0, reward_barrier=0.0)
        names = env.barrier.names
        summary.terms = dict.fromkeys(names, 0.0)
        for _ in range(steps):
            _, reward, terminated, truncated, info = env.step(env.action_space.sample())
            summary.reward += float(reward)
            summary.reward_vanilla += info["reward_vanilla"]
            summary.reward_barrier += info["reward_barrier"]
            hs = [info[f"h/{n}"] for n in names]
            for n in names:
                summary.terms[n] += info[f"reward_barrier/{n}"]
            summary.h_min = min(summary.h_min, *hs)
            summary.steps_outside += int(np.min(hs) < 0)
            if terminated or truncated:
                summary.episodes += 1
                env.reset()
        return summary
    finally:
        env.close()
