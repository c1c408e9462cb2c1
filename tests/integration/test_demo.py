"""`shm demo`: the whole path in one command, in a real process.

The demo runs once per session, as the first command of docs/usage.md (the ``usage_guide`` fixture of
``conftest.py``, which checks its exit code 0); these tests read what it printed and made.

Oracle: the demo's construction (healthy passes, then a known damage onset): exit 0 only when an
alarm is raised after the onset, none before, and batch analysis of the recording gives the same
alarms as the live monitor; the files it names exist and read back (MCAP, Parquet, PNG).
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pandas as pd
import pytest

from shm.io.mcap_read import McapReader

pytestmark = [pytest.mark.integration, pytest.mark.serial]  # the guide listens on its fixed ports


def _demo(usage_guide) -> tuple[str, Path]:  # type: ignore[no-untyped-def]
    _, cmds, run = usage_guide
    i = next(i for i, c in enumerate(cmds) if c.code.startswith("shm demo"))
    return "\n".join(run.outputs[i]), run.folder / "demo-output"


def test_demo_raises_alarms_after_the_damage_only(usage_guide) -> None:  # type: ignore[no-untyped-def]
    text, out = _demo(usage_guide)
    m = re.search(r"alarms raised before the damage: (\d+)\s+after: (\d+)", text)
    assert m and int(m.group(1)) == 0 and int(m.group(2)) >= 1, text
    assert "same alarms as live: yes" in text
    for name in ("healthy-baseline.mcap", "monitoring-day.mcap", "monitor-live.mcap"):
        assert sum(1 for _ in McapReader(out / "recordings" / name).messages()) > 100
    table = pd.read_parquet(out / "results" / "results.parquet")
    assert {"pass_id", "method", "metric", "value", "alarm"} <= set(table.columns)
    for png in ("index_trend.png", "if_curves.png", "cadr_segments.png"):
        assert (out / "plots" / png).read_bytes()[:4] == b"\x89PNG"
    assert (out / "dashboards" / "prometheus-rules.yml").exists()
    assert "shm_passes_processed_total" in (out / "metrics.txt").read_text()


def test_demo_runs_again_in_the_same_folder(usage_guide, shm_exe: list[str]) -> None:  # type: ignore[no-untyped-def]
    # `make demo` twice in one clone: the monitor state of the first run must not make the second skip
    # its passes (small counts; the first run's state file is a real one)
    _, out = _demo(usage_guide)
    assert (out / "results" / "monitor-state.json").is_file()
    again = subprocess.run([*shm_exe, "demo", "--out", str(out), "--passes", "5", "1", "2", "--rate", "50"],
                           capture_output=True, text=True, timeout=120)
    assert again.returncode == 0, again.stdout + again.stderr
    assert "each demo run starts clean" in again.stdout and "passes monitored live: 3 " in again.stdout
