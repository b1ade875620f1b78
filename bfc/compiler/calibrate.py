"""``weight: auto``: scale a barrier term so its magnitude is a set fraction of the task reward's.

A probe rollout (random actions, fixed seed; :func:`bfc.compiler.probe.record_trajectory`) measures the task
reward's mean ``|r|`` per step and the term's mean ``|r_BF|`` per step at weight 1 (``gamma * h`` plus its
``dh/dt`` estimate, times ``dt`` when the spec scales by it). The weight is then
``target * mean|r_task| / mean|r_BF|``, so under the probe the shaped term is ``target`` times the task reward.
The same spec and seed give the same weight: the probe is deterministic.

The same probe also says how often random actions leave a term's bounds (:func:`probe_bounds`): a bound taken
from a robot model that random actions are past on most steps is one the simulator does not enforce (MuJoCo's
joint limits are soft constraints that strong actuators push through), so a barrier on it is a cost that almost
no policy can avoid. ``bfc compile`` prints it; it is not part of the lock.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from bfc.barrier.compiled import Barrier
from bfc.compiler.probe import Trajectory, record_trajectory
from bfc.compiler.resolved import BoundProvenance, Calibration, ResolvedBarrier, ResolvedSpec
from bfc.compiler.terms import compile_terms
from bfc.errors import BfcSpecError
from bfc.spec.models import MAX_SCALE, BarrierSpec, CalibrationSpec, EnvSpec

__all__ = ["ProbeBounds", "calibrate_weights", "calibration_probe_bounds", "probe_bounds", "term_magnitude"]

MOSTLY_OUTSIDE = 0.5
"""Share of probe steps past a robot model's limits above which ``bfc compile`` warns that they are soft."""


def term_magnitude(barrier: ResolvedBarrier, trajectory: Trajectory, dt: float, scale_by_dt: bool) -> float:
    """Mean ``|r_BF|`` per transition of one term at weight 1 over a trajectory."""
    (term,) = compile_terms([barrier.model_copy(update={"weight": 1.0})])
    compiled = Barrier(terms=(term,), dt=dt, scale_by_dt=scale_by_dt, check_nan=False)
    out = compiled(trajectory.obs, trajectory.prev)
    return float(np.mean(np.abs(out.reward)))


def calibrate_weights(
    barriers: Sequence[ResolvedBarrier],
    specs: Sequence[BarrierSpec],
    env_spec: EnvSpec,
    dt: float,
    scale_by_dt: bool,
    file: object = None,
    env: Any = None,  # a gymnasium.Env to probe instead of building the spec's
) -> list[ResolvedBarrier]:
    """Replace the weight of every ``weight: auto`` term by its calibrated value (others pass unchanged).

    Args:
        barriers: Resolved terms, in spec order (``auto`` ones carry a placeholder weight).
        specs: The spec's barrier sections, same order.
        env_spec: The spec's env.
        dt: Control period.
        scale_by_dt: Whether ``r_BF`` is multiplied by ``dt``.
        file: The spec file, for error messages.
        env: Probe this env instance (reset by the probe) instead of one built from ``env_spec``.

    Raises:
        BfcSpecError: The probe's task reward, or a term's barrier reward, is zero on every step.
    """
    trajectories: dict[tuple[int, int], Trajectory] = {}
    out = []
    for index, (barrier, spec) in enumerate(zip(barriers, specs, strict=True)):
        if spec.weight != "auto":
            out.append(barrier)
            continue
        settings = spec.calibration or CalibrationSpec()
        key = (settings.steps, settings.seed)
        if key not in trajectories:
            trajectories[key] = record_trajectory(env_spec, settings.steps, settings.seed, "random", env=env)
        trajectory = trajectories[key]
        where = f"barriers.{index}.weight"
        task = float(np.mean(np.abs(trajectory.reward)))
        if not task > 0:
            raise BfcSpecError(
                f"weight: auto cannot be calibrated: the task reward of env {env_spec.id!r} is 0 on every one of the "
                f"probe's {trajectory.steps} random-action steps, so there is no magnitude to match",
                file=file,
                field=where,
                fix="give a number for weight, or more calibration.steps if the reward is sparse",
            )
        magnitude = term_magnitude(barrier, trajectory, dt, scale_by_dt)
        if not magnitude > 0:
            raise BfcSpecError(
                f"weight: auto cannot be calibrated: barrier '{barrier.name}' is 0 on every one of the probe's "
                f"{trajectory.steps} random-action steps",
                file=file,
                field=where,
                fix="give a number for weight, or check the bounds and delta (a term that is always 0 shapes nothing)",
            )
        weight = settings.target * task / magnitude
        if not weight <= MAX_SCALE:  # the spec's cap on a written weight: keeps every reward finite
            raise BfcSpecError(
                f"weight: auto would set barrier '{barrier.name}' to weight {weight:.3g}, above the cap {MAX_SCALE:g} "
                f"(its mean |r_BF| under the probe is only {magnitude:.3g} against the task's {task:.3g})",
                file=file,
                field=where,
                fix="give a number for weight, or a larger delta.a so the barrier is not nearly 0 everywhere",
            )
        record = Calibration(
            target=settings.target,
            steps=trajectory.steps,
            seed=settings.seed,
            episodes=trajectory.episodes,
            task_mean_abs=task,
            barrier_mean_abs=magnitude,
            weight=weight,
        )
        out.append(barrier.model_copy(update={"weight": weight, "calibration": record}))
    return out


@dataclass(frozen=True)
class ProbeBounds:
    """How often one term's entries were outside their bounds over a probe's transitions."""

    steps: int
    """Transitions of the probe."""
    outside: float
    """Share of transitions with any of the term's entries outside its bounds."""
    by_entry: dict[str, float]
    """Entry name to the share of transitions it is outside its bounds, in the term's entry order."""
    model_limits_outside: float
    """Share of transitions with an entry bounded by the robot model's own limits (or wider) outside them; 0 when
    no entry is."""

    @property
    def model_limits_soft(self) -> bool:
        """Random actions are past the model's limits on most steps: the simulator does not hold them."""
        return self.model_limits_outside > MOSTLY_OUTSIDE


def _at_model_limits(provenance: BoundProvenance) -> bool:
    """The bound is the robot model's own limit, or wider (``soft_factor`` 1, ``margin`` <= 0)."""
    return provenance.source == "robot" and provenance.soft_factor == 1.0 and provenance.margin <= 0.0


def probe_bounds(barrier: ResolvedBarrier, trajectory: Trajectory, dt: float) -> ProbeBounds:
    """Count, over a probe trajectory, the transitions that reach a state outside the term's bounds.

    Args:
        barrier: The resolved term.
        trajectory: The probe; its reached observations ``obs`` (``[T, obs_dim]``) are read.
        dt: Control period (the compiled barrier needs one; it does not change the count).
    """
    (term,) = compile_terms([barrier])
    outside = np.asarray(Barrier(terms=(term,), dt=dt, check_nan=False).entry_excess(trajectory.obs)) > 0  # [T, D]
    # Bounds at (or beyond) the model's own limits: a soft_factor or margin that narrows them is a wish of the
    # spec's, which the simulator has no reason to hold.
    from_model = np.array([_at_model_limits(e.provenance) for e in barrier.entries])
    return ProbeBounds(
        steps=trajectory.steps,
        outside=float(np.mean(outside.any(axis=1))),
        by_entry={e.name: float(share) for e, share in zip(barrier.entries, outside.mean(axis=0), strict=True)},
        model_limits_outside=float(np.mean(outside[:, from_model].any(axis=1))) if from_model.any() else 0.0,
    )


def calibration_probe_bounds(resolved: ResolvedSpec) -> dict[str, ProbeBounds]:
    """:func:`probe_bounds` of each ``weight: auto`` term over its own calibration probe, by term name.

    The probe is the one calibration recorded (same env, steps and seed; :func:`record_trajectory` keeps it for
    the process, so after :func:`bfc.compiler.compile_spec` this costs no simulation).
    """
    out = {}
    for barrier in resolved.barriers:
        c = barrier.calibration
        if c is not None:
            trajectory = record_trajectory(resolved.env, c.steps, c.seed, "random")
            out[barrier.name] = probe_bounds(barrier, trajectory, resolved.dt)
    return out
