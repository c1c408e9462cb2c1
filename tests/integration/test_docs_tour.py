"""README.md's tour of the command line runs as written, in order, in a fresh folder.

Oracle: the documented exit codes (every command of the block exits 0 under ``bash -e``) and the
files the tour says it makes.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from pipelines.transport.testing import free_port

pytestmark = pytest.mark.integration

ROOT = Path(__file__).resolve().parents[2]


def tour_block(text: str) -> str:
    """The first ``sh`` code block after the heading "A tour of the command line"."""
    tail = text[text.index("## A tour of the command line"):]
    m = re.search(r"```sh\n(.*?)```", tail, re.S)
    assert m, "README.md: no sh block in the tour"
    return m.group(1)


def test_readme_tour_runs_in_order(tmp_path: Path) -> None:
    block = tour_block((ROOT / "README.md").read_text())
    # the activation line of a clone; here the test's own interpreter's environment is on PATH
    script = block.replace(". .venv/bin/activate\n", "")
    # fixed ports in the docs; free ones here, as other jobs share the machine
    script = script.replace("7447", str(free_port())).replace("9464", str(free_port()))
    (tmp_path / "configs").symlink_to(ROOT / "configs")
    env_path = f"{Path(sys.executable).parent}:/usr/bin:/bin"
    res = subprocess.run(["bash", "-e", "-c", "set -o pipefail\n" + script], cwd=tmp_path, capture_output=True,
                         text=True, timeout=240, env={"PATH": env_path, "MPLBACKEND": "Agg", "HOME": str(tmp_path)})
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    for name in ("healthy.mcap", "baseline.npz", "passes.mcap", "results.csv", "live.mcap", "monitor.mcap",
                 "dashboards/prometheus-rules.yml"):
        assert (tmp_path / name).exists(), name
    assert "3 pass(es) (0 invalid)" in res.stdout
    assert res.stderr.count("monitor: pass ") == 3, res.stderr[-3000:]
