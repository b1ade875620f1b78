"""A rich progress bar for training: steps, steps/s and the latest episode's returns."""

from __future__ import annotations

import sys
import time
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

__all__ = ["TrainingProgress"]


class TrainingProgress:
    """Live bar on a terminal; on a pipe or file (background runs) a plain line every ``every_s`` seconds."""

    def __init__(self, total: int, done: int = 0, title: str = "train", every_s: float = 30.0) -> None:
        self.total, self.done, self.title = total, done, title
        self.console = Console(stderr=True)
        self.live = sys.stderr.isatty()
        self.every_s = every_s
        self.start_time = time.time()
        self.start_done = done
        self.last_line = 0.0
        self.latest = ""
        self.progress = Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[rate]:>7.0f} steps/s"),
            TimeRemainingColumn(),
            TextColumn("{task.fields[latest]}"),
            console=self.console,
            disable=not self.live,
        )
        self.task = self.progress.add_task(title, total=total, completed=done, rate=0.0, latest="")

    def __enter__(self) -> TrainingProgress:
        self.progress.__enter__()
        return self

    def __exit__(self, *exc: object) -> None:
        self.progress.__exit__(*exc)
        self._line(force=True)

    def rate(self) -> float:
        """Steps per second since start (or resume)."""
        return (self.done - self.start_done) / max(time.time() - self.start_time, 1e-9)

    def advance(self, done: int) -> None:
        """Report the current number of steps."""
        self.done = done
        if self.live:
            self.progress.update(self.task, completed=done, rate=self.rate(), latest=self.latest)
        else:
            self._line()

    def episode(self, row: dict[str, Any]) -> None:
        """Show the latest finished episode."""
        self.latest = f"vanilla {row['return_vanilla']:.1f}  barrier {row['return_barrier']:.1f}  len {row['length']}"

    def note(self, text: str) -> None:
        """Print a one-off message above the bar."""
        self.console.print(f"[dim]{self.title}: {text}[/]")

    def _line(self, force: bool = False) -> None:
        now = time.time()
        if self.live or not (force or now - self.last_line >= self.every_s):
            return
        self.last_line = now
        self.console.print(f"{self.title}: {self.done}/{self.total} steps, {self.rate():.0f} steps/s, {self.latest}")
