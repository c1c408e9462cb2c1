"""Fixtures shared by integration modules: one run of docs/usage.md's commands per session, and one set of
demo recordings with the baseline ``shm baseline`` learns from them."""

from __future__ import annotations

import importlib.util
import shutil
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest

from pipelines.demo import DemoRecordings, default_pipeline_path, make_recordings
from pipelines.transport.testing import shm_command

ROOT = Path(__file__).resolve().parents[2]
GUIDE = ROOT / "docs" / "usage.md"


def console_blocks() -> ModuleType:
    """``docs/tools/console_blocks.py`` (a script, not a package module)."""
    spec = importlib.util.spec_from_file_location("console_blocks", ROOT / "docs" / "tools" / "console_blocks.py")
    assert spec and spec.loader
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up there
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="session")
def usage_guide(tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    """The commands of docs/usage.md and one fresh run of them (raises if one exits other than stated).

    The guide's last block checks the exported rules with promtool (Debian's ``prometheus`` package,
    which ``make tools`` installs for ``make test``).
    """
    if shutil.which("promtool") is None:
        pytest.skip("promtool is not installed (Debian package prometheus; `make tools` installs it)")
    cb = console_blocks()
    cmds = cb.commands(GUIDE.read_text())
    return cb, cmds, cb.run(cmds, tmp_path_factory.mktemp("guide") / "railshm", timeout_s=400)


@pytest.fixture(scope="session")
def demo_day(tmp_path_factory: pytest.TempPathFactory) -> tuple[DemoRecordings, Path, subprocess.CompletedProcess[str]]:
    """Demo recordings (8 healthy baseline passes; a day of 2 healthy then 5 damaged passes), the baseline
    file ``shm baseline`` learns from them with the default pipeline, and that command's result.

    Read-only for the tests (``test_analyze_batch``, ``test_monitor_live``): copy a file before changing it.
    """
    d = tmp_path_factory.mktemp("demo-day")
    recs = make_recordings(d / "rec", baseline_passes=8, healthy_passes=2, damaged_passes=5)
    out = d / "baseline.npz"
    res = subprocess.run([*shm_command(), "baseline", str(recs.baseline), "--config", str(default_pipeline_path()),
                          "--out", str(out)], capture_output=True, text=True, timeout=300)
    return recs, out, res
