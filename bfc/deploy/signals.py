"""SIGINT, SIGTERM and SIGHUP lead to the loop's damping shutdown, like Ctrl-C always did.

Python turns only SIGINT into an exception (``KeyboardInterrupt``); SIGTERM (``kill``, systemd, a container
stop) and SIGHUP (the ssh session to the robot's computer dropped) end the process at once by default, with the
motors left holding their last command. :class:`SignalGuard` installs a handler for the three for the duration of
the loop and restores the previous handlers afterwards. The first signal raises :class:`ShutdownSignal` (a
``KeyboardInterrupt``, so every ``except KeyboardInterrupt`` that already led to damping still does) in the
loop's thread; once disarmed (the loop is damping), a signal is only recorded: it can end the damping hold
early, never the damping itself.

Handlers can only be installed from the main thread; elsewhere the guard does nothing and SIGINT keeps Python's
default ``KeyboardInterrupt``.
"""

from __future__ import annotations

import signal
import threading
from types import FrameType, TracebackType
from typing import Any

__all__ = ["SHUTDOWN_SIGNALS", "ShutdownSignal", "SignalGuard"]

SHUTDOWN_SIGNALS: tuple[signal.Signals, ...] = tuple(
    s for s in (getattr(signal, name, None) for name in ("SIGINT", "SIGTERM", "SIGHUP")) if s is not None
)
"""The signals that end a deploy run in damping (SIGHUP does not exist on Windows)."""


class ShutdownSignal(KeyboardInterrupt):
    """A shutdown signal arrived while the loop was running.

    Args:
        signum: The signal number.
    """

    def __init__(self, signum: int) -> None:
        self.signum = int(signum)
        super().__init__(self.name)

    @property
    def name(self) -> str:
        """``SIGTERM``, ``SIGHUP``, ``SIGINT``, ..."""
        try:
            return signal.Signals(self.signum).name
        except ValueError:
            return f"signal {self.signum}"


class SignalGuard:
    """Context manager: shutdown signals raise :class:`ShutdownSignal` until :meth:`disarm`; then they are counted.

    Example:
        >>> import os
        >>> with SignalGuard() as guard:
        ...     try:
        ...         os.kill(os.getpid(), signal.SIGTERM)
        ...     except ShutdownSignal as e:
        ...         print(e.name, guard.received)
        SIGTERM [15]
    """

    def __init__(self, signals: tuple[signal.Signals, ...] = SHUTDOWN_SIGNALS) -> None:
        self.signals = signals
        self.received: list[int] = []
        """Every shutdown signal received, in order."""
        self.installed = False
        """Whether the handlers are in place (only from the main thread)."""
        self._armed = True
        self._previous: dict[int, Any] = {}

    def disarm(self) -> None:
        """From now on signals are only recorded (the loop is shutting down)."""
        self._armed = False

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        self.received.append(signum)
        if self._armed:
            self._armed = False  # one exception per run: a second signal must not break the damping path
            raise ShutdownSignal(signum)

    def __enter__(self) -> SignalGuard:
        if threading.current_thread() is not threading.main_thread():
            return self
        for sig in self.signals:
            self._previous[sig] = signal.signal(sig, self._handle)
        self.installed = True
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        for sig, previous in self._previous.items():
            signal.signal(sig, previous if previous is not None else signal.SIG_DFL)
        self._previous.clear()
        self.installed = False
