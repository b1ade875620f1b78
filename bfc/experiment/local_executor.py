"""Jobs as local subprocesses: :func:`run_attempt` and :class:`LocalExecutor`, ``jobs`` attempts at a time.

An attempt is a ``bfc train`` child in its own process group that dies with its driver (see
:mod:`bfc.experiment.executor`).
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed
from typing import Any

from bfc.errors import BfcError
from bfc.experiment.jobs import CHILD_ENV, EXIT_LOST, STOP_GRACE_S, Executor, Job, JobResult
from bfc.store.rundir import RunDir
from bfc.train.deadline import EXIT_DEADLINE

__all__ = ["LocalExecutor", "StoppedError", "run_attempt"]


def _die_with_parent() -> Callable[[], None] | None:
    """A ``preexec_fn`` that makes the child get SIGKILL when the process that started it dies (Linux only).

    Without it a Ray worker killed mid-run (OOM, ``kill -9``, node drain) leaves its ``bfc train`` child running
    as an orphan, and Ray's retry then trains a second process into the same run directory. libc and its
    ``prctl`` are looked up here, before the fork: the child of a multi-threaded process should do as little
    as possible between fork and exec.
    """
    if not sys.platform.startswith("linux"):
        return None
    try:
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None
    parent = os.getpid()
    pr_set_pdeathsig, sigkill = 1, int(signal.SIGKILL)

    def preexec() -> None:
        prctl(pr_set_pdeathsig, sigkill, 0, 0, 0)
        if os.getppid() != parent:  # the parent died before prctl took effect: nobody will wait for us
            os._exit(1)

    return preexec


class StoppedError(Exception):
    """A child was to be started after its executor began stopping."""


def _signal_group(proc: subprocess.Popen, sig: int) -> None:
    """Send ``sig`` to the child's process group (the child and what it started), if any of it is left."""
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(proc.pid, sig)


class _Children:
    """The running children of one :meth:`Executor.run`, so they can be stopped when it ends early."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._running: set[subprocess.Popen] = set()
        self.stopped = False

    def start(self, command: list[str], **kwargs: Any) -> subprocess.Popen:  # Popen's options
        """Start and remember a child (under the lock, so :meth:`stop` cannot miss it).

        Raises:
            StoppedError: :meth:`stop` was called already.
        """
        with self._lock:
            if self.stopped:
                raise StoppedError("the executor is stopping")
            proc = subprocess.Popen(command, **kwargs)
            self._running.add(proc)
            return proc

    def ended(self, proc: subprocess.Popen) -> None:
        """Forget a child that ended."""
        with self._lock:
            self._running.discard(proc)

    def stop(self, grace: float = STOP_GRACE_S) -> list[int]:
        """Start no more children; SIGTERM the groups of the running ones, SIGKILL those left after ``grace``.

        Returns:
            The PIDs of the children that were stopped.
        """
        with self._lock:
            self.stopped = True
            running = list(self._running)
        for proc in running:
            _signal_group(proc, signal.SIGTERM)
        deadline = time.monotonic() + grace
        for proc in running:
            try:
                proc.wait(timeout=max(deadline - time.monotonic(), 0.0))
            except subprocess.TimeoutExpired:
                _signal_group(proc, signal.SIGKILL)
                with contextlib.suppress(subprocess.TimeoutExpired):
                    proc.wait(timeout=grace)
        return [proc.pid for proc in running]


def run_attempt(
    job: Job, attempt: int, where: str = "", die_with_parent: bool = False, children: _Children | None = None
) -> int:
    """Run the job's command once, appending a header and its output to the job's log.

    A run already finished with the job's budget is only checked, and logged only when the check fails (see
    :func:`_check_quietly`). The command runs in its own process group, with ``PYTHONSAFEPATH=1`` (see the
    module docstring).

    Args:
        job: The job.
        attempt: 1 for the first try (written in the header, so the log shows every retry).
        where: Where it runs (``ray worker 1234 on node-3``), for the header.
        die_with_parent: Kill the command when the calling thread's process dies (see :func:`_die_with_parent`).
        children: Where to register the running command, so that it can be stopped early.

    Returns:
        The command's exit code (negative: killed by that signal).

    Raises:
        OSError: The log cannot be written or the command cannot be started.
        StoppedError: ``children`` is stopping (nothing was started).
    """
    job.run_dir.mkdir(parents=True, exist_ok=True)
    job.log_file.parent.mkdir(parents=True, exist_ok=True)
    preexec = _die_with_parent() if die_with_parent else None
    start = children.start if children is not None else subprocess.Popen
    head = f"--- {time.strftime('%Y-%m-%dT%H:%M:%S')} attempt {attempt}" + (f" ({where})" if where else "")
    if _already_done(job):
        return _check_quietly(job, head, start, preexec, children)
    with job.log_file.open("a", encoding="utf-8") as log:
        log.write(f"{head}: {' '.join(job.command)}\n")
        log.flush()
        proc = _spawn(job, start, preexec, stdout=log)
        try:
            return proc.wait()
        finally:
            if children is not None:
                children.ended(proc)


def _spawn(job: Job, start: Callable[..., subprocess.Popen], preexec: Any, stdout: Any) -> subprocess.Popen:
    """Start the job's command in its own session, stderr into ``stdout``, with :data:`CHILD_ENV`."""
    return start(job.command, stdout=stdout, stderr=subprocess.STDOUT, preexec_fn=preexec, start_new_session=True,
                 env=os.environ | CHILD_ENV)  # fmt: skip


def _already_done(job: Job) -> bool:
    """Whether the job's run is finished with at least ``job.budget`` steps (False when it has no budget)."""
    if job.budget is None:
        return False
    try:
        return RunDir.is_done(RunDir(job.run_dir).read_info(), job.budget)
    except BfcError:
        return False


def _check_quietly(
    job: Job, head: str, start: Callable[..., subprocess.Popen], preexec: Any, children: _Children | None
) -> int:
    """Run the command of a job whose run is done, keeping its output out of the log unless it fails.

    On a done run ``bfc train --resume`` only checks the spec against the run's lock and prints a line, so its
    output is small enough to hold. Logging that line on every rerun of a finished comparison would rewrite
    the train.log of runs that are committed as results.
    """
    proc = _spawn(job, start, preexec, stdout=subprocess.PIPE)
    try:
        output, _ = proc.communicate()
    finally:
        if children is not None:
            children.ended(proc)
    if proc.returncode != 0:  # a refused resume (the spec changed) must be in the log, as any failed attempt
        with job.log_file.open("a", encoding="utf-8") as log:
            log.write(f"{head}: {' '.join(job.command)}\n{output.decode('utf-8', 'replace')}")
    return proc.returncode


def _exit_on_signal(signum: int, frame: object) -> None:
    """SIGTERM handler of a local driver: exit through ``finally`` blocks, which stop the children."""
    raise SystemExit(128 + signum)


class LocalExecutor(Executor):
    """``jobs`` training subprocesses at a time on this machine; they end when the executor ends.

    Between :meth:`start` and :meth:`close` (``with executor:``), SIGTERM of this process (when it had no
    handler) exits through :meth:`run`'s and :meth:`close`'s cleanup, which stop every running child.

    Args:
        jobs: Runs trained at the same time.
    """

    backend = "local"

    def __init__(self, jobs: int = 1) -> None:
        self.jobs = max(int(jobs), 1)
        self._children = _Children()
        self._previous_sigterm: Any = None

    def describe(self) -> dict[str, Any]:
        """``{"backend": "local", "jobs": N}``."""
        return {"backend": self.backend, "jobs": self.jobs}

    def start(self) -> None:
        """Make SIGTERM exit through the cleanup (main thread only, and only over the default handler)."""
        if threading.current_thread() is threading.main_thread() and signal.getsignal(signal.SIGTERM) == signal.SIG_DFL:
            self._previous_sigterm = signal.signal(signal.SIGTERM, _exit_on_signal)

    def close(self) -> None:
        """Stop the children still running (a caller that left :meth:`run` early), restore SIGTERM."""
        self._children.stop()
        if self._previous_sigterm is not None:
            signal.signal(signal.SIGTERM, self._previous_sigterm)
            self._previous_sigterm = None

    def _one(self, job: Job, retries: int, children: _Children) -> JobResult:
        code, attempt = 1, 0
        for attempt in range(1, retries + 2):
            try:
                if children.stopped:  # checked before the log is touched; start() checks again under its lock
                    raise StoppedError("the executor is stopping")
                code = run_attempt(job, attempt, die_with_parent=True, children=children)
            except StoppedError:
                return JobResult(job.key, EXIT_LOST, attempt - 1, "stopped: the driver ended before this attempt")
            except OSError as e:  # retrying cannot help a command that cannot start or a log that cannot be written
                return JobResult(job.key, EXIT_LOST, attempt, f"{type(e).__name__}: {e}")
            if code in (0, EXIT_DEADLINE) or children.stopped:  # a retry at the deadline would stop at once
                break
        return JobResult(job.key, code, attempt)

    def run(self, jobs: Sequence[Job], retries: int = 0) -> Iterator[JobResult]:
        """Run the jobs in a pool of ``jobs`` threads, each waiting on one subprocess at a time.

        When the caller stops early (an exception, Ctrl-C, SIGTERM, or it drops the iterator), the running
        children are stopped and no other one starts.

        Yields:
            One result per job: first those of the jobs whose runs were already done (only checked, in seconds),
            in the order given, then the others in the order they end. So a rerun of a finished comparison
            reports its runs in the same order every time, and a committed log of it does not change.
        """
        self._children = children = _Children()
        pool = ThreadPoolExecutor(max_workers=self.jobs)
        finished: list[Job] = []
        unfinished: list[Job] = []
        for job in jobs:
            (finished if _already_done(job) else unfinished).append(job)
        try:
            # The finished ones submitted first, so the pool checks them before any training takes a worker.
            futures = [pool.submit(self._one, job, retries, children) for job in finished + unfinished]
            for future in futures[: len(finished)]:
                yield future.result()
            for future in as_completed(futures[len(finished) :]):
                yield future.result()
        finally:
            pool.shutdown(wait=False, cancel_futures=True)  # jobs not started yet never start
            children.stop()  # nothing to stop when every job ended
            pool.shutdown(wait=True)
