"""The deploy loop's per-step log (``.npz`` or ``.jsonl``) and the metrics computed from it.

One row per control period: time, phase (``0`` ramp, ``1`` policy, ``2`` damping), the measured state (``q``,
``qd``, ``tau``, ``quat``, ``gyro``), the observation, the action (NaN outside the policy phase), the joint
targets sent (NaN while damping), the gains, the barrier's ``h`` and largest bound excess, the estimated power,
roll and pitch, the compute time, and any backend ground truth (``gt_*``, the sim's base position and velocity).

:func:`summarise_log` computes ``bfc evaluate``-style metrics from a log: energy ``sum dt * tau * qd`` (the
training env's ``energy`` is the same work summed over physics substeps; here it is sampled at the control rate),
action smoothness (mean ``|a_t - a_(t-1)|``), bound violations of the barrier's joints, ``h``, power and tilt.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import IO, Any

import numpy as np

from bfc.metrics.formulas import action_smoothness, bound_violations
from bfc.store.atomic import durable_save

__all__ = ["PHASES", "StepLog", "load_log", "summarise_log"]

PHASES = {"ramp": 0, "policy": 1, "damp": 2}


class StepLog:
    """Collects rows; ``.jsonl`` logs are also streamed (one flushed line per step), ``.npz`` written at the end.

    Args:
        path: Where to write (``.npz`` or ``.jsonl``); ``None`` keeps the rows in memory only.
        meta: Run-level facts stored with the log (manifest identity, dt, joint bounds, ...).
    """

    def __init__(self, path: str | Path | None, meta: dict[str, Any]) -> None:
        self.path = Path(path) if path is not None else None
        if self.path is not None and self.path.suffix not in {".npz", ".jsonl"}:
            raise ValueError(f"log file must end in .npz or .jsonl, got {self.path.name!r}")
        self.meta = dict(meta)
        self.rows: list[dict[str, Any]] = []
        self._stream: IO[str] | None = None
        if self.path is not None and self.path.suffix == ".jsonl":
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._stream = self.path.open("w", encoding="utf-8")
            self._stream.write(json.dumps({"meta": self.meta}) + "\n")
            self._stream.flush()

    def append(self, row: dict[str, Any]) -> None:
        """Add one step's row (scalars and ``[n]`` arrays)."""
        self.rows.append(row)
        if self._stream is not None:
            self._stream.write(json.dumps({k: _jsonable(v) for k, v in row.items()}) + "\n")
            self._stream.flush()

    def close(self, **meta: Any) -> Path | None:
        """Finish the log (``meta`` is merged into the stored meta); returns its path."""
        self.meta.update(meta)
        if self.path is None:
            return None
        if self._stream is not None:
            self._stream.write(json.dumps({"meta": {k: _jsonable(v) for k, v in self.meta.items()}}) + "\n")
            self._stream.close()
            self._stream = None
            return self.path
        arrays = self.arrays()
        meta = np.array(json.dumps({k: _jsonable(v) for k, v in self.meta.items()}))

        def save(tmp: Path) -> None:
            with tmp.open("wb") as f:  # a file object: np.savez would append ".npz" to a path that lacks it
                np.savez(f, meta=meta, **arrays)

        durable_save(self.path, save, unique_tmp=True)
        return self.path

    def arrays(self) -> dict[str, np.ndarray]:
        """The rows as arrays, one per column: scalars ``[T]``, vectors ``[T, n]``."""
        return _stack(self.rows)


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return [None if not math.isfinite(float(v)) else float(v) for v in value.reshape(-1)]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    return value


def _stack(rows: list[dict[str, Any]]) -> dict[str, np.ndarray]:
    if not rows:
        return {}
    keys = list(dict.fromkeys(k for row in rows for k in row))
    out = {}
    for key in keys:
        values = [row.get(key) for row in rows]
        first = next((v for v in values if v is not None), None)
        width = len(first) if isinstance(first, list | tuple | np.ndarray) else None
        if width is None:
            out[key] = np.array([np.nan if v is None else float(v) for v in values])
        else:
            out[key] = np.array(
                [[np.nan] * width if v is None else [np.nan if x is None else float(x) for x in v] for v in values]
            )
    return out


def load_log(path: str | Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Read a deploy log; returns its columns (``[T]`` / ``[T, n]``) and its meta."""
    path = Path(path)
    if path.suffix == ".npz":
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            return {k: data[k] for k in data.files if k != "meta"}, meta
    meta: dict[str, Any] = {}
    rows = []
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            item = json.loads(line)
        except ValueError:
            continue  # a torn last line
        if "meta" in item and len(item) == 1:
            meta.update(item["meta"])
        else:
            rows.append(item)
    return _stack(rows), meta


def _tracking(cols: dict[str, np.ndarray], meta: dict[str, Any], pol: np.ndarray) -> dict[str, float]:
    """Velocity tracking over the policy phase, from sim ground truth rotated into the body's heading.

    ``mean_forward_velocity`` is the mean body-frame ``v_x``; ``tracking_error`` the mean ``|(v_x, v_y) - (c_x,
    c_y)|`` and ``tracking_error_vx`` the mean ``|v_x - c_x|`` against the run's command. Empty without ground
    truth (real robot, replays) or a policy phase.
    """
    if not pol.any() or "gt_base_vx" not in cols or "gt_base_vy" not in cols or "quat" not in cols:
        return {}
    w, x, y, z = (cols["quat"][pol, k] for k in range(4))
    yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))  # heading of the IMU orientation
    vx_world, vy_world = cols["gt_base_vx"][pol], cols["gt_base_vy"][pol]
    vx = np.cos(yaw) * vx_world + np.sin(yaw) * vy_world
    vy = -np.sin(yaw) * vx_world + np.cos(yaw) * vy_world
    out = {"mean_forward_velocity": float(np.nanmean(vx))}
    command = meta.get("command")
    if command is not None and len(command) >= 2:
        out["tracking_error"] = float(np.nanmean(np.hypot(vx - command[0], vy - command[1])))
        out["tracking_error_vx"] = float(np.nanmean(np.abs(vx - command[0])))
    return out


def summarise_log(path: str | Path) -> dict[str, Any]:
    """Metrics of one deploy log.

    Returns:
        ``steps``, ``ramp_steps``, ``policy_steps``, ``damping_steps``, ``duration_s``; over the policy phase:
        ``energy_J`` (``sum dt * sum_j tau_j qd_j``), ``energy_abs_J`` (with ``|tau qd|``), ``mean_power_W``,
        ``max_power_W``, ``action_change`` (mean ``|a_t - a_(t-1)|``), ``max_abs_action``,
        ``violation_fraction`` and ``max_excess`` (joints outside the barrier bounds), ``min_h``, ``mean_h``;
        over the whole log: ``max_tilt_rad``; ``trip`` (reason and message, or ``None``); and from sim ground
        truth where logged: ``distance_x_m``, ``mean_vx``, ``final_base_height``, ``min_base_height`` and
        ``mean_base_height`` (policy phase), ``rest_base_height`` (the last row, after damping);
        ``energy_per_step`` (``energy_abs_J`` per policy step) and, with sim ground truth,
        ``mean_forward_velocity``, ``tracking_error`` and ``tracking_error_vx`` (see :func:`_tracking`).
    """
    cols, meta = load_log(path)
    n = int(cols["step"].shape[0]) if "step" in cols else 0
    dt = float(meta.get("dt", 0.02))
    phase = cols.get("phase", np.zeros(0))
    pol = phase == PHASES["policy"]
    out: dict[str, Any] = {
        "steps": n,
        "ramp_steps": int(np.sum(phase == PHASES["ramp"])),
        "policy_steps": int(np.sum(pol)),
        "damping_steps": int(np.sum(phase == PHASES["damp"])),
        "duration_s": n * dt,
        "trip": meta.get("trip"),
    }
    nan = math.nan
    if n == 0:
        return out
    tilt = np.maximum(np.abs(cols["roll"]), np.abs(cols["pitch"]))
    out["max_tilt_rad"] = float(np.nanmax(tilt)) if np.isfinite(tilt).any() else nan
    if pol.any():
        work = cols["tau"][pol] * cols["qd"][pol]
        out["energy_J"] = float(dt * np.nansum(work))
        out["energy_abs_J"] = float(dt * np.nansum(np.abs(work)))
        out["mean_power_W"] = float(np.nanmean(cols["power"][pol]))
        out["max_power_W"] = float(np.nanmax(cols["power"][pol]))
        change, biggest = action_smoothness(cols["action"][pol])
        out["action_change"], out["max_abs_action"] = change, biggest
        lower = np.array([-np.inf if v is None else v for v in meta.get("joint_lower", [])], dtype=np.float64)
        upper = np.array([np.inf if v is None else v for v in meta.get("joint_upper", [])], dtype=np.float64)
        if lower.size == cols["q"].shape[1]:
            frac, worst = bound_violations(cols["q"][pol], lower, upper)
            out["violation_fraction"], out["max_excess"] = frac, worst
        h = cols["h"][pol]
        out["min_h"] = float(np.nanmin(h)) if np.isfinite(h).any() else nan
        out["mean_h"] = float(np.nanmean(h)) if np.isfinite(h).any() else nan
    else:
        for key in ("energy_J", "energy_abs_J", "mean_power_W", "max_power_W", "action_change", "max_abs_action"):
            out[key] = nan
    if "gt_base_x" in cols and pol.any():
        x = cols["gt_base_x"][pol]
        out["distance_x_m"] = float(x[-1] - x[0])
        out["mean_vx"] = float(np.nanmean(cols["gt_base_vx"][pol])) if "gt_base_vx" in cols else nan
    if pol.any():
        out["energy_per_step"] = out["energy_abs_J"] / int(np.sum(pol))
    out |= _tracking(cols, meta, pol)
    if "gt_base_z" in cols:
        z = cols["gt_base_z"]
        out["final_base_height"] = float(z[pol][-1]) if pol.any() else nan
        out["min_base_height"] = float(np.nanmin(z[pol])) if pol.any() else nan
        out["mean_base_height"] = float(np.nanmean(z[pol])) if pol.any() else nan  # posture: a crouch shows here
        out["rest_base_height"] = float(z[-1])
    return out
