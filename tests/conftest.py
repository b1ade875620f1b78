"""Shared test fixtures."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SPECS = REPO / "specs"


@pytest.fixture
def repo() -> Path:
    return REPO


@pytest.fixture(autouse=True)
def _mujoco_log_out_of_repo(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # MuJoCo 4 writes MUJOCO_LOG.TXT into the working directory on model warnings.
    monkeypatch.chdir(tmp_path)
