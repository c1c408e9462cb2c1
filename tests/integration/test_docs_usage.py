"""docs/usage.md runs as written, in order, in a fresh folder, and shows what its commands print.

Oracles: the exit code the guide states for each command (0 unless ``(exit N)``; the run stops at any
other); the committed sample outputs, compared with a fresh run in their stable parts
(``docs/tools/console_blocks.py``'s ``stable``: counts, names, states; not times, sizes or computed
values); the files the guide says its commands make.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from pipelines.plots import PLOT_NAMES

pytestmark = [pytest.mark.integration, pytest.mark.serial]  # the guide listens on its fixed ports


def test_every_command_of_the_guide_prints_what_the_guide_shows(usage_guide) -> None:  # type: ignore[no-untyped-def]
    cb, cmds, run = usage_guide
    assert len(cmds) >= 15 and any(c.exit_code == 2 for c in cmds) and any(c.background for c in cmds)
    bad = []
    for c, now in zip(cmds, run.outputs, strict=True):
        committed, fresh = cb.stable(c.output), cb.stable(now)
        if committed != fresh:
            extra = sorted(set(fresh) - set(committed))
            missing = sorted(set(committed) - set(fresh))
            bad.append(f"docs/usage.md:{c.first + 1}: $ {c.text}\n  only now: {extra}\n  only in the guide: {missing}")
    assert not bad, "rerun `.venv/bin/python docs/tools/console_blocks.py docs/usage.md`:\n" + "\n".join(bad)


def test_the_guide_makes_the_files_it_names(usage_guide) -> None:  # type: ignore[no-untyped-def]
    _, _, run = usage_guide
    folder: Path = run.folder
    for name in ("mc-baseline.npz", "mc.mcap", "monitor.mcap", "monitor.mcap.state.json", "results.parquet",
                 "dashboards/prometheus-rules.yml", "dashboards/grafana-dashboard.json"):
        assert (folder / name).is_file(), name
    for png in PLOT_NAMES:
        assert (folder / "plots" / png).read_bytes()[:4] == b"\x89PNG", png
    assert not (folder / "configs" / "pipelines" / "bad.toml").exists()  # nothing written into the checkout
