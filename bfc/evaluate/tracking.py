"""Velocity tracking at fixed commands: what a walking policy spends to walk at a given speed.

The paper compares the Go1's energy between shaped and vanilla policies; an energy figure means something only
between policies that do the same thing. This protocol holds one command per env (``fix_commands``), lets the
policy settle for ``settle_s`` and then measures for ``duration_s`` (eval mode: no randomisation, no noise, no
pushes), one env per command, all in parallel:

- ``mean_forward_velocity``: mean body-frame ``v_x`` (m/s);
- ``tracking_error_vx``: mean ``|v_x - c_x|``; ``tracking_error``: mean ``|(v_x, v_y) - (c_x, c_y)|``;
- ``energy_abs_per_step``: mean ``sum_j |tau_j dq_j|`` per policy step (J), the env's ``energy_abs``;
- ``energy_per_meter``: the same summed over the window / the distance walked along ``x`` (J/m); ``None`` for a
  policy slower than 0.1 m/s on average (a standing one would divide by almost nothing);
- ``action_change``: mean ``|a_t - a_(t-1)|`` over joints and steps (smoothness); ``action_max``: max ``|a|``;
- ``violation_fraction``: fraction of steps with a constrained entry outside its bounds;
- ``fell``: the episode terminated (settling or measuring; the sums stop at the fall);
- ``tracks``: not fallen and ``tracking_error_vx <= tolerance`` (0.15 m/s): the policies compared at matched
  tracking are those that track.

All of it is measured after ``settle_s``: the first steps accelerate from standstill, which a velocity tracker
cannot avoid and which says nothing about its gait.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import torch

__all__ = ["MIN_SPEED", "TrackingProtocol", "run_tracking"]

MIN_SPEED = 0.1
"""Mean forward speed (m/s) below which ``energy_per_meter`` is not given."""


@dataclass(frozen=True)
class TrackingProtocol:
    """The fixed commands and windows of a tracking evaluation (an env publishes its own)."""

    commands: tuple[tuple[float, float, float], ...] = ((0.5, 0.0, 0.0), (1.0, 0.0, 0.0))
    """One ``(v_x, v_y, yaw_rate)`` per env."""
    settle_s: float = 2.0
    """Seconds after the reset that are not measured."""
    duration_s: float = 10.0
    """Seconds measured."""
    tolerance: float = 0.15
    """``tracking_error_vx`` (m/s) at or below which a policy counts as tracking."""

    @property
    def episode_length_s(self) -> float:
        """Episode time-out for the protocol's env: the whole window, plus one second so it never truncates."""
        return self.settle_s + self.duration_s + 1.0


def run_tracking(
    env: Any,  # a Go1Env-like batched env with fix_commands() and base_lin_vel(), len(protocol.commands) envs
    barrier: Any,  # bfc.barrier.compiled.Barrier over the env's observation
    policy: Callable[[Any], torch.Tensor],
    protocol: TrackingProtocol,
    seed: int = 0,
) -> list[dict[str, Any]]:
    """Run the protocol: env ``k`` holds ``protocol.commands[k]``.

    Returns:
        One row per command (see the module docstring for the keys), plus ``command``.
    """
    from tensordict import TensorDict

    n = len(protocol.commands)
    if env.num_envs != n:
        raise ValueError(f"the tracking env has {env.num_envs} envs; the protocol has {n} commands")
    commands = torch.tensor(protocol.commands, dtype=torch.float32, device=env.device)
    settle = round(protocol.settle_s / env.dt)
    window = round(protocol.duration_s / env.dt)
    zeros = torch.zeros(n, device=env.device)
    sums = {key: zeros.clone() for key in ("vx", "err_vx", "err", "energy_abs", "distance", "change", "violating")}
    action_max, steps = zeros.clone(), zeros.clone()
    alive = torch.ones(n, dtype=torch.bool, device=env.device)
    fell = torch.zeros(n, dtype=torch.bool, device=env.device)
    with torch.inference_mode():
        env.fix_commands(commands)
        obs = env.reset(seed=seed)
        prev_actions = torch.zeros(n, env.num_actions, device=env.device)
        for t in range(settle + window):
            actions = policy(TensorDict({"policy": obs}, batch_size=[n], device=env.device)).to(env.device)
            out = env.step(actions)
            done = out.terminated | out.truncated
            fell |= alive & out.terminated  # a fall while settling counts too
            # A finished env was reset inside step(): its state is no longer the one the step reached.
            measuring = alive & ~done & (t >= settle)
            v = env.base_lin_vel()
            m = measuring.float()
            sums["vx"] += m * v[:, 0]
            sums["err_vx"] += m * (v[:, 0] - commands[:, 0]).abs()
            sums["err"] += m * torch.linalg.norm(v[:, :2] - commands[:, :2], dim=1)
            sums["energy_abs"] += m * out.log["energy_abs"]
            sums["distance"] += m * v[:, 0] * env.dt
            sums["change"] += m * (actions - prev_actions).abs().mean(dim=1)
            sums["violating"] += m * (barrier.excess(out.final_obs) > 0).float()
            action_max = torch.where(measuring, torch.maximum(action_max, actions.abs().amax(dim=1)), action_max)
            steps += m
            alive &= ~done
            prev_actions = actions
            obs = out.obs
        env.fix_commands(None)
    rows = []
    for k in range(n):
        count = max(float(steps[k]), 1.0)
        distance = float(sums["distance"][k])
        row = {
            "command": [float(c) for c in protocol.commands[k]],
            "steps": int(steps[k]),
            "fell": bool(fell[k]),
            "mean_forward_velocity": float(sums["vx"][k]) / count,
            "tracking_error_vx": float(sums["err_vx"][k]) / count,
            "tracking_error": float(sums["err"][k]) / count,
            "energy_abs_per_step": float(sums["energy_abs"][k]) / count,
            "energy_per_meter": float(sums["energy_abs"][k]) / distance
            if distance > MIN_SPEED * count * env.dt
            else None,
            "action_change": float(sums["change"][k]) / count,
            "action_max": float(action_max[k]),
            "violation_fraction": float(sums["violating"][k]) / count,
        }
        row["tracks"] = (not row["fell"]) and row["tracking_error_vx"] <= protocol.tolerance
        rows.append(row)
    return rows
