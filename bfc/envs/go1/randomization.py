"""Domain randomisation of the Go1 env: ranges, and sampling them into :class:`PhysicsParams`.

Physical parameters are drawn per env at every reset of that env and written into that env's own
``MjModel`` (the CPU backend keeps one model per env; see :mod:`bfc.envs.go1.physics`). Ranges (uniform):

============================ ======================== ============================================
what                         range                    how it acts
============================ ======================== ============================================
ground friction              ``[0.5, 1.25]``          sliding friction of the floor *and* every robot
                                                      collision geom (MuJoCo uses the larger of a pair)
added trunk mass             ``[-1, 2]`` kg           added to the trunk body's 5.204 kg
trunk COM offset             ``[-0.02, 0.02]`` m      each of x, y, z, trunk frame
motor strength               ``[0.9, 1.1]``           per joint, scales the PD torque before clipping
Kp / Kd scale                ``[0.9, 1.1]``           per joint, each independently
initial joint positions      default ``+- 0.1`` rad   per joint, at reset
pushes                       ``+- 0.5`` m/s           base x, y velocity set every 8 s of episode time
observation noise            uniform ``+- n_i``       legged_gym's noise scales times the obs scale:
                                                      ang vel 0.2 * 0.25, gravity 0.05, joint pos 0.01,
                                                      joint vel 1.5 * 0.05; commands and actions none
============================ ======================== ============================================

With randomisation off (``Go1Env(domain_rand=False)``, the evaluation setting) every env gets the
nominal model (friction 0.8 as in the files, nominal mass and COM, the given Kp and Kd, strength 1), starts at
the default pose exactly, is never pushed and observes without noise.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from bfc.envs.go1.model import NUM_JOINTS
from bfc.envs.go1.physics import PhysicsParams

__all__ = ["NOMINAL_FRICTION", "DomainRandConfig", "nominal_params", "sample_params"]

NOMINAL_FRICTION = 0.8
"""Sliding friction of the floor and the feet in ``robots/go1`` (Menagerie's foot friction)."""

Range = tuple[float, float]


@dataclass(frozen=True)
class DomainRandConfig:
    """Randomisation ranges (see the module docstring)."""

    friction: Range = (0.5, 1.25)
    added_mass: Range = (-1.0, 2.0)
    com_offset: float = 0.02
    motor_strength: Range = (0.9, 1.1)
    gain_scale: Range = (0.9, 1.1)
    init_joint_offset: float = 0.1
    push_interval_s: float = 8.0
    push_velocity: float = 0.5
    noise_ang_vel: float = 0.2
    noise_gravity: float = 0.05
    noise_joint_pos: float = 0.01
    noise_joint_vel: float = 1.5


def _uniform(shape: tuple[int, ...], bounds: Range, generator: torch.Generator, device: torch.device) -> torch.Tensor:
    low, high = bounds
    return low + (high - low) * torch.rand(shape, generator=generator, device=device)


def sample_params(
    n: int, cfg: DomainRandConfig, kp: float, kd: float, generator: torch.Generator, device: torch.device
) -> PhysicsParams:
    """Draw randomised parameters for ``n`` envs (tensors of shape ``[n]``, ``[n, 3]`` or ``[n, 12]``)."""
    return PhysicsParams(
        friction=_uniform((n,), cfg.friction, generator, device),
        added_mass=_uniform((n,), cfg.added_mass, generator, device),
        com_offset=_uniform((n, 3), (-cfg.com_offset, cfg.com_offset), generator, device),
        kp=kp * _uniform((n, NUM_JOINTS), cfg.gain_scale, generator, device),
        kd=kd * _uniform((n, NUM_JOINTS), cfg.gain_scale, generator, device),
        motor_strength=_uniform((n, NUM_JOINTS), cfg.motor_strength, generator, device),
    )


def nominal_params(n: int, kp: float, kd: float, device: torch.device) -> PhysicsParams:
    """The unrandomised parameters for ``n`` envs."""
    return PhysicsParams(
        friction=torch.full((n,), NOMINAL_FRICTION, device=device),
        added_mass=torch.zeros(n, device=device),
        com_offset=torch.zeros(n, 3, device=device),
        kp=torch.full((n, NUM_JOINTS), kp, device=device),
        kd=torch.full((n, NUM_JOINTS), kd, device=device),
        motor_strength=torch.ones(n, NUM_JOINTS, device=device),
    )
