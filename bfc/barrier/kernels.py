"""Barrier kernels: pure batched functions, one array-API body for NumPy and torch.

A kernel maps states ``s`` of shape ``[N, D]`` and bounds ``lower, upper`` of shape ``[D]`` to the
barrier value ``h = sum_l h_l(s_l)`` of shape ``[N]`` and its gradient ``dh/ds`` of shape ``[N, D]``;
then ``dh/dt = (dh/ds * ds/dt).sum(-1)``. Per entry, ``h_l > 0`` strictly inside the bounds and
``h_l < 0`` outside (for the exponential kernel: inside when ``2 exp(-db * half_range) < 1``).

Kernels are registered by name with :func:`register_kernel`; a spec names them in ``type`` (the
built-ins) or ``kernel`` (``type: custom``). Extra keyword parameters are checked against the
kernel's signature when a spec is resolved, so a typo fails at ``bfc compile``, not mid-training.

Example:
    >>> import numpy as np
    >>> s = np.array([[0.0], [0.3]])
    >>> h, dh = quadratic(s, np.array([-0.2]), np.array([0.2]), a=1.0)
    >>> np.round(h, 4).tolist()
    [0.04, -0.05]
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable
from typing import Any, Protocol

from array_api_compat import array_namespace

from bfc.errors import BfcError

__all__ = [
    "KERNEL_ENTRY_POINTS",
    "Kernel",
    "check_kernel_params",
    "exponential",
    "get_kernel",
    "kernel_names",
    "quadratic",
    "register_kernel",
]

Array = Any  # a NumPy ndarray or a torch.Tensor


class Kernel(Protocol):
    """Signature of a barrier kernel: ``(s, lower, upper, **params) -> (h, dh_ds)``."""

    def __call__(self, s: Array, lower: Array, upper: Array, **params: float) -> tuple[Array, Array]:
        """Evaluate the kernel.

        Args:
            s: States. Shape: ``[N, D]``.
            lower: Lower bounds. Shape: ``[D]``.
            upper: Upper bounds. Shape: ``[D]``.
            **params: Kernel parameters (floats).

        Returns:
            ``(h, dh_ds)``: ``h`` summed over entries, shape ``[N]``; ``dh_ds`` of shape ``[N, D]``.
        """
        ...


_REGISTRY: dict[str, Kernel] = {}


def register_kernel(name: str) -> Callable[[Kernel], Kernel]:
    """Register a kernel under ``name`` (decorator).

    Example:
        >>> @register_kernel("doc_linear")
        ... def doc_linear(s, lower, upper, *, a: float):
        ...     return (a * (s - lower) * (upper - s)).sum(-1), a * (lower + upper - 2 * s)
        >>> "doc_linear" in kernel_names()
        True
    """

    def decorator(fn: Kernel) -> Kernel:
        if name in _REGISTRY and _REGISTRY[name] is not fn:
            raise ValueError(f"a barrier kernel named {name!r} is already registered")
        _REGISTRY[name] = fn
        return fn

    return decorator


def kernel_names() -> list[str]:
    """Names of the registered kernels, sorted."""
    return sorted(_REGISTRY)


KERNEL_ENTRY_POINTS = "bfc.kernels"
"""Entry-point group through which an installed package registers kernels (``name = "package.module:function"``)."""


def _entry_point_kernel(name: str) -> Kernel | None:
    """A kernel an installed package registered under ``name`` in the ``bfc.kernels`` entry-point group."""
    from importlib.metadata import entry_points

    for entry in entry_points(group=KERNEL_ENTRY_POINTS):
        if entry.name == name:
            fn = entry.load()
            _REGISTRY.setdefault(name, fn)
            return fn
    return None


def get_kernel(name: str) -> Kernel:
    """Look a kernel up by registered name (``@register_kernel`` or a ``bfc.kernels`` entry point).

    ``'package.module:function'`` is imported only when the user allowed imports from files
    (``--allow-imports``, :mod:`bfc.trust`): a spec, lock or manifest written by someone else must not run code.

    Raises:
        BfcError: Unknown name (the message lists the registered ones), an import not allowed, or a failed import.
    """
    if name in _REGISTRY:
        return _REGISTRY[name]
    installed = _entry_point_kernel(name)
    if installed is not None:
        return installed
    if ":" in name:
        from bfc.trust import imports_allowed

        if not imports_allowed():
            raise BfcError(
                f"barrier kernel {name!r} is not registered, and importing it would run code named by a file",
                fix="if you trust this file, run `bfc --allow-imports COMMAND ...`; or register the kernel through a "
                "'bfc.kernels' entry point of an installed package (or @register_kernel in code you import)",
            )
        module_name, _, attr = name.partition(":")
        try:
            fn = getattr(importlib.import_module(module_name), attr)
        except (ImportError, AttributeError) as e:
            raise BfcError(
                f"cannot import barrier kernel {name!r} ({e})",
                fix="give 'package.module:function' of an importable function",
            ) from e
        if not callable(fn):
            raise BfcError(f"barrier kernel {name!r} is not callable", fix="point at a function")
        return fn
    raise BfcError(
        f"unknown barrier kernel {name!r}; registered kernels are {kernel_names()}",
        fix="use a registered name, or 'package.module:function'",
    )


def check_kernel_params(kernel: Kernel, params: dict[str, float]) -> list[str]:
    """Compare ``params`` with the kernel's keyword parameters (Isaac Lab style).

    Returns:
        A list of problems (empty when the parameters fit).
    """
    signature = inspect.signature(kernel)
    accepted = [
        p for p in list(signature.parameters.values())[3:] if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)
    ]
    names = {p.name for p in accepted}
    required = {p.name for p in accepted if p.default is inspect.Parameter.empty}
    problems = []
    missing = sorted(required - params.keys())
    unknown = sorted(params.keys() - names)
    if missing:
        problems.append(f"kernel expects mandatory parameters {missing} but received {sorted(params)}")
    if unknown:
        problems.append(f"kernel does not accept parameters {unknown}; it accepts {sorted(names)}")
    return problems


@register_kernel("quadratic")
def quadratic(s: Array, lower: Array, upper: Array, *, a: float, max_excess: float = 10.0) -> tuple[Array, Array]:
    """Quadratic barrier ``h = sum_l a * (s_l - max_l) * (min_l - s_l)``.

    Positive inside the bounds with its peak ``a * half_range^2`` at the midpoint, so it pulls the state
    toward the middle. ``dh_l/ds_l = a * (min_l + max_l - 2 s_l)``.

    Overflow guard: ``s`` is first clipped to ``[min - k w, max + k w]`` with ``w = max - min`` and
    ``k = max_excess``, so infinite states give finite values (and ``dh/ds`` is taken at the clipped state).

    Args:
        s: States. Shape: ``[N, D]``.
        lower: Lower bounds ``min``. Shape: ``[D]``.
        upper: Upper bounds ``max``. Shape: ``[D]``.
        a: Scale ``delta_a > 0``.
        max_excess: Clip distance outside the bounds, in range widths.

    Returns:
        ``(h, dh_ds)``: ``h = sum_l h_l`` of shape ``[N]``, ``dh_ds`` of shape ``[N, D]``.
    """
    xp = array_namespace(s)
    width = upper - lower
    s = xp.clip(s, lower - max_excess * width, upper + max_excess * width)
    h = a * xp.sum((s - upper) * (lower - s), axis=-1)
    dh_ds = a * (lower + upper) - (2.0 * a) * s  # constants folded on [D]: two passes over [N, D]
    return h, dh_ds


@register_kernel("exponential")
def exponential(
    s: Array, lower: Array, upper: Array, *, a: float, b: float, max_exponent: float = 30.0
) -> tuple[Array, Array]:
    """Exponential barrier ``h = sum_l a * (1 - (exp(b (s_l - max_l)) + exp(b (min_l - s_l))))``.

    Flat near ``a`` deep inside the bounds and steep outside. ``dh_l/ds_l = a b (e_lo - e_hi)``.

    Overflow guard: the state is clipped to ``[min - c / b, max + c / b]`` with ``c = max_exponent``
    (default 30, ``exp(30) ~ 1.1e13``), so neither exponent exceeds ``c`` and any finite or infinite
    state gives finite values in float32 and float64; past that point the barrier no longer grows
    (its value and slope are those at the clip). One clip of the state costs less than two of the exponents.

    Args:
        s: States. Shape: ``[N, D]``.
        lower: Lower bounds ``min``. Shape: ``[D]``.
        upper: Upper bounds ``max``. Shape: ``[D]``.
        a: Scale ``delta_a > 0``.
        b: Steepness ``delta_b > 0``.
        max_exponent: Upper clip of the exponents.

    Returns:
        ``(h, dh_ds)``: ``h = sum_l h_l`` of shape ``[N]``, ``dh_ds`` of shape ``[N, D]``.
    """
    xp = array_namespace(s)
    reach = max_exponent / b
    bs = b * xp.clip(s, lower - reach, upper + reach)
    e_hi = xp.exp(bs - b * upper)  # b * upper and b * lower are [D]: folded before the [N, D] passes
    e_lo = xp.exp(b * lower - bs)
    h = a * (s.shape[-1] - xp.sum(e_hi + e_lo, axis=-1))
    dh_ds = (a * b) * (e_lo - e_hi)
    return h, dh_ds
