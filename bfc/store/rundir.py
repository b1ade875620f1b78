"""A run directory: everything needed to understand and repeat one training run.

Files (relative to the run directory):

- ``spec.yaml``: the spec exactly as written;
- ``lock.json``: resolved spec + content hash;
- ``run.json``: identity, variant, seed, trainer config, versions, progress, status, wall time (of the attempt the
  final policy comes from; ``wall_time_lost_s``: attempts trained again from step 0, see :meth:`RunDir.start_over`);
- ``episodes.jsonl``: one row per training episode (source of truth; appended, flushed);
- ``episodes.csv``: the same rows as CSV (rewritten at every checkpoint and at the end);
- ``evals.jsonl``: one row per deterministic evaluation episode run during training every ``trainer.eval_every``
  steps (``timesteps`` is the step count of the policy evaluated; same fields as ``bfc evaluate``'s rows);
- ``tb/``: TensorBoard events (a training that starts over, having no checkpoint, deletes the stopped attempt's);
- ``checkpoints/``: ``ckpt_<step>_steps.zip`` (+ ``.buffer.pkl`` replay buffer) for SB3, ``ckpt_<step>_steps.pt``
  for rsl-rl; the newest two kept, their SHA-256 in run.json's ``checkpoint_sha256`` (written after them);
- ``final/model.zip``: the final policy (``model.pt`` for rsl-rl);
- ``.bfc-run.lock``: held (flock) by the one process writing the directory; holds its PID, host and start time.

Safety (what "never lose or mix data" means here):

- One writer: ``bfc train`` holds :meth:`RunDir.hold` from before its first write to its last; a second
  ``bfc train --resume`` into the directory is refused (naming the holder's PID) instead of appending duplicates.
- Only run directories are written: an existing directory without run.json is used only when it is empty (or holds
  only what :mod:`bfc.experiment.executor` puts there before the run starts), see :meth:`RunDir.check_usable`.
- Durable files: every file is written to a temp file, fsynced, renamed over the old one, and the directory fsynced;
  episode rows are appended and fsynced, and a failed append is cut back so no torn row is left for the next one
  to glue onto. A write that fails (disk full) is a :class:`BfcError` and leaves no temp file behind.
- Verified checkpoints: a resume hashes the newest checkpoint against run.json's ``checkpoint_sha256`` (one
  without a hash, from an older bfc or cut short, must at least be an intact zip); a corrupt one is renamed
  ``*.corrupt``, a warning goes to stderr (train.log) and run.json's ``warnings``, and the previous one is used.
- Checked status: run.json saying ``finished`` while its final policy is missing reads as ``interrupted``
  (:meth:`RunDir.effective_status`).
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import importlib.metadata
import io
import json
import os
import platform
import re
import socket
import sys
import time
import zipfile
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bfc.errors import BfcError
from bfc.store.atomic import append_jsonl, atomic_write_text, write_json_atomic

__all__ = [
    "EXECUTOR_FILES",
    "LOCK_NAME",
    "RunDir",
    "file_sha256",
    "package_versions",
]

_VERSIONED = (
    "bfc", "torch", "numpy", "gymnasium", "mujoco", "stable-baselines3", "rsl-rl-lib", "pydantic", "tensordict",
)  # fmt: skip
_CKPT = re.compile(r"^ckpt_(\d+)_steps\.(zip|pt)$")
LOCK_NAME = ".bfc-run.lock"
"""The run directory's lock file (see :meth:`RunDir.hold`)."""
EXECUTOR_FILES = frozenset({"train.log", "ray_worker.pid"})
"""What :mod:`bfc.experiment.executor` writes into a run directory before ``bfc train`` starts (log, PID_FILE)."""
_HASH_CHUNK = 1 << 20


def package_versions() -> dict[str, str]:
    """Versions of Python and of bfc's main dependencies."""
    versions = {"python": platform.python_version()}
    for name in _VERSIONED:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def file_sha256(path: Path) -> str:
    """SHA-256 of a file's bytes, read in chunks (policies and checkpoints are megabytes)."""
    digest = hashlib.sha256()
    with path.open("rb") as f:
        while chunk := f.read(_HASH_CHUNK):
            digest.update(chunk)
    return digest.hexdigest()


def _nonempty_file(path: Path) -> bool:
    try:
        return path.is_file() and path.stat().st_size > 0
    except OSError:
        return False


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

    @property
    def lock_file(self) -> Path:
        """The lock held by the process writing the run (see :meth:`hold`)."""
        return self.root / LOCK_NAME

    def exists(self) -> bool:
        """Whether the run was started (it has a run.json)."""
        return self.info.is_file()

    def _read_recorded(self) -> dict[str, Any]:
        """run.json as written (no cross-checks): what updates start from."""
        try:
            return json.loads(self.info.read_text(encoding="utf-8"))
        except (OSError, ValueError) as e:
            raise BfcError(
                "not a bfc run directory (no readable run.json)",
                file=self.root,
                fix="give a directory written by `bfc train` (runs/... or --out)",
            ) from e

    def read_info(self) -> dict[str, Any]:
        """Read run.json, its ``status`` checked against the files (:meth:`effective_status`).

        When the files contradict run.json, ``status`` is the effective one and ``status_recorded`` /
        ``status_note`` say what run.json said and why it was not believed.

        Raises:
            BfcError: Not a run directory.
        """
        info = self._read_recorded()
        status = self.effective_status(info)
        if status != info.get("status"):
            note = f"run.json says {info.get('status')}, but its final policy {info.get('final_model')} is missing"
            info = info | {"status": status, "status_recorded": info.get("status"), "status_note": note}
        return info

    @staticmethod
    def is_done(info: dict[str, Any], timesteps: int) -> bool:
        """Whether a run whose :meth:`read_info` is ``info`` has nothing left to train for ``timesteps`` steps.

        Finished (its final policy present, as :meth:`read_info` checks) with at least ``timesteps`` steps: the
        rule by which ``bfc train --resume`` returns at once and ``--pending`` leaves a run out.
        """
        return info.get("status") == "finished" and (info.get("timesteps_done") or 0) >= timesteps

    def effective_status(self, info: dict[str, Any]) -> str | None:
        """run.json's ``status``, except ``interrupted`` for a ``finished`` run whose final policy file is missing.

        ``finished`` is written after the final policy, so a missing (or empty) one means the directory was
        damaged or copied in part; a resume writes it again.
        """
        status = info.get("status")
        final = info.get("final_model")
        if status == "finished" and isinstance(final, str) and not _nonempty_file(self.root / final):
            return "interrupted"
        return status

    def write_info(self, info: dict[str, Any]) -> None:
        """Write run.json atomically and durably."""
        write_json_atomic(self.info, info)

    def update_info(self, **changes: Any) -> dict[str, Any]:
        """Merge ``changes`` into run.json."""
        info = self._read_recorded() | changes
        self.write_info(info)
        return info

    def add_wall_time(self, seconds: float) -> None:
        """Add training seconds to run.json's ``wall_time_s`` (called at every checkpoint, so kills lose little)."""
        info = self._read_recorded()
        self.write_info(info | {"wall_time_s": float(info.get("wall_time_s", 0.0)) + seconds})

    def warn(self, message: str) -> None:
        """Print a warning on stderr (train.log under ``bfc compare``) and append it to run.json's ``warnings``."""
        print(f"warning: {self.root}: {message}", file=sys.stderr, flush=True)
        if self.exists():
            info = self._read_recorded()
            entry = {"time": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "message": message}
            self.write_info(info | {"warnings": [*info.get("warnings", []), entry]})

    # ----------------------------------------------------------------------------------- one writer, runs only

    def check_usable(self) -> None:
        """Refuse a ``--out`` that exists and is not a run directory, before anything is written there.

        Usable: a missing or empty directory, a run directory (run.json), one whose start was cut short (it has
        the lock file, created before anything else), or one holding only :data:`EXECUTOR_FILES`.

        Raises:
            BfcError: ``root`` is a file, or a directory with other files (a user's directory: bfc would
                overwrite spec.yaml and final/ there, and resume from a stray checkpoint).
        """
        if not self.root.exists() and not self.root.is_symlink():
            return
        if not self.root.is_dir():
            raise BfcError(
                "--out exists and is not a directory",
                file=self.root,
                field="--out",
                fix="give a new or empty directory (or a run directory with --resume)",
            )
        if self.exists():
            return
        try:
            names = sorted(p.name for p in self.root.iterdir())
        except OSError as e:
            raise BfcError(f"cannot list --out ({e.strerror})", file=self.root, field="--out") from e
        foreign = [n for n in names if n not in EXECUTOR_FILES and n != LOCK_NAME]
        if foreign and LOCK_NAME not in names:
            shown = ", ".join(foreign[:5]) + (f" and {len(foreign) - 5} more" if len(foreign) > 5 else "")
            raise BfcError(
                f"--out is an existing directory that is not a bfc run directory (no run.json; it holds {shown})",
                file=self.root,
                field="--out",
                fix="choose a new or empty directory: bfc writes spec.yaml, run.json, checkpoints/ and final/ there",
            )

    def lock_holder(self) -> str:
        """Who holds the lock, as its lock file says (``PID 123 on host since ...``), for messages."""
        try:
            holder = json.loads(self.lock_file.read_text(encoding="utf-8"))
            return f"PID {int(holder['pid'])} on {holder.get('host', '?')} since {holder.get('since', '?')}"
        except (OSError, ValueError, KeyError, TypeError):
            return "PID unknown (the lock file names none yet)"

    @contextlib.contextmanager
    def hold(self) -> Iterator[None]:
        """Hold the run directory's exclusive lock (created with the directory) while the body writes it.

        The lock is an flock on :data:`LOCK_NAME`: the kernel drops it when the holder exits, however it exits
        (a kill -9 leaves no stale lock). The holder's PID, host and start time are written into the file.

        Raises:
            BfcError: Another process holds it (named by PID), or it cannot be created.
        """
        from filelock import FileLock, Timeout

        def note_holder(fd: int) -> None:
            holder = {"pid": os.getpid(), "host": socket.gethostname(), "since": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
            os.ftruncate(fd, 0)
            os.pwrite(fd, (json.dumps(holder) + "\n").encode("utf-8"), 0)

        lock = FileLock(self.lock_file, timeout=0, thread_local=False, on_acquired=note_holder)
        try:
            self.root.mkdir(parents=True, exist_ok=True)
            lock.acquire()
        except Timeout:
            raise BfcError(
                f"another process is writing this run directory ({self.lock_holder()})",
                file=self.root,
                field="--out",
                fix="wait for it to end (or stop it) before resuming, or give another --out for a new run",
            ) from None
        except OSError as e:
            raise BfcError(
                f"cannot lock the run directory ({e.strerror or e})",
                file=self.lock_file,
                fix="use a directory on a local disk or a filesystem with flock (bfc allows one writer per run)",
            ) from e
        try:
            yield
        finally:
            lock.release()

    @property
    def evals_jsonl(self) -> Path:
        """Periodic deterministic evaluations during training, one episode a line."""
        return self.root / "evals.jsonl"

    def append_episodes(self, rows: Iterable[dict[str, Any]]) -> None:
        """Append rows to episodes.jsonl and flush them to disk."""
        append_jsonl(self.episodes_jsonl, rows)

    def append_evals(self, rows: Iterable[dict[str, Any]]) -> None:
        """Append periodic-evaluation rows to evals.jsonl and flush them to disk."""
        append_jsonl(self.evals_jsonl, rows)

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

    def start_over(self) -> tuple[int, int]:
        """Forget what an attempt stopped before its first checkpoint logged: it is trained again from step 0.

        Drops every episode and eval row, and deletes the TensorBoard event files under ``tb/`` (otherwise
        TensorBoard draws the lost attempt's curve over the new one, at the same steps). Call it before the trainer
        opens its own event file. run.json's ``wall_time_s`` (the training time of the steps the final policy comes
        from, which the reports compare) goes back to 0; the lost attempt's seconds are added to
        ``wall_time_lost_s``, so the cost of the attempt stays on record.

        Returns:
            ``(episode rows dropped, event files deleted)``.
        """
        events = sorted(self.tensorboard.rglob("*tfevents*")) if self.tensorboard.is_dir() else []
        for path in events:
            path.unlink()
        if self.exists():
            info = self._read_recorded()
            if lost := float(info.get("wall_time_s") or 0.0):
                earlier = float(info.get("wall_time_lost_s") or 0.0)
                self.write_info(info | {"wall_time_s": 0.0, "wall_time_lost_s": earlier + lost})
        return self.truncate_episodes(0), len(events)

    def write_csv(self) -> None:
        """Rewrite episodes.csv from episodes.jsonl."""
        rows = self.read_episodes()
        columns: list[str] = []
        for row in rows:
            columns += [k for k in row if k not in columns]
        text = io.StringIO(newline="")
        writer = csv.DictWriter(text, fieldnames=columns)
        writer.writeheader()
        writer.writerows(rows)
        atomic_write_text(self.episodes_csv, text.getvalue())

    def checkpoint_path(self, step: int, suffix: str = ".zip") -> Path:
        """``checkpoints/ckpt_<step>_steps.zip`` (SB3) or ``.pt`` (rsl-rl)."""
        return self.checkpoints / f"ckpt_{step}_steps{suffix}"

    def latest_checkpoint(self) -> tuple[int, Path] | None:
        """The checkpoint with the most steps, if any."""
        if not self.checkpoints.is_dir():
            return None
        found = [(int(m.group(1)), p) for p in self.checkpoints.iterdir() if (m := _CKPT.search(p.name))]
        return max(found) if found else None

    @property
    def eval_summary(self) -> Path:
        """``eval/summary.json``, written by ``bfc evaluate``."""
        return self.root / "eval" / "summary.json"

    def final_policy(self) -> Path | None:
        """The final policy that exists: ``final/model.zip`` (SB3) or ``final/model.pt`` (rsl-rl), else None."""
        for path in (self.final_model, self.root / "final" / "model.pt"):
            if path.is_file():
                return path
        return None

    def final_policy_sha256(self) -> str | None:
        """SHA-256 of :meth:`final_policy`, or None when the run has none."""
        final = self.final_policy()
        return None if final is None else file_sha256(final)

    def eval_is_stale(self) -> bool:
        """Whether ``eval/summary.json`` exists but evaluated another policy than the final one.

        By content, not file times: a git checkout gives every file the time it was checked out, so a committed
        run's final policy may look newer than its evaluation. A summary records the SHA-256 of the policy it
        evaluated (``model_sha256``). One written before that field existed is current when it names the
        final policy and no later finish recorded a digest of a new one (run.json's ``final_sha256``, written
        by every finish since).
        """
        final = self.final_policy()
        if not self.eval_summary.is_file() or final is None:
            return False
        try:
            summary = json.loads(self.eval_summary.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return True
        if not isinstance(summary, dict):
            return True
        if "model_sha256" in summary:  # the policy is hashed only here: a legacy summary needs no digest
            return summary["model_sha256"] != file_sha256(final)
        info = self._read_recorded()
        return summary.get("model") != info.get("final_model") or info.get("final_sha256") is not None

    def rsl_rl_policy(self) -> Path:
        """The rsl-rl policy to load: ``final/model.pt``, else the newest ``.pt`` checkpoint.

        Raises:
            BfcError: The run has neither.
        """
        final = self.root / "final" / "model.pt"
        if final.is_file():
            return final
        latest = self.latest_checkpoint()
        if latest is None or latest[1].suffix != ".pt":
            raise BfcError(
                "the run has no final policy (final/model.pt) and no .pt checkpoint",
                file=self.root,
                fix="train it first (`bfc train`), or wait for its first checkpoint under checkpoints/",
            )
        return latest[1]

    def _recorded_hashes(self) -> dict[str, str]:
        """run.json's ``checkpoint_sha256``: file name -> SHA-256 of each checkpoint file, written after the file."""
        try:
            hashes = self._read_recorded().get("checkpoint_sha256")
        except BfcError:
            return {}
        return dict(hashes) if isinstance(hashes, dict) else {}

    def unseal_checkpoint(self, step: int) -> None:
        """Forget checkpoint ``step``'s hashes before its files are written again (stale ones would not match)."""
        hashes = self._recorded_hashes()
        kept = {name: digest for name, digest in hashes.items() if not name.startswith(f"ckpt_{step}_steps.")}
        if kept != hashes:
            self.update_info(checkpoint_sha256=kept)

    def seal_checkpoint(self, step: int, files: Iterable[Path]) -> None:
        """Record the SHA-256 of the checkpoint's files in run.json, after they are written (a resume checks them).

        Hashes of files that no longer exist (pruned checkpoints) are dropped at the same time.

        Raises:
            BfcError: run.json cannot be written (disk full, ...).
        """
        hashes = {
            name: digest for name, digest in self._recorded_hashes().items() if (self.checkpoints / name).is_file()
        }
        self.update_info(checkpoint_sha256=hashes | {path.name: file_sha256(path) for path in files})

    def _checkpoint_problem(self, step: int, path: Path) -> str | None:
        """Why the checkpoint cannot be loaded (None when it is intact)."""
        hashes = {name: digest for name, digest in self._recorded_hashes().items()
                  if name.startswith(f"ckpt_{step}_steps.")}  # fmt: skip
        if path.name in hashes:
            for name, digest in sorted(hashes.items()):
                file = self.checkpoints / name
                if not file.is_file():
                    return f"{name} is missing"
                if file_sha256(file) != digest:
                    return f"{name} does not match its SHA-256 in run.json (truncated or changed since written)"
            return None
        # No hash (an older bfc, or a kill between the file and run.json's update): the zip must at least be intact.
        try:
            with zipfile.ZipFile(path) as archive:
                bad = archive.testzip()
        except (OSError, zipfile.BadZipFile, EOFError, ValueError) as e:
            return f"not a readable zip ({e})"
        return None if bad is None else f"member {bad} fails its CRC check"

    def _set_aside(self, step: int) -> None:
        """Rename every file of checkpoint ``step`` to ``*.corrupt`` (kept for inspection, never loaded)."""
        for file in self.checkpoints.glob(f"ckpt_{step}_steps.*"):
            if not file.name.endswith(".corrupt"):
                os.replace(file, file.with_name(file.name + ".corrupt"))

    def resume_checkpoint(self) -> tuple[int, Path] | None:
        """The newest intact checkpoint, setting corrupt newer ones aside with a warning (:meth:`warn`).

        Returns:
            ``(step, path)``, or None when there is no checkpoint.

        Raises:
            BfcError: There are checkpoints, and every one of them is corrupt.
        """
        problems = []
        while (latest := self.latest_checkpoint()) is not None:
            step, path = latest
            problem = self._checkpoint_problem(step, path)
            if problem is None:
                return step, path
            self._set_aside(step)
            problems.append(f"{path.name}: {problem}")
            self.warn(f"checkpoint {path.name} is corrupt ({problem}); set aside as *.corrupt, trying an older one")
        if problems:
            raise BfcError(
                f"every checkpoint of the run is corrupt ({'; '.join(problems)})",
                file=self.checkpoints,
                fix="start a new run with another --out (or move this run's checkpoints/ away to train it anew)",
            )
        return None

    def prune_checkpoints(self, keep: int = 2) -> None:
        """Delete all but the ``keep`` newest checkpoints (and their companions)."""
        if not self.checkpoints.is_dir():
            return
        found = sorted((int(m.group(1)), p) for p in self.checkpoints.iterdir() if (m := _CKPT.search(p.name)))
        for step, path in found[:-keep]:
            path.unlink(missing_ok=True)
            for companion in self.checkpoints.glob(f"ckpt_{step}_steps.*"):
                companion.unlink(missing_ok=True)
