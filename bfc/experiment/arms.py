"""Arms of a comparison trained from their own spec (``bfc compare --arm KERNEL=SPEC``).

A kernel variant of the compared spec (``quadratic``, ``exponential``) swaps the barrier's ``type`` and keeps its
``delta.a`` (:mod:`bfc.train.variants`). One ``a`` rarely suits two kernels: on the paper's CartPole the
quadratic barrier at ``a = 1`` peaks at ``a phi^2 = 0.27`` per step, while the exponential one at ``a = 1`` pays
``-187`` per step at 90 degrees and stops the policy from learning (``results/cartpole-continuous-a1``). An
arm names the spec, with its own delta, that one kernel's runs train from, as written; the rest of the
comparison (vanilla, the other kernels) still comes from the compared spec.

So that the comparison stays fair, an arm's spec must train what the compared spec trains in everything but
the shaping: the same env, robot, keyframe, ``scale_by_dt``, ``shaping`` and trainer, and the same barriers
(names, constrained entries and bounds, in order), each of the arm's kernel. Only a barrier's delta, ``gamma``,
``weight``, ``hdot`` and guards may differ.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from bfc.barrier.kernels import kernel_defs
from bfc.errors import BfcError
from bfc.spec.load import LoadedSpec, load_spec
from bfc.train.variants import ALIASES

__all__ = ["check_arms", "parse_arms"]

_SAME_BARRIER = ("name", "joints", "indices", "velocity_indices", "bounds")
"""Barrier fields an arm's spec shares with the compared spec: what is constrained, and so what is measured."""


def parse_arms(items: Sequence[str]) -> dict[str, Path]:
    """``["quadratic=specs/q.yaml"]`` -> ``{"quadratic": Path("specs/q.yaml")}`` (aliases resolved).

    Raises:
        BfcError: An item that is not ``KERNEL=SPEC`` with a built-in kernel, or a kernel named twice.
    """
    kernels = sorted(k.name for k in kernel_defs())
    arms: dict[str, Path] = {}
    for item in items:
        name, sep, path = item.partition("=")
        name = ALIASES.get(name.strip(), name.strip())
        if not sep or not path.strip() or name not in kernels:
            raise BfcError(
                f"cannot read --arm {item!r}",
                field="--arm",
                fix=f"write KERNEL=SPEC with KERNEL one of {', '.join(kernels)}, e.g. quadratic=specs/q.yaml",
            )
        if name in arms:
            raise BfcError(f"--arm names {name} twice", field="--arm", fix=f"give one spec for the {name} arm")
        arms[name] = Path(path.strip())
    return arms


def check_arms(base: LoadedSpec, arms: Mapping[str, Path], variants: Sequence[str]) -> dict[str, Path]:
    """Check every arm against the compared spec ``base``; return the arms with their specs' absolute paths.

    Raises:
        BfcError: An arm whose kernel is not among ``variants``, a bad arm spec, or one that differs from
            ``base`` in more than the shaping (the file, the field and what differs are named).
    """
    names = [ALIASES.get(v, v) for v in variants]
    checked: dict[str, Path] = {}
    for kernel, path in arms.items():
        if kernel not in names:
            raise BfcError(
                f"--arm {kernel}={path} names a variant that is not compared",
                field="--arm",
                fix=f"add {kernel} to --variants, or drop the --arm",
            )
        loaded = load_spec(path)
        _check_same_training(base, loaded, kernel)
        checked[kernel] = Path(os.path.abspath(path))  # as compare's own spec: absolute, links kept
    return checked


def _check_same_training(base: LoadedSpec, arm: LoadedSpec, kernel: str) -> None:
    fix = "make the arm's spec a copy of the compared spec that differs only in its barriers' delta, gamma, weight"
    fix += " or hdot"
    mine, theirs = _setup(base), _setup(arm)
    for key in mine:
        if mine[key] != theirs[key]:
            raise BfcError(
                f"the {kernel} arm's spec trains another {key} than the compared spec {base.path}",
                file=arm.path,
                field=key,
                fix=fix,
            )
    if len(arm.spec.barriers) != len(base.spec.barriers):
        raise BfcError(
            f"the {kernel} arm's spec has {len(arm.spec.barriers)} barriers, the compared spec "
            f"{base.path} {len(base.spec.barriers)}",
            file=arm.path,
            field="barriers",
            fix=fix,
        )
    for i, (ours, other) in enumerate(zip(base.spec.barriers, arm.spec.barriers, strict=True)):
        if other.type != kernel:
            raise BfcError(
                f"the {kernel} arm's barrier {other.name!r} is {other.type}",
                file=arm.path,
                field=f"barriers.{i}.type",
                fix=f"give the {kernel} arm a spec whose barriers are {kernel}",
            )
        for key in _SAME_BARRIER:
            if getattr(ours, key) != getattr(other, key):
                raise BfcError(
                    f"the {kernel} arm's barrier {other.name!r} has another {key} than the compared spec {base.path}",
                    file=arm.path,
                    field=f"barriers.{i}.{key}",
                    fix=fix,
                )


def _setup(loaded: LoadedSpec) -> dict[str, Any]:
    """Everything of a spec but its barriers, robot paths made absolute (two specs may sit in two folders)."""
    setup = loaded.spec.model_dump(mode="json", exclude={"barriers"})
    base = loaded.path.parent if loaded.path is not None else Path.cwd()
    robot = setup.get("robot")
    sources = robot if isinstance(robot, list) else [robot] if robot else []
    resolved = [s if s == "env" else str((base / s).resolve()) for s in sources]
    setup["robot"] = resolved if isinstance(robot, list) else (resolved[0] if resolved else None)
    return setup
