"""Errors that bfc reports to users.

Every error a user can cause (bad spec, missing file, unknown joint, ...) is a :class:`BfcError`.
The CLI turns it into one paragraph and exit code 2; it never shows a traceback for these.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["BarrierNaNError", "BfcError", "BfcSpecError"]


class BfcError(Exception):
    """A user-facing error: where it happened, what is wrong, and how to fix it.

    Args:
        message: What is wrong, in one sentence.
        file: The file the problem is in, if any.
        field: Dotted path of the offending field inside that file (``barriers.0.delta.a``), if any.
        fix: What the user should do about it.
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | Path | None = None,
        field: str | None = None,
        fix: str | None = None,
    ) -> None:
        self.message = message
        self.file = str(file) if file is not None else None
        self.field = field
        self.fix = fix
        super().__init__(self.paragraph())

    def paragraph(self) -> str:
        """Render the error as one paragraph: file, field, problem, fix."""
        where = []
        if self.file:
            where.append(self.file)
        if self.field:
            where.append(f"field '{self.field}'")
        head = ", ".join(where)
        text = f"{head}: {self.message}" if head else self.message
        if self.fix:
            text = f"{text.rstrip('.')}. Fix: {self.fix}"
        return text


class BfcSpecError(BfcError):
    """A spec file could not be read, validated or resolved."""


class BarrierNaNError(BfcError, FloatingPointError):
    """A state handed to a barrier contains NaN in a constrained entry."""
