"""Probe rollouts: a spec's env driven by random (or zero) actions, recorded as flat transition arrays.

Both ``weight: auto`` (:mod:`bfc.compiler.calibrate`) and ``bfc rollout`` read the barrier's magnitude off
such a probe. The env is the unshaped one (its dynamics do not depend on the reward), so the barrier can be
evaluated afterwards, batched over the whole trajectory, in any of its ``hdot`` modes.

A transition ``t`` is ``prev[t] --action--> obs[t]`` with task reward ``reward[t]``. ``prev[t]`` is the
observation the action was taken from, the reset observation on an episode's first step, so an episode never
differences across a reset. Batched envs contribute ``N`` transitions per step (env-major order is not
kept; only sums and per-episode endpoints are used).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from bfc.spec.models import EnvSpec

__all__ = ["ProbeActions", "Trajectory", "record_trajectory"]

ProbeActions = Literal["random", "zero"]
"""``random``: uniform over the action space, seeded. ``zero``: the all-zero action (action 0 if discrete),
clipped into the action space."""

_MAX_PROBE_ENVS = 16
"""A batched env is probed with at most this many envs (the probe's step count is what matters)."""
_MAX_RECORDED = 8
"""Probe trajectories kept per process (a sweep or a test compiles one env's specs many times)."""
_RECORDED: dict[tuple[str, int, int, str], Trajectory] = {}
"""Recorded trajectories by (env section, steps, seed, actions): the same env and seed give the same rollout."""


@dataclass(frozen=True)
class Trajectory:
    """Transitions of a probe rollout, flattened over envs and steps."""

    obs: np.ndarray
    """Observation reached by each transition (before any auto-reset). Shape: ``[T, obs_dim]``."""
    prev: np.ndarray
    """Observation each transition started from (the reset one at an episode's start). Shape: ``[T, obs_dim]``."""
    reward: np.ndarray
    """Task reward of each transition. Shape: ``[T]``."""
    first: np.ndarray
    """Transition is its episode's first. Shape: ``[T]``, bool."""
    last: np.ndarray
    """Transition is its episode's last recorded one (done, or the probe ended). Shape: ``[T]``, bool."""
    dt: float | None
    """Control period the env reports (None when it does not)."""
    episodes: int
    """Episodes started."""

    @property
    def steps(self) -> int:
        """Number of transitions ``T``."""
        return len(self.reward)


def _zero_action(space: Any) -> Any:  # a gymnasium space and its element
    import gymnasium as gym

    if isinstance(space, gym.spaces.Discrete):
        return int(space.start)
    zero = np.zeros(space.shape, dtype=space.dtype)
    if isinstance(space, gym.spaces.Box):
        zero = np.clip(zero, space.low, space.high)
    return zero


def _gym_trajectory(env_spec: EnvSpec, steps: int, seed: int, actions: ProbeActions) -> Trajectory:
    from bfc.compiler.env_info import make_gym_env

    env = make_gym_env(env_spec)
    try:
        return _trajectory_of(env, steps, seed, actions)
    finally:
        env.close()


def _trajectory_of(env: Any, steps: int, seed: int, actions: ProbeActions) -> Trajectory:
    """Record ``steps`` transitions of a Gymnasium env instance (reset with ``seed`` first)."""
    from bfc.compiler.env_info import _gym_dt

    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    zero = _zero_action(env.action_space)
    prev = np.asarray(obs, dtype=np.float64)
    dim = prev.shape[0]
    o, p = np.empty((steps, dim)), np.empty((steps, dim))
    reward = np.empty(steps)
    first, last = np.zeros(steps, dtype=bool), np.zeros(steps, dtype=bool)
    episodes, new_episode = 1, True
    for t in range(steps):
        action = env.action_space.sample() if actions == "random" else zero
        obs, r, terminated, truncated, _ = env.step(action)
        reached = np.asarray(obs, dtype=np.float64)
        o[t], p[t], reward[t], first[t] = reached, prev, float(r), new_episode
        new_episode = bool(terminated or truncated)
        last[t] = new_episode or t == steps - 1
        if new_episode and t < steps - 1:
            obs, _ = env.reset()
            episodes += 1
            reached = np.asarray(obs, dtype=np.float64)
        prev = reached
    dt, _ = _gym_dt(env)
    return Trajectory(o, p, reward, first, last, dt, episodes)


def _batched_layout(env_spec: EnvSpec, steps: int) -> tuple[int, int]:
    """Envs and steps per env of a batched probe of ``steps`` transitions (rounded up to whole steps)."""
    n = max(1, min(env_spec.num_envs, _MAX_PROBE_ENVS, steps))
    return n, math.ceil(steps / n)


def _batched_trajectory(env_spec: EnvSpec, steps: int, seed: int, actions: ProbeActions) -> Trajectory:
    import torch

    from bfc.envs.registry import make_batched_env

    n, per_env = _batched_layout(env_spec, steps)
    # The probe is a CPU job whatever the run's device; the layout and dynamics are the backend's, not the device's.
    overrides = {"backend": "mujoco"} if env_spec.backend is not None else {}
    env = make_batched_env(env_spec, num_envs=n, **overrides)
    try:
        generator = torch.Generator().manual_seed(seed)
        obs = env.reset(seed=seed)
        prev = obs.detach().to("cpu", torch.float64).clone()
        o, p, reward, first = [], [], [], []
        starting = torch.ones(n, dtype=torch.bool)
        episodes = n
        for _ in range(per_env):
            if actions == "random":
                a = 2.0 * torch.rand(n, env.num_actions, generator=generator, dtype=torch.float64) - 1.0
            else:
                a = torch.zeros(n, env.num_actions, dtype=torch.float64)
            out = env.step(a.to(env.device, torch.float32))
            o.append(out.final_obs.detach().to("cpu", torch.float64))
            p.append(prev)
            reward.append(out.reward.detach().to("cpu", torch.float64))
            first.append(starting)
            done = (out.terminated | out.truncated).detach().cpu()
            episodes += int(done.sum())
            starting = done
            prev = out.obs.detach().to("cpu", torch.float64).clone()
        last = torch.stack(first[1:] + [torch.ones(n, dtype=torch.bool)])
        return Trajectory(
            obs=torch.cat(o).numpy(),
            prev=torch.cat(p).numpy(),
            reward=torch.cat(reward).numpy(),
            first=torch.cat(first).numpy(),
            last=last.reshape(-1).numpy(),
            dt=float(env.dt),
            episodes=episodes - int(done.sum()),  # episodes begun by the final auto-reset were never stepped
        )
    finally:
        close = getattr(env, "close", None)
        if close is not None:
            close()


def record_trajectory(
    env_spec: EnvSpec,
    steps: int,
    seed: int = 0,
    actions: ProbeActions = "random",
    env: Any = None,  # a gymnasium.Env
) -> Trajectory:
    """Run ``steps`` transitions of the spec's env (unshaped) and record them.

    Args:
        env_spec: The spec's ``env`` section.
        steps: Transitions to record (all envs together; a batched env rounds up to whole steps of its envs).
        seed: Seeds the resets and the actions: the same seed gives the same trajectory.
        actions: ``random`` or ``zero``.
        env: Record this Gymnasium env instance instead of building the spec's (it is reset first). Without
            one the rollout is kept for the process: the spec's env and seed give the same trajectory again.

    Returns:
        The trajectory (its arrays read-only when it is the process's shared copy).

    Raises:
        BfcSpecError: The env cannot be built.
    """
    from bfc.envs.registry import batched_env_ids

    if env is not None:
        return _trajectory_of(env, steps, seed, actions)
    batched = env_spec.id in batched_env_ids()
    if batched:
        # Keyed on the count it records: asking again for the trajectory's own (rounded) steps reuses it.
        n, per_env = _batched_layout(env_spec, steps)
        steps = n * per_env
    key = (env_spec.model_dump_json(), steps, seed, actions)
    if key not in _RECORDED:
        if batched:
            trajectory = _batched_trajectory(env_spec, steps, seed, actions)
        else:
            trajectory = _gym_trajectory(env_spec, steps, seed, actions)
        for array in (trajectory.obs, trajectory.prev, trajectory.reward, trajectory.first, trajectory.last):
            array.flags.writeable = False  # shared by every later caller
        if len(_RECORDED) >= _MAX_RECORDED:
            del _RECORDED[next(iter(_RECORDED))]  # the oldest
        _RECORDED[key] = trajectory
    return _RECORDED[key]
