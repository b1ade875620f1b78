"""Training jobs and their results, the constants children and drivers share, and the :class:`Executor` interface."""

from __future__ import annotations

import sys
from abc import ABC, abstractmethod
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

from bfc.train.deadline import EXIT_DEADLINE, format_stop_at

if TYPE_CHECKING:
    from bfc.spec.load import LoadedSpec

__all__ = [
    "BACKENDS",
    "CHILD_ENV",
    "EXIT_LOST",
    "Executor",
    "Job",
    "JobResult",
    "PID_FILE",
    "STOP_GRACE_S",
    "run_budget",
    "train_command",
]

BACKENDS = ("local", "ray")
"""Values of ``--backend``."""
PID_FILE = "ray_worker.pid"
"""Written into the run directory by a Ray task while it runs: the pid of the Ray worker process."""
EXIT_LOST = -1
"""Exit code of a job whose process could not be started or whose Ray task was lost (see the error)."""
"""How long a TCP probe of ``--address`` may take (ray.init itself retries a dead address for minutes)."""
STOP_GRACE_S = 5.0
"""How long stopped children get between SIGTERM and SIGKILL."""
CHILD_ENV = {"PYTHONSAFEPATH": "1"}
"""Added to the environment of every child: never import modules from the working directory."""


@dataclass(frozen=True)
class Job:
    """One training run: the command that trains (and resumes) it, its run directory and log file."""

    key: str
    """Label of the run in messages and results (``vanilla/seed_0``, ``<point>/seed_1``)."""
    command: list[str]
    """The ``bfc train ... --resume`` command line; absolute paths (a Ray worker may run in another cwd)."""
    run_dir: Path
    """The run directory (created before the first attempt)."""
    log: Path | None = None
    """Where every attempt's output is appended (default ``<run_dir>/train.log``)."""
    budget: int | None = None
    """Steps the run is asked for. An attempt on a run already finished with at least that many only checks it
    (``bfc train --resume`` compares the spec with the run's lock) and writes to the log only when the check
    fails, so rerunning a finished comparison leaves its runs' files as they were. None: every attempt is logged."""

    @property
    def log_file(self) -> Path:
        """The log file of the job."""
        return self.log if self.log is not None else self.run_dir / "train.log"


@dataclass(frozen=True)
class JobResult:
    """How a job ended, after its retries."""

    key: str
    """The job's key."""
    exit_code: int
    """Exit code of the last attempt: 0 finished; > 0 the command failed; < 0 killed by signal ``-code``
    (subprocess convention) or :data:`EXIT_LOST` when it could not start or its Ray task was lost."""
    attempts: int
    """Attempts made (the first run counts)."""
    error: str | None = None
    """Why the executor, not the training, failed (could not start, Ray worker lost), if it did."""

    @property
    def ok(self) -> bool:
        """Whether the job's last attempt exited 0."""
        return self.exit_code == 0

    @property
    def stopped_for_deadline(self) -> bool:
        """Whether the training checkpointed and stopped for ``--stop-at`` (resumable; never retried)."""
        return self.exit_code == EXIT_DEADLINE

    def to_json(self) -> dict[str, Any]:
        """``{exit_code, attempts, error}`` for compare.json / sweep.json."""
        return {"exit_code": self.exit_code, "attempts": self.attempts, "error": self.error}


def train_command(
    spec: Path,
    out: Path,
    seed: int,
    timesteps: int | None,
    variant: str | None = None,
    stop_at: float | None = None,
) -> list[str]:
    """``python -m bfc.cli train SPEC [--variant V] --seed S --out OUT --resume [--timesteps T] [--stop-at W]``.

    The command of every job of ``bfc compare`` and ``bfc sweep``: with ``--resume``, a retry (or a rerun of the
    whole command) continues the run from its newest checkpoint. ``stop_at``: epoch seconds of the deadline.
    """
    cmd = [sys.executable, "-m", "bfc.cli", "train", str(spec)] + (["--variant", variant] if variant else [])
    cmd += ["--seed", str(seed), "--out", str(out), "--resume"]
    cmd += ["--timesteps", str(timesteps)] if timesteps else []
    return cmd + (["--stop-at", format_stop_at(stop_at)] if stop_at is not None else [])


def run_budget(loaded: LoadedSpec, timesteps: int | None) -> int:
    """The steps every run of a ``bfc compare`` or ``bfc sweep`` is asked for: ``timesteps``, else the spec's.

    Raises:
        BfcError: A bad ``trainer:`` section (named by file and field).
    """
    from bfc.train.config_check import parse_trainer  # the trainer checks only where a budget is asked for

    return timesteps or parse_trainer(loaded.spec.trainer, str(loaded.path)).timesteps


class Executor(ABC):
    """Runs jobs with retries; use as a context manager (:meth:`start` on enter, :meth:`close` on exit)."""

    backend: ClassVar[str]
    """``local`` | ``ray``."""

    def start(self) -> None:  # noqa: B027 - optional hook; the local executor needs none
        """Acquire what the jobs need (a Ray connection); raises :class:`BfcError` when that fails."""

    def close(self) -> None:  # noqa: B027 - optional hook
        """Release what :meth:`start` acquired."""

    def __enter__(self) -> Executor:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @abstractmethod
    def run(self, jobs: Sequence[Job], retries: int = 0) -> Iterator[JobResult]:
        """Run every job; a job that exits non-zero is run again (resuming) up to ``retries`` more times.

        A job that stopped for its deadline (:data:`bfc.train.deadline.EXIT_DEADLINE`) is not retried.

        Yields:
            One result per job, in the order the jobs end.
        """

    @abstractmethod
    def describe(self) -> dict[str, Any]:
        """The backend and its settings, recorded in compare.json / sweep.json."""
