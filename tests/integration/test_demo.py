"""`shm demo`: the whole path in one command, in a real process.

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

pytestmark = pytest.mark.integration


def test_demo_raises_alarms_after_the_damage_only(shm_exe: list[str], tmp_path: Path) -> None:
    out = tmp_path / "demo"
    res = subprocess.run([*shm_exe, "demo", "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stdout + res.stderr
    text = res.stdout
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
    # `make demo` twice in one clone: the second run in the same folder starts a new session (small counts)
    again = subprocess.run([*shm_exe, "demo", "--out", str(out), "--passes", "5", "1", "2"], capture_output=True,
                           text=True, timeout=120)
    assert again.returncode == 0, again.stdout + again.stderr
    assert "each demo run starts clean" in again.stdout and "passes monitored live: 3 " in again.stdout
