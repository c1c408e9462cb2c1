"""Shared fixtures."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def repo_root() -> Path:
    return ROOT


@pytest.fixture
def shm_exe() -> list[str]:
    """The installed ``shm`` console script of this interpreter's environment."""
    exe = Path(sys.executable).parent / "shm"
    if exe.exists():
        return [str(exe)]
    return [sys.executable, "-m", "shm.cli.main"]


@pytest.fixture(autouse=True)
def _quiet_matplotlib(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MPLBACKEND", "Agg")
    os.environ.setdefault("MPLBACKEND", "Agg")


#: Files that share a session-scoped fixture run on one worker of ``pytest -n`` (else each worker
#: would build the fixture again).
_SHARED = {"test_monitor_live.py": "demo_day", "test_analyze_batch.py": "demo_day"}


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Under pytest-xdist's ``--dist loadgroup``: one group per file (module fixtures are built once),
    files sharing a session fixture in one group."""
    for item in items:
        name = item.path.name
        item.add_marker(pytest.mark.xdist_group(_SHARED.get(name, str(item.path))))
