"""The console script: subcommands listed, exit codes 0 / 2 with one-line messages."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

COMMANDS = ("demo", "simulate", "sweep", "scenarios", "record", "replay", "monitor", "analyze", "baseline", "info",
            "dashboards")


def run(cmd: list[str], *args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*cmd, *args], capture_output=True, text=True, timeout=120, cwd=cwd)


def test_help_lists_every_subcommand(shm_exe: list[str]) -> None:
    out = run(shm_exe, "--help")
    assert out.returncode == 0
    for c in COMMANDS:
        assert c in out.stdout


@pytest.mark.parametrize("command", COMMANDS)
def test_each_subcommand_has_help(shm_exe: list[str], command: str) -> None:
    out = run(shm_exe, command, "--help")
    assert out.returncode == 0, out.stderr
    assert "usage:" in out.stdout


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        ("E_pa = 2.87e9", "E_pa = 2.87e9\nE_gpa = 2.87", "bridge.E_gpa"),
        ("E_pa = 2.87e9", 'E_pa = "2.87e9"', "bridge.E_pa"),
        ("spans_m = [25.0]", "spans_m = [-25.0]", "bridge.spans_m[0]"),
    ],
)
def test_bad_config_exits_2_naming_the_key(shm_exe: list[str], repo_root: Path, tmp_path: Path,
                                           old: str, new: str, key: str) -> None:
    text = (repo_root / "configs/scenarios/sprung_mass_25m.toml").read_text()
    assert old in text
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace(old, new, 1))
    out = run(shm_exe, "simulate", str(bad), "--out", str(tmp_path / "x.mcap"))
    assert out.returncode == 2, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert key in lines[0] and str(bad) in lines[0]


def test_no_command_is_a_usage_error(shm_exe: list[str]) -> None:
    assert run(shm_exe).returncode == 2
