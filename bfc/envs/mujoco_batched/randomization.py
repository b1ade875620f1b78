"""Domain randomisation of model fields per env: each reset scales a field of that env's model by a uniform draw.

``ranges`` maps an ``MjModel`` field to ``(low, high)``: at every reset of env ``i`` the whole field of env
``i``'s model becomes ``nominal * u_i`` with ``u_i ~ U(low, high)`` (one draw per env and field, from the env's
generator), e.g. ``{"body_mass": (0.9, 1.1), "geom_friction": (0.7, 1.3)}``. The backend writes the values
(``set_model_field``: ``BatchBackend`` expands the field, ``WarpBackend`` needs it among its
``batched_fields``, ``ThreadedDataBackend`` needs ``per_env_models``). Derived constants of the model
(``body_subtreemass``, ...) keep their nominal values, as in the Go1's randomisation.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from typing import Protocol

import mujoco
import numpy as np
import torch

from bfc.errors import BfcSpecError

__all__ = ["ModelFieldRandomizer", "check_ranges"]


class _HasModelFields(Protocol):
    def set_model_field(self, name: str, ids: torch.Tensor, values: torch.Tensor) -> None: ...


def check_ranges(model: mujoco.MjModel, ranges: Mapping[str, object], where: str) -> dict[str, tuple[float, float]]:
    """``ranges`` as ``{field: (low, high)}`` of float model fields.

    Raises:
        BfcSpecError: A name that is no float field of ``MjModel``, or a malformed range (field ``where``).
    """
    out = {}
    fields = [
        n for n in dir(model) if not n.startswith("_") and getattr(getattr(model, n), "dtype", None) == np.float64
    ]
    for name, bounds in ranges.items():
        if name not in fields:
            close = difflib.get_close_matches(name, fields, n=1)
            raise BfcSpecError(
                f"{name!r} is not a float field of the MuJoCo model, so it cannot be randomised",
                field=where,
                fix=f"did you mean {close[0]}?" if close else "name an MjModel field such as body_mass",
            )
        try:
            lo, hi = (float(v) for v in bounds)  # type: ignore[union-attr]
        except (TypeError, ValueError):
            raise BfcSpecError(
                f"the range of {name} must be [low, high], got {bounds!r}", field=where, fix="give [low, high]"
            ) from None
        if not 0.0 <= lo <= hi:
            raise BfcSpecError(
                f"the range of {name} must have 0 <= low <= high, got {bounds!r}", field=where, fix="fix the range"
            )
        out[name] = (lo, hi)
    return out


class ModelFieldRandomizer:
    """Scales model fields per env at reset (see the module docstring).

    Args:
        backend: Writes per-env model fields (``set_model_field(name, ids, values)``).
        model: The nominal model (the values scaled).
        ranges: Field to ``(low, high)`` scale range (checked with :func:`check_ranges`).
        generator: The env's generator (on ``device``).
        device: Where the draws are made.
    """

    def __init__(
        self,
        backend: _HasModelFields,
        model: mujoco.MjModel,
        ranges: Mapping[str, tuple[float, float]],
        generator: torch.Generator,
        device: torch.device,
    ) -> None:
        self.backend = backend
        self.ranges = dict(ranges)
        self.generator, self.device = generator, device
        self._nominal = {name: torch.from_numpy(getattr(model, name).copy()) for name in self.ranges}

    def apply(self, ids: torch.Tensor) -> None:
        """Draw new scales for envs ``ids`` ``[n]`` and write their model fields (one call per field)."""
        n = int(ids.numel())
        for name, (lo, hi) in self.ranges.items():
            nominal = self._nominal[name]
            scale = lo + (hi - lo) * torch.rand(n, generator=self.generator, device=self.device)
            scale = scale.cpu().to(nominal.dtype).reshape(n, *([1] * nominal.dim()))
            self.backend.set_model_field(name, ids, nominal[None] * scale)
