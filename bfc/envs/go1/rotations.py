"""Batched quaternion helpers (MuJoCo convention: ``q = (w, x, y, z)``, body-to-world)."""

from __future__ import annotations

import torch

__all__ = ["gravity_from_roll_pitch", "quat_from_roll_pitch_yaw", "quat_rotate_inverse", "roll_pitch"]


def quat_rotate_inverse(quat: torch.Tensor, vec: torch.Tensor) -> torch.Tensor:
    """Rotate world-frame vectors into the body frame: ``R(q)^T v``.

    Args:
        quat: Body orientations ``(w, x, y, z)``. Shape: ``[N, 4]``.
        vec: World-frame vectors. Shape: ``[N, 3]`` (or ``[3]``, broadcast).

    Returns:
        Body-frame vectors. Shape: ``[N, 3]``.

    Example:
        >>> q = quat_from_roll_pitch_yaw(torch.tensor([0.0]), torch.tensor([0.0]), torch.tensor([1.5707963]))
        >>> quat_rotate_inverse(q, torch.tensor([[1.0, 0.0, 0.0]])).round(decimals=4).abs()
        tensor([[0., 1., 0.]])
    """
    w, xyz = quat[:, :1], quat[:, 1:]
    vec = vec.expand_as(xyz)
    t = 2.0 * torch.linalg.cross(xyz, vec, dim=-1)
    return vec - w * t + torch.linalg.cross(xyz, t, dim=-1)


def roll_pitch(quat: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Roll and pitch (ZYX Euler angles, rad) of body orientations ``quat`` ``[N, 4]``; each of shape ``[N]``."""
    w, x, y, z = quat.unbind(-1)
    roll = torch.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = torch.asin(torch.clamp(2.0 * (w * y - z * x), -1.0, 1.0))
    return roll, pitch


def quat_from_roll_pitch_yaw(roll: torch.Tensor, pitch: torch.Tensor, yaw: torch.Tensor) -> torch.Tensor:
    """Quaternion ``(w, x, y, z)`` of ZYX Euler angles, ``R = Rz(yaw) Ry(pitch) Rx(roll)``. Each input ``[N]``."""
    cr, sr = torch.cos(roll / 2), torch.sin(roll / 2)
    cp, sp = torch.cos(pitch / 2), torch.sin(pitch / 2)
    cy, sy = torch.cos(yaw / 2), torch.sin(yaw / 2)
    return torch.stack(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ],
        dim=-1,
    )


def gravity_from_roll_pitch(roll: torch.Tensor, pitch: torch.Tensor) -> torch.Tensor:
    """Unit gravity in the body frame of a trunk at ``roll``, ``pitch`` (any yaw).

    ``g = [sin p, -sin r cos p, -cos r cos p]``.

    Args:
        roll: Shape ``[N]``.
        pitch: Shape ``[N]``.

    Returns:
        Shape ``[N, 3]``; ``(0, 0, -1)`` when level.
    """
    return torch.stack(
        [torch.sin(pitch), -torch.sin(roll) * torch.cos(pitch), -torch.cos(roll) * torch.cos(pitch)], dim=-1
    )
