"""Jobs as Ray tasks, one per attempt, on a local Ray instance or an existing cluster (``bfc[ray]``)."""

from __future__ import annotations

import contextlib
import dataclasses
import os
import socket
import sys
import warnings
from collections.abc import Iterator, Sequence
from typing import Any

from bfc.errors import BfcError
from bfc.experiment.jobs import EXIT_LOST, PID_FILE, Executor, Job, JobResult
from bfc.experiment.local_executor import run_attempt
from bfc.train.deadline import EXIT_DEADLINE

__all__ = ["RayExecutor"]

_RAY_FIX = 'pip install "bfc[ray]"'
_CONNECT_TIMEOUT_S = 5.0


def _import_ray() -> Any:  # the ray module
    try:
        import ray
    except ImportError as e:
        raise BfcError(
            "--backend ray needs the ray package, which is not installed", field="--backend", fix=_RAY_FIX
        ) from e
    return ray


def _ray_attempt(job: Job, attempt: int, driver_python: str) -> int:
    """Body of the Ray task: one attempt of a job, on whichever worker Ray picked.

    The worker's pid goes to ``<run_dir>/ray_worker.pid`` while the attempt runs (to find, or kill, the worker
    of a run); the ``bfc train`` child is tied to this worker with PR_SET_PDEATHSIG. When Ray retries the task
    after a lost worker, this runs again on a new worker and the command resumes from the run's checkpoint.
    """
    from bfc.store.atomic import atomic_write_text

    command = list(job.command)
    if command and command[0] == driver_python:
        command[0] = sys.executable  # this node's Python (the one importing bfc here), wherever it is installed
    job = dataclasses.replace(job, command=command)
    pid_file = job.run_dir / PID_FILE
    job.run_dir.mkdir(parents=True, exist_ok=True)
    previous = ""
    with contextlib.suppress(OSError, ValueError):
        previous = f", after lost worker {int(pid_file.read_text(encoding='utf-8'))}"
    atomic_write_text(pid_file, f"{os.getpid()}\n")
    try:
        return run_attempt(job, attempt, f"ray worker {os.getpid()} on {socket.gethostname()}{previous}", True)
    finally:
        pid_file.unlink(missing_ok=True)  # only an attempt whose worker was killed leaves one behind


def _probe(address: str) -> None:
    """Fail fast when ``host:port`` does not accept TCP connections (ray.init would retry for minutes)."""
    target = address.removeprefix("ray://")
    host, sep, port = target.rpartition(":")
    if not sep or not host or not port.isdigit():
        raise BfcError(
            f"cannot read Ray address {address!r}",
            field="--address",
            fix="give HOST:PORT of the cluster's head node (e.g. 10.0.0.5:6379), ray://HOST:10001, or auto",
        )
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=_CONNECT_TIMEOUT_S).close()
    except OSError as e:
        raise BfcError(
            f"no Ray cluster answers at {address} ({e.strerror or type(e).__name__})",
            field="--address",
            fix="start one with `ray start --head` there, check HOST:PORT, or drop --address to use a local Ray",
        ) from e


class RayExecutor(Executor):
    """One Ray task per attempt, ``cpus_per_run`` CPUs and ``gpus_per_run`` GPUs each; Ray decides where and when.

    Without ``address`` a local Ray instance is started with every CPU of this machine (and shut down by
    :meth:`close`); with one, bfc connects to that existing cluster and leaves it running.

    On a cluster the output directory (and the spec) must be on storage shared by every node at the same path:
    a task runs ``bfc train`` on its worker's node, which writes the run directory, appends to its
    ``train.log`` and resumes from its checkpoints there, and the driver reads them back for the report.

    Failures: a run whose command exits non-zero is submitted again up to ``retries`` times (resuming). A worker
    that dies (killed, out of memory, node lost) fails the task; Ray runs it again up to ``max_restarts`` times
    (its ``max_retries``), again resuming. The training process dies with its worker (PR_SET_PDEATHSIG), so no
    orphan keeps writing to the run directory.

    Args:
        address: Ray cluster address (``HOST:PORT``, ``ray://HOST:PORT`` or ``auto``); None: a local instance.
        cpus_per_run: CPUs Ray reserves per run (fractions allowed).
        gpus_per_run: GPUs Ray reserves per run (fractions share a GPU).
        max_restarts: Ray retries of a task whose worker died.
    """

    backend = "ray"

    def __init__(
        self, address: str | None = None, cpus_per_run: float = 1.0, gpus_per_run: float = 0.0, max_restarts: int = 3
    ) -> None:
        self.address = address
        self.cpus_per_run = float(cpus_per_run)
        self.gpus_per_run = float(gpus_per_run)
        self.max_restarts = int(max_restarts)
        self._ray: Any = None
        self._owned = False
        """Whether :meth:`start` called ray.init (then :meth:`close` calls ray.shutdown)."""

    def describe(self) -> dict[str, Any]:
        """``{"backend": "ray", "address": ..., "cpus_per_run": ..., "gpus_per_run": ...}``."""
        return {"backend": self.backend, "address": self.address, "cpus_per_run": self.cpus_per_run,
                "gpus_per_run": self.gpus_per_run}  # fmt: skip

    def start(self) -> None:
        """Start a local Ray instance or connect to ``address``.

        A connection this process already has (``ray.init`` called by a notebook or a test) is used as it is, and
        left open; ``address`` is still probed first, so a wrong one is an error rather than silently ignored.

        Raises:
            BfcError: ray is not installed, the cluster cannot be reached, or a run needs more CPUs or GPUs
                than the local instance has.
        """
        ray = self._ray = _import_ray()
        if self.address not in (None, "auto"):
            _probe(self.address)
        if ray.is_initialized():  # a caller (notebook, test) connected already: use it, leave it to them
            self._owned = False
        elif self.address is None:
            # address="local": a fresh instance even when RAY_ADDRESS points elsewhere.
            ray.init(address="local", num_cpus=os.cpu_count(), include_dashboard=False)
            self._owned = True
        else:
            try:
                ray.init(address=self.address)
            except (ConnectionError, ValueError, RuntimeError, TimeoutError) as e:
                raise BfcError(
                    f"cannot connect to the Ray cluster at {self.address}: {str(e).splitlines()[0] if str(e) else e}",
                    field="--address",
                    fix="check the address (`ray status` on the head node prints it), or drop --address",
                ) from e
            self._owned = True  # our connection: close() disconnects; the cluster itself keeps running
        self._check_resources(local=self.address is None)

    def _check_resources(self, local: bool) -> None:
        total = self._ray.cluster_resources()
        for name, need in (("CPU", self.cpus_per_run), ("GPU", self.gpus_per_run)):
            have = float(total.get(name, 0.0))
            if need <= have:
                continue
            option = f"--{name.lower()}s-per-run"
            if local:  # nothing will ever add resources: the tasks would wait forever
                self.close()
                raise BfcError(
                    f"{option} {need:g} is more than the {have:g} {name}(s) of the local Ray instance",
                    field=option,
                    fix=f"lower {option}, or connect to a cluster that has them with --address",
                )
            warnings.warn(
                f"the Ray cluster has {have:g} {name}(s) now, a run needs {need:g}; runs wait for the autoscaler "
                "(or forever)",
                stacklevel=2,
            )

    def close(self) -> None:
        """Shut down the local instance, or disconnect from the cluster (which keeps running)."""
        if self._owned and self._ray is not None and self._ray.is_initialized():
            self._ray.shutdown()
        self._owned = False

    def run(self, jobs: Sequence[Job], retries: int = 0) -> Iterator[JobResult]:
        """Submit every job as a Ray task and yield results as tasks end, resubmitting failed attempts.

        Yields:
            One result per job, in the order the jobs end.
        """
        ray = self._ray if self._ray is not None else _import_ray()
        if not ray.is_initialized():
            raise RuntimeError("RayExecutor.run before start(); use `with RayExecutor(...) as executor:`")
        task = ray.remote(num_cpus=self.cpus_per_run, num_gpus=self.gpus_per_run, max_retries=self.max_restarts,
                          retry_exceptions=False)(_ray_attempt)  # fmt: skip
        pending: dict[Any, tuple[Job, int]] = {}

        def submit(job: Job, attempt: int) -> None:
            ref = task.options(name=f"bfc train {job.key}").remote(job, attempt, sys.executable)
            pending[ref] = (job, attempt)

        for job in jobs:
            submit(job, 1)
        try:
            while pending:
                done, _ = ray.wait(list(pending), num_returns=1)
                job, attempt = pending.pop(done[0])
                try:
                    code, error = int(ray.get(done[0])), None
                except ray.exceptions.RayError as e:  # the worker died max_restarts + 1 times, or the task raised
                    code, error = EXIT_LOST, f"{type(e).__name__}: {str(e).strip().splitlines()[0][:300]}"
                if code not in (0, EXIT_DEADLINE) and error is None and attempt <= retries:
                    submit(job, attempt + 1)
                    continue
                yield JobResult(job.key, code, attempt, error)
        finally:
            for ref in pending:  # the caller stopped early (Ctrl-C, an exception): do not leave trainings behind
                with contextlib.suppress(Exception):
                    ray.cancel(ref, force=True)
