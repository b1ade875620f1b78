"""A run directory: everything needed to understand and repeat one training run.

Files (relative to the run directory):

- ``spec.yaml``: the spec exactly as written;
- ``lock.json``: resolved spec + content hash;
- ``run.json``: identity, variant, seed, trainer config, versions, progress, status, wall time;
- ``episodes.jsonl``: one row per training episode (source of truth; appended, flushed);
- ``episodes.csv``: the same rows as CSV (rewritten at every checkpoint and at the end);
- ``evals.jsonl``: one row per deterministic evaluation episode run during training every ``trainer.eval_every``
  steps (``timesteps`` is the step count of the policy evaluated; same fields as ``bfc evaluate``'s rows);
- ``tb/``: TensorBoard events;
- ``checkpoints/``: ``ckpt_<step>_steps.zip`` (+ ``.buffer.pkl`` replay buffer) for SB3, ``ckpt_<step>_steps.pt``
  for rsl-rl; written atomically (temp + rename), the newest two kept;
- ``final/model.zip``: the final policy (``model.pt`` for rsl-rl).
"""

from __future__ import annotations

import csv
import importlib.metadata
import json
import math
import os
import platform
import re
import tempfile
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bfc.compiler.lock import write_json_atomic
from bfc.errors import BfcError

__all__ = ["RunDir", "package_versions"]

_VERSIONED = (
    "bfc", "torch", "numpy", "gymnasium", "mujoco", "stable-baselines3", "rsl-rl-lib", "pydantic", "tensordict",
)  # fmt: skip
_CKPT = re.compile(r"^ckpt_(\d+)_steps\.(zip|pt)$")


def package_versions() -> dict[str, str]:
    """Versions of Python and of bfc's main dependencies."""
    versions = {"python": platform.python_version()}
    for name in _VERSIONED:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def atomic_write_text(path: Path, text: str) -> None:
    """Write text to a temp file beside ``path``, then rename it over ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _append_jsonl(path: Path, rows: Iterable[dict[str, Any]]) -> None:
    rows = list(rows)
    if not rows:
        return
    with path.open("a", encoding="utf-8") as f:
        for row in rows:
            # NaN (no velocity, no energy meter) becomes null: strict JSON readers reject NaN.
            clean = {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in row.items()}
            f.write(json.dumps(clean) + "\n")
        f.flush()
        os.fsync(f.fileno())


def _read_jsonl(path: Path) -> list[dict[str, Any]]:
    if not path.is_file():
        return []
    rows = []
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            rows.append(json.loads(line))
        except ValueError:
            continue
    return rows


def _truncate_jsonl(path: Path, after_timestep: int) -> int:
    rows = _read_jsonl(path)
    kept = [r for r in rows if r["timesteps"] <= after_timestep]
    atomic_write_text(path, "".join(json.dumps(r) + "\n" for r in kept))
    return len(rows) - len(kept)


@dataclass(frozen=True)
class RunDir:
    """Paths and files of one run."""

    root: Path
    """The run directory."""

    @property
    def spec(self) -> Path:
        """The spec as written."""
        return self.root / "spec.yaml"

    @property
    def lock(self) -> Path:
        """Resolved spec and hash."""
        return self.root / "lock.json"

    @property
    def info(self) -> Path:
        """Identity and progress of the run."""
        return self.root / "run.json"

    @property
    def episodes_jsonl(self) -> Path:
        """Training episodes, one JSON object a line."""
        return self.root / "episodes.jsonl"

    @property
    def episodes_csv(self) -> Path:
        """Training episodes as CSV."""
        return self.root / "episodes.csv"

    @property
    def tensorboard(self) -> Path:
        """TensorBoard event directory."""
        return self.root / "tb"

    @property
    def checkpoints(self) -> Path:
        """Checkpoint directory."""
        return self.root / "checkpoints"

    @property
    def final_model(self) -> Path:
        """The final SB3 policy."""
        return self.root / "final" / "model.zip"

    def exists(self) -> bool:
        """Whether the run was started (it has a run.json)."""
        return self.info.is_file()

    def read_info(self) -> dict[str, Any]:
        """Read run.json.

        Raises:
            BfcError: Not a run directory.
        """
        try:
            return json.loads(self.info.read_text(encoding="utf-8"))
        except (OSError, ValueError) as e:
            raise BfcError(
                "not a bfc run directory (no readable run.json)",
                file=self.root,
                fix="give a directory written by `bfc train` (runs/... or --out)",
            ) from e

    def write_info(self, info: dict[str, Any]) -> None:
        """Write run.json atomically."""
        write_json_atomic(self.info, info)

    def update_info(self, **changes: Any) -> dict[str, Any]:  # noqa: ANN401
        """Merge ``changes`` into run.json."""
        info = self.read_info() | changes
        self.write_info(info)
        return info

    def add_wall_time(self, seconds: float) -> None:
        """Add training seconds to run.json's ``wall_time_s`` (called at every checkpoint, so kills lose little)."""
        info = self.read_info()
        self.write_info(info | {"wall_time_s": float(info.get("wall_time_s", 0.0)) + seconds})

    @property
    def evals_jsonl(self) -> Path:
        """Periodic deterministic evaluations during training, one episode a line."""
        return self.root / "evals.jsonl"

    def append_episodes(self, rows: Iterable[dict[str, Any]]) -> None:
        """Append rows to episodes.jsonl and flush them to disk."""
        _append_jsonl(self.episodes_jsonl, rows)

    def append_evals(self, rows: Iterable[dict[str, Any]]) -> None:
        """Append periodic-evaluation rows to evals.jsonl and flush them to disk."""
        _append_jsonl(self.evals_jsonl, rows)

    def read_episodes(self) -> list[dict[str, Any]]:
        """All rows of episodes.jsonl (a torn last line, from a kill mid-write, is skipped)."""
        return _read_jsonl(self.episodes_jsonl)

    def read_evals(self) -> list[dict[str, Any]]:
        """All rows of evals.jsonl (empty for runs without periodic evaluation)."""
        return _read_jsonl(self.evals_jsonl)

    def truncate_episodes(self, after_timestep: int) -> int:
        """Drop episode and eval rows logged after ``after_timestep`` (a resume repeats those steps).

        Returns:
            How many episode rows were dropped.
        """
        if self.evals_jsonl.is_file():
            _truncate_jsonl(self.evals_jsonl, after_timestep)
        return _truncate_jsonl(self.episodes_jsonl, after_timestep)

    def write_csv(self) -> None:
        """Rewrite episodes.csv from episodes.jsonl."""
        rows = self.read_episodes()
        columns: list[str] = []
        for row in rows:
            columns += [k for k in row if k not in columns]
        fd, tmp = tempfile.mkstemp(prefix=".episodes.csv.", suffix=".tmp", dir=self.root)
        with os.fdopen(fd, "w", newline="", encoding="utf-8") as f:
            writer = csv.DictWriter(f, fieldnames=columns)
            writer.writeheader()
            writer.writerows(rows)
        os.replace(tmp, self.episodes_csv)

    def checkpoint_path(self, step: int, suffix: str = ".zip") -> Path:
        """``checkpoints/ckpt_<step>_steps.zip`` (SB3) or ``.pt`` (rsl-rl)."""
        return self.checkpoints / f"ckpt_{step}_steps{suffix}"

    def latest_checkpoint(self) -> tuple[int, Path] | None:
        """The checkpoint with the most steps, if any."""
        if not self.checkpoints.is_dir():
            return None
        found = [(int(m.group(1)), p) for p in self.checkpoints.iterdir() if (m := _CKPT.search(p.name))]
        return max(found) if found else None

    def prune_checkpoints(self, keep: int = 2) -> None:
        """Delete all but the ``keep`` newest checkpoints (and their companions)."""
        if not self.checkpoints.is_dir():
            return
        found = sorted((int(m.group(1)), p) for p in self.checkpoints.iterdir() if (m := _CKPT.search(p.name)))
        for step, path in found[:-keep]:
            path.unlink(missing_ok=True)
            for companion in self.checkpoints.glob(f"ckpt_{step}_steps.*"):
                companion.unlink(missing_ok=True)
