"""Tracking at fixed commands: what a policy spends to do one given thing.

The paper compares the Go1's energy between shaped and vanilla policies; an energy figure means something only
between policies that do the same thing. This protocol holds one command per env (``fix_commands``), lets the
policy settle for ``settle_s`` and then measures for ``duration_s`` (eval mode: no randomisation, no noise, no
pushes), one env per command, all in parallel. Each task names the quantity its commands set
(:data:`QUANTITIES`): the body's forward velocity (velocity task, m/s), its roll and pitch (angle task, rad) or
its trunk height (jump task, m).

- ``matched_error``: mean error of that quantity (velocity ``|v_x - c_x|``; attitude
  ``|(roll, pitch) - (c_0, c_1)|``; height ``|z - c_0|``), in its unit; ``tracked``: the quantity's mean
  (a list: ``[v_x]``, ``[roll, pitch]``, ``[z]``);
- velocity only: ``tracking_error_vx`` (= ``matched_error``) and ``tracking_error``, mean
  ``|(v_x, v_y) - (c_x, c_y)|``;
- ``mean_forward_velocity``: mean body-frame ``v_x`` (m/s) in every task (drift, for the standing tasks);
- ``energy_abs_per_step``: mean ``sum_j |tau_j dq_j|`` per policy step (J), the env's ``energy_abs``;
- ``energy_per_meter``: the same summed over the window / the distance walked along ``x`` (J/m); ``None`` for a
  policy slower than 0.1 m/s on average (a standing one would divide by almost nothing);
- ``action_change``: mean ``|a_t - a_(t-1)|`` over joints and steps (smoothness); ``action_max``: max ``|a|``;
- ``violation_fraction``: fraction of steps with a constrained entry outside its bounds;
- ``fell``: the episode terminated (settling or measuring; the sums stop at the fall);
- ``tracks``: not fallen and ``matched_error <= tolerance`` (the protocol's, in the quantity's unit): the
  policies compared at matched tracking are those that track.

All of it is measured after ``settle_s``: the first steps accelerate from standstill (or tilt, or rise), which a
tracker cannot avoid and which says nothing about its gait.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import torch

__all__ = ["MIN_SPEED", "QUANTITIES", "Quantity", "TrackingProtocol", "run_tracking"]

MIN_SPEED = 0.1
"""Mean forward speed (m/s) below which ``energy_per_meter`` is not given."""


@dataclass(frozen=True)
class Quantity:
    """What a task's commands set, and how far a state is from the command."""

    unit: str
    measure: Callable[[Any], torch.Tensor]
    """The env -> the quantity ``[N, k]``."""
    command_slice: slice
    """The command entries the quantity is compared with (``k`` of them)."""


QUANTITIES: dict[str, Quantity] = {
    "forward_velocity": Quantity("m/s", lambda env: env.base_lin_vel()[:, :1], slice(0, 1)),  # body-frame v_x
    "attitude": Quantity("rad", lambda env: env.base_roll_pitch(), slice(0, 2)),  # trunk roll and pitch
    "height": Quantity("m", lambda env: env.base_height()[:, None], slice(0, 1)),  # trunk height above the floor
}
"""Tracked quantities by name (a protocol's ``quantity``)."""


@dataclass(frozen=True)
class TrackingProtocol:
    """The fixed commands and windows of a tracking evaluation (an env publishes its own)."""

    commands: tuple[tuple[float, float, float], ...] = ((0.5, 0.0, 0.0), (1.0, 0.0, 0.0))
    """One command (the env's 3 entries, e.g. ``(v_x, v_y, yaw_rate)``) per env."""
    quantity: str = "forward_velocity"
    """Key of :data:`QUANTITIES`: what the commands set and ``tolerance`` bounds."""
    settle_s: float = 2.0
    """Seconds after the reset that are not measured."""
    duration_s: float = 10.0
    """Seconds measured."""
    tolerance: float = 0.15
    """``matched_error`` (in the quantity's unit) at or below which a policy counts as tracking."""

    def __post_init__(self) -> None:
        if self.quantity not in QUANTITIES:
            raise ValueError(f"unknown tracked quantity {self.quantity!r}; known: {sorted(QUANTITIES)}")

    @property
    def unit(self) -> str:
        """Unit of ``matched_error`` and ``tolerance``."""
        return QUANTITIES[self.quantity].unit

    @property
    def episode_length_s(self) -> float:
        """Episode time-out for the protocol's env: the whole window, plus one second so it never truncates."""
        return self.settle_s + self.duration_s + 1.0


def run_tracking(
    env: Any,
    barrier: Any,
    policy: Callable[[Any], torch.Tensor],
    protocol: TrackingProtocol,
    seed: int = 0,
    observe: Callable[[torch.Tensor, Any], None] | None = None,
) -> list[dict[str, Any]]:
    """Run the protocol: env ``k`` holds ``protocol.commands[k]``.

    Args:
        env: A Go1Env-like batched env with ``fix_commands()`` and ``base_lin_vel()``, one env per command.
        barrier: The run's :class:`bfc.barrier.compiled.Barrier` over the env's observation (bound violations).
        policy: The policy: a TensorDict with the ``policy`` observation group ``[N, obs_dim]`` -> actions.
        protocol: The commands and windows.
        seed: The reset seed.
        observe: Called after every step with the measured envs ``[N]`` (bool: alive, not just reset, past
            the settling window) and the step's output (``final_obs``: the state the step reached), e.g. to
            record more of the measured window than the rows hold.

    Returns:
        One row per command (see the module docstring for the keys), plus ``command``.
    """
    from tensordict import TensorDict

    n = len(protocol.commands)
    if env.num_envs != n:
        raise ValueError(f"the tracking env has {env.num_envs} envs; the protocol has {n} commands")
    quantity = QUANTITIES[protocol.quantity]
    velocity_task = protocol.quantity == "forward_velocity"
    commands = torch.tensor(protocol.commands, dtype=torch.float32, device=env.device)
    target = commands[:, quantity.command_slice]
    settle = round(protocol.settle_s / env.dt)
    window = round(protocol.duration_s / env.dt)
    zeros = torch.zeros(n, device=env.device)
    sums = {key: zeros.clone() for key in ("vx", "err", "matched", "energy_abs", "distance", "change", "violating")}
    tracked = torch.zeros_like(target)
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
            m = measuring.float()
            v = env.base_lin_vel()
            value = quantity.measure(env)
            tracked += m[:, None] * value
            sums["matched"] += m * torch.linalg.norm(value - target, dim=1)
            sums["vx"] += m * v[:, 0]
            if velocity_task:
                sums["err"] += m * torch.linalg.norm(v[:, :2] - commands[:, :2], dim=1)
            sums["energy_abs"] += m * out.log["energy_abs"]
            sums["distance"] += m * v[:, 0] * env.dt
            sums["change"] += m * (actions - prev_actions).abs().mean(dim=1)
            sums["violating"] += m * (barrier.excess(out.final_obs) > 0).float()
            action_max = torch.where(measuring, torch.maximum(action_max, actions.abs().amax(dim=1)), action_max)
            steps += m
            if observe is not None:
                observe(measuring, out)
            alive &= ~done
            prev_actions = actions
            obs = out.obs
        env.fix_commands(None)
    rows = []
    for k in range(n):
        count = max(float(steps[k]), 1.0)
        distance = float(sums["distance"][k])
        row: dict[str, Any] = {
            "command": [float(c) for c in protocol.commands[k]],
            "steps": int(steps[k]),
            "fell": bool(fell[k]),
            "matched_error": float(sums["matched"][k]) / count,
            "tracked": [float(x) / count for x in tracked[k]],
            "mean_forward_velocity": float(sums["vx"][k]) / count,
        }
        if velocity_task:
            row["tracking_error_vx"] = row["matched_error"]
            row["tracking_error"] = float(sums["err"][k]) / count
        row |= {
            "energy_abs_per_step": float(sums["energy_abs"][k]) / count,
            "energy_per_meter": float(sums["energy_abs"][k]) / distance
            if distance > MIN_SPEED * count * env.dt
            else None,
            "action_change": float(sums["change"][k]) / count,
            "action_max": float(action_max[k]),
            "violation_fraction": float(sums["violating"][k]) / count,
        }
        row["tracks"] = (not row["fell"]) and row["matched_error"] <= protocol.tolerance
        rows.append(row)
    return rows
