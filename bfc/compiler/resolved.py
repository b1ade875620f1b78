"""The resolved spec: every bound, index and parameter made explicit, with where it came from.

It is what ``bfc compile`` writes to the lock file (with a content hash) and what every later stage
(inject, train, deploy) reads; nothing downstream goes back to the user's YAML.
"""

from __future__ import annotations

import hashlib
import json
import math
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from bfc.spec.models import EnvSpec

__all__ = ["BoundProvenance", "Calibration", "ResolvedBarrier", "ResolvedEntry", "ResolvedSpec"]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class BoundProvenance(_Model):
    """Where one entry's bounds came from."""

    source: Literal["robot", "spec"] = Field(description="Robot joint limits, or explicit bounds in the spec.")
    file: str | None = Field(default=None, description="Robot file (relative to the spec) or env id.")
    joint: str | None = Field(default=None, description="Joint the limit belongs to.")
    raw_lower: float | None = Field(default=None, description="Lower limit as written in the file.")
    raw_upper: float | None = Field(default=None, description="Upper limit as written in the file.")
    raw_unit: str | None = Field(default=None, description="Unit of the raw values (rad, deg, m).")
    hard_lower: float | None = Field(default=None, description="Hard lower limit in rad or m.")
    hard_upper: float | None = Field(default=None, description="Hard upper limit in rad or m.")
    lower_from: str | None = Field(default=None, description="Source of the hard lower limit (several sources).")
    upper_from: str | None = Field(default=None, description="Source of the hard upper limit (several sources).")
    soft_factor: float = Field(default=1.0, description="Soft factor applied around the midpoint.")
    margin: float = Field(default=0.0, description="Margin subtracted from each side after the soft factor.")


class ResolvedEntry(_Model):
    """One constrained state entry."""

    name: str = Field(description="Joint name, or the observation entry's name / 'obs[i]'.")
    obs_index: int = Field(description="Index of the entry in the observation.")
    velocity_index: int | None = Field(default=None, description="Index of its rate in the observation.")
    obs_offset: float = Field(default=0.0, description="physical = obs / obs_scale + obs_offset.")
    obs_scale: float = Field(default=1.0, description="Scale the env applies to the position.")
    velocity_scale: float = Field(default=1.0, description="Scale the env applies to the rate.")
    lower: float = Field(description="Lower bound used by the barrier (physical units).")
    upper: float = Field(description="Upper bound used by the barrier (physical units).")
    nominal: float | None = Field(default=None, description="Nominal (default / reset) value of the entry.")
    nominal_source: str | None = Field(default=None, description="Where the nominal value came from.")
    nominal_inside: bool | None = Field(default=None, description="Whether the nominal value is inside.")
    provenance: BoundProvenance


class Calibration(_Model):
    """Where a ``weight: auto`` came from: the probe rollout and the two magnitudes it measured."""

    target: float = Field(description="Wanted ratio mean |r_BF| / mean |r_task| under the probe.")
    steps: int = Field(description="Env steps of the probe (all envs together).")
    seed: int = Field(description="Seed of the probe's resets and random actions.")
    actions: Literal["random"] = Field(default="random", description="Actions of the probe.")
    episodes: int = Field(description="Episodes the probe started (one per env at least).")
    task_mean_abs: float = Field(description="Mean |task reward| per step under the probe.")
    barrier_mean_abs: float = Field(description="Mean |r_BF| per step of this term at weight 1 (times dt if scaled).")
    weight: float = Field(description="target * task_mean_abs / barrier_mean_abs.")


class ResolvedBarrier(_Model):
    """One barrier term with everything explicit.

    Deploy bundles embed these records too (``manifest.json`` format 3, :mod:`bfc.deploy.manifest`), so its
    serialised form is part of two formats: a change to it changes lock hashes and bundle digests alike.
    """

    name: str
    kernel: str = Field(description="Registered kernel name or 'module:function'.")
    params: dict[str, float] = Field(description="Kernel keyword parameters, guards included.")
    gamma: float
    weight: float
    calibration: Calibration | None = Field(
        default=None,
        exclude_if=lambda value: value is None,  # absent from dumps when unset: older locks keep their hashes
        description="The probe that set the weight (weight: auto), else absent.",
    )
    hdot: Literal["analytic", "finite_difference", "difference", "none"]
    max_rate: float
    entries: list[ResolvedEntry]
    warnings: list[str] = Field(default_factory=list, description="Problems reported but allowed by the spec.")


class ResolvedSpec(_Model):
    """A spec after resolution; serialised as the lock file."""

    bfc_version: str
    spec_file: str | None = Field(description="Spec file name as given (for humans).")
    spec_sha256: str = Field(description="SHA-256 of the spec text as written.")
    env: EnvSpec
    obs_dim: int
    dt: float
    dt_source: str
    robot: str | list[str] | None
    robot_kind: str | None
    scale_by_dt: bool
    barriers: list[ResolvedBarrier]
    trainer: dict[str, Any] | None = None

    def content_hash(self) -> str:
        """SHA-256 of the resolved content (canonical JSON), independent of bfc version and file location."""
        payload = self.model_dump(mode="json", exclude={"bfc_version", "spec_file"})
        return _sha256(payload)

    def accepted_hashes(self) -> set[str]:
        """Hashes a lock of this content may carry.

        :meth:`content_hash`, and, when no entry has ``lower_from`` / ``upper_from`` set, the hash bfc wrote
        before those provenance fields existed (the locks of older runs).
        """
        payload = self.model_dump(mode="json", exclude={"bfc_version", "spec_file"})
        hashes = {_sha256(payload)}
        if not _has_provenance_sources(payload):
            _drop_provenance_sources(payload)
            hashes.add(_sha256(payload))
        return hashes

    def trains_like(self, other: ResolvedSpec) -> bool:
        """True when ``other`` trains exactly what this spec trains: equal resolved content, spec text aside.

        A comment or layout edit of the spec file changes ``spec_sha256`` and so :meth:`content_hash`, but not
        one bound, weight, env setting or trainer field; ``bfc train --resume`` accepts such an edit, and one of
        ``trainer.timesteps`` alone (the budget, as ``--timesteps`` changes it). Provenance
        sources (``lower_from`` / ``upper_from``) are compared only when both sides record them (older locks lack
        them, see :meth:`accepted_hashes`). A ``weight: auto`` barrier's measured figures (its weight and
        calibration) are compared to a relative :data:`CALIBRATION_RTOL`, everything else exactly.
        """
        mine, theirs = _training_payload(self), _training_payload(other)
        if not (_has_provenance_sources(mine) and _has_provenance_sources(theirs)):
            _drop_provenance_sources(mine)
            _drop_provenance_sources(theirs)
        _align_calibrations(mine, theirs)
        return mine == theirs

    def lock(self) -> dict[str, Any]:
        """The lock file's content: the resolved spec plus its hash."""
        return {"hash": self.content_hash(), "resolved": self.model_dump(mode="json", by_alias=True)}


def _sha256(payload: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(payload, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def _training_payload(resolved: ResolvedSpec) -> dict[str, Any]:
    """The resolved content that decides what is trained: no bfc version, file name, spec-text digest or budget.

    ``trainer.timesteps`` is how far to train, not what: ``bfc train --resume --timesteps N`` extends a run, so
    a spec whose only change is its budget extends it too. (No schedule in bfc depends on the total: learning
    rates are constants or rsl-rl's KL-adaptive one.)
    """
    payload = resolved.model_dump(mode="json", exclude={"bfc_version", "spec_file", "spec_sha256"})
    if isinstance(payload.get("trainer"), dict):
        payload["trainer"].pop("timesteps", None)
    return payload


CALIBRATION_RTOL = 1e-6
"""Relative tolerance for a ``weight: auto`` probe's figures when a run is resumed.

The probe is a float64 simulation, and its sums differ in the last digits between CPUs: the Go1 velocity spec's
weight came out 0.04597898847 on the machine that trained it and 0.04597898851 on the next one (6.6e-10 relative),
which made ``--resume`` refuse finished runs. 1e-6 is far above that noise and far below any change that
trains something else.
"""


def _align_calibrations(mine: dict[str, Any], theirs: dict[str, Any]) -> None:
    """Copy ``mine``'s calibrated figures into ``theirs`` where the two agree to :data:`CALIBRATION_RTOL`.

    Only barriers that both sides calibrated are touched, so a weight set by hand is still compared exactly;
    figures that differ by more are left as they are and make the payloads unequal.
    """
    # Lists of unequal length make the payloads unequal anyway, so zip may stop at the shorter one.
    for own, other in zip(mine.get("barriers", []), theirs.get("barriers", []), strict=False):
        own_cal, other_cal = own.get("calibration"), other.get("calibration")
        if not (isinstance(own_cal, dict) and isinstance(other_cal, dict)):
            continue
        pairs = [(own, other, "weight")] + [(own_cal, other_cal, key) for key in own_cal]
        for a, b, key in pairs:
            x, y = a.get(key), b.get(key)
            if isinstance(x, float) and isinstance(y, float) and math.isclose(x, y, rel_tol=CALIBRATION_RTOL):
                b[key] = x


def _provenances(payload: dict[str, Any]) -> list[dict[str, Any]]:
    return [entry["provenance"] for barrier in payload["barriers"] for entry in barrier["entries"]]


def _has_provenance_sources(payload: dict[str, Any]) -> bool:
    return any(p.get("lower_from") is not None or p.get("upper_from") is not None for p in _provenances(payload))


def _drop_provenance_sources(payload: dict[str, Any]) -> None:
    for provenance in _provenances(payload):
        provenance.pop("lower_from", None)
        provenance.pop("upper_from", None)
