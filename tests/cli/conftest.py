"""Shared fixtures for the CLI tests: a runner and the user-error contract."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest
from typer.testing import CliRunner, Result


@pytest.fixture(autouse=True)
def _cwd_in_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # MuJoCo writes MUJOCO_LOG.TXT into the working directory when it loads HalfCheetah; keep it out of the repo.
    monkeypatch.chdir(tmp_path)


@pytest.fixture
def runner() -> CliRunner:
    return CliRunner()


def check_user_error(result: Result) -> str:
    """Assert the CLI's contract for a user error; return the message (without ``error: `` and newline)."""
    assert "Traceback" not in result.output, result.output
    assert result.exit_code == 2, f"exit code {result.exit_code}, exception {result.exception!r}\n{result.output}"
    assert isinstance(result.exception, SystemExit), repr(result.exception)
    err = result.stderr
    assert err.startswith("error: "), err
    assert err.endswith("\n"), repr(err)
    assert "\n" not in err[:-1], f"the message is not one paragraph: {err!r}"
    # One problem ends with ". Fix: ..."; several are listed as "'field': message (fix: ...)", one fix each.
    assert "Fix:" in err or (" problems: " in err and "(fix: " in err), err
    return err[len("error: ") : -1]


@pytest.fixture
def user_error() -> Callable[[Result], str]:
    return check_user_error
