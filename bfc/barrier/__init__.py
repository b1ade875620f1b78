"""Barrier math: registered kernels and the compiled, batched barrier."""

from __future__ import annotations

from bfc.barrier.compiled import Barrier, BarrierOutput, BarrierTerm
from bfc.barrier.kernels import (
    Kernel,
    check_kernel_params,
    exponential,
    get_kernel,
    kernel_names,
    quadratic,
    register_kernel,
)

__all__ = [
    "Barrier",
    "BarrierOutput",
    "BarrierTerm",
    "Kernel",
    "check_kernel_params",
    "exponential",
    "get_kernel",
    "kernel_names",
    "quadratic",
    "register_kernel",
]
