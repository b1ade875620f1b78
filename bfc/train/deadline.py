"""``--stop-at``: a wall-clock time by which a training writes a checkpoint and stops, resumable.

For a job with a time limit (a cluster allocation, a machine lent for a session): instead of being killed
between two periodic checkpoints and losing what it trained since the last one, the run checkpoints just
before the limit, its ``run.json`` says ``interrupted``, and ``bfc train --resume`` (or the same ``bfc
compare``) goes on from there. ``bfc train`` then exits with :data:`EXIT_DEADLINE`, which ``bfc compare`` and
``bfc sweep`` do not retry.

SB3 asks :meth:`Deadline.reached` at every step (PPO: at each rollout's start); rsl-rl asks
:meth:`Deadline.fits` how many more PPO iterations, timed as they go, end before it. Both keep
:attr:`Deadline.margin_s` before the deadline free for the checkpoint itself and the process's exit.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime

from bfc.errors import BfcError

__all__ = ["EXIT_DEADLINE", "Deadline", "DeadlineReached", "format_stop_at", "parse_stop_at"]

EXIT_DEADLINE = 75
"""``bfc train``'s exit code when it stopped for ``--stop-at`` (its run is interrupted and resumable): sysexits'
``EX_TEMPFAIL``, "try again later", which no other failure of bfc uses."""

NO_LIMIT = 1 << 62


class DeadlineReached(Exception):
    """The training wrote a checkpoint at ``step`` and stopped for its deadline (the run can be resumed)."""

    def __init__(self, step: int) -> None:
        super().__init__(f"stopped for the deadline at {step} steps")
        self.step = step


def parse_stop_at(text: str, field_name: str = "--stop-at") -> float:
    """An ISO 8601 date and time (``2026-12-18T18:58``, ``2026-12-18T18:58:00+00:00``) as epoch seconds.

    Without a UTC offset the time is local, as ``date`` prints it.

    Raises:
        BfcError: ``text`` is not an ISO 8601 date and time (a bare ``18:58`` is refused: which day it means
            would be a guess).
    """
    try:
        when = datetime.fromisoformat(text.strip())
    except ValueError:
        when = None
    if when is None or ("T" not in text and " " not in text.strip()):  # a date alone would mean its midnight
        raise BfcError(
            f"{text!r} is not an ISO 8601 date and time",
            field=field_name,
            fix="give the day and the time, e.g. --stop-at 2026-12-18T18:58 (local time) or "
            "--stop-at \"$(date -d '+150 min' -Iseconds)\"",
        )
    return when.timestamp()


def format_stop_at(at: float) -> str:
    """Epoch seconds as the ISO 8601 text :func:`parse_stop_at` reads back (with the local UTC offset)."""
    return datetime.fromtimestamp(at).astimezone().isoformat(timespec="seconds")


@dataclass
class Deadline:
    """When a training must have written its last checkpoint, and how much more work fits before it.

    Args:
        at: Epoch seconds of the deadline (None: no deadline; everything fits).
        margin_s: Seconds before ``at`` kept free for the checkpoint and the exit (a TD3 checkpoint pickles its
            replay buffer; an rsl-rl one is small).
        clock: The time source (default: ``time.time``, looked up at every call).
    """

    at: float | None = None
    margin_s: float = 60.0
    clock: Callable[[], float] | None = field(default=None, repr=False)

    @property
    def active(self) -> bool:
        """Whether there is a deadline at all."""
        return self.at is not None

    def seconds_left(self) -> float:
        """Seconds until ``at - margin_s`` (infinite without a deadline; negative once it has passed)."""
        if self.at is None:
            return math.inf
        return self.at - self.margin_s - (self.clock() if self.clock is not None else time.time())

    def reached(self) -> bool:
        """Whether the time for a last checkpoint has come."""
        return self.seconds_left() <= 0

    def fits(self, seconds_each: float | None) -> int:
        """How many more units of ``seconds_each`` seconds end before the deadline's margin.

        Returns:
            A huge number without a deadline; 1 while the cost of a unit is not known yet (``None``) and the
            deadline has not come, so the first unit measures it; 0 once nothing more fits.
        """
        left = self.seconds_left()
        if left == math.inf:
            return NO_LIMIT
        if left <= 0:
            return 0
        if seconds_each is None:
            return 1
        return int(left // max(seconds_each, 1e-9))
