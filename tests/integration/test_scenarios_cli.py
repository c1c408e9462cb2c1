"""The real ``shm scenarios sample`` command: files, index, reruns, errors, and draws run by ``shm simulate``.

Oracles: the in-process sampler (``simulator.population``) for the files the command writes; the recordings'
own metadata (``shm.io.read_bundles``) for what ``shm simulate`` made of three drawn scenarios; the command
block of docs/simulator.md, "Scenario populations", run as documented.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pandas as pd
import pytest

from pipelines.transport.testing import shm_command
from shm.io import read_bundles
from simulator.population import draw_population
from simulator.population_spec import load_population_spec
from simulator.toml_write import dumps

pytestmark = [pytest.mark.integration, pytest.mark.timeout(120)]

ROOT = Path(__file__).resolve().parents[2]
SMOKE = ROOT / "configs" / "populations" / "smoke.toml"
DOC = ROOT / "docs" / "simulator.md"


def _shm(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*shm_command(), *args], cwd=cwd, capture_output=True, text=True, timeout=90)


def test_sample_writes_the_sampler_files_and_three_draws_simulate(tmp_path: Path) -> None:
    out = tmp_path / "pop"
    r = _shm("scenarios", "sample", str(SMOKE), "--count", "3", "--seed", "4", "--out", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "wrote 3 scenarios" in r.stdout and "f1_hz" in r.stdout
    spec = load_population_spec(SMOKE)
    draws = draw_population(spec, count=3, seed=4)
    index = pd.read_csv(out / "index.csv")
    assert list(index["file"]) == [f"smoke_{i:05d}.toml" for i in range(3)]
    for d, name in zip(draws, index["file"], strict=True):
        text = (out / name).read_text()
        assert text.split("\n\n", 1)[1] == dumps(d.scenario)  # past the header comment
    assert index["f1_hz"].tolist() == [d.summary["f1_hz"] for d in draws]
    for i, name in enumerate(index["file"]):
        mcap = tmp_path / f"{i}.mcap"
        r = _shm("simulate", str(out / name), "--out", str(mcap), "--passes", "1", "--no-progress", cwd=tmp_path)
        assert r.returncode == 0, r.stderr
        bundles = read_bundles(mcap)
        assert len(bundles) == 1
        assert bundles[0].bridge.bridge_id == draws[i].summary["bridge_id"]
        assert set(bundles[0].records) == {s["name"] for s in draws[i].scenario["sensors"]}


def test_rerun_with_a_smaller_count_removes_stale_files_and_foreign_files_are_kept(tmp_path: Path) -> None:
    out = tmp_path / "pop"
    assert _shm("scenarios", "sample", str(SMOKE), "--count", "5", "--seed", "1", "--out", str(out), "--quiet",
                cwd=tmp_path).returncode == 0
    (out / "notes.txt").write_text("mine")
    r = _shm("scenarios", "sample", str(SMOKE), "--count", "2", "--seed", "1", "--out", str(out), "--quiet",
             cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "removed 3 stale" in r.stdout
    assert sorted(p.name for p in out.iterdir()) == ["index.csv", "notes.txt", "smoke_00000.toml",
                                                     "smoke_00001.toml", "spec.toml"]
    other = tmp_path / "other"
    other.mkdir()
    (other / "smoke_00000.toml").write_text("# someone else's scenario\n")
    r = _shm("scenarios", "sample", str(SMOKE), "--count", "1", "--seed", "1", "--out", str(other), cwd=tmp_path)
    assert r.returncode == 2 and "refusing to overwrite" in r.stderr
    assert (other / "smoke_00000.toml").read_text() == "# someone else's scenario\n"


@pytest.mark.parametrize("args,message", [
    (["--count", "0"], "--count 0"),
    (["--count", "100001"], "--count 100001"),
    (["--count", "2", "--seed", "-1"], "--seed -1"),
])
def test_bad_options_exit_2(tmp_path: Path, args: list[str], message: str) -> None:
    argv = ["scenarios", "sample", str(SMOKE), "--out", str(tmp_path / "p")]
    argv += args if "--seed" in args else [*args, "--seed", "1"]
    r = _shm(*argv, cwd=tmp_path)
    assert r.returncode == 2 and message in r.stderr, r.stderr


def test_bad_spec_exits_2_naming_file_and_key(tmp_path: Path) -> None:
    spec = tmp_path / "bad.toml"
    spec.write_text(SMOKE.read_text().replace('span_m = {uniform = [10, 14]}', 'span_m = {uniform = [10, 140]}'))
    r = _shm("scenarios", "sample", str(spec), "--count", "1", "--seed", "1", "--out", str(tmp_path / "p"),
             cwd=tmp_path)
    assert r.returncode == 2
    assert f"{spec}: bridge.span_m: can give 140.0" in r.stderr, r.stderr
    spec.write_text(SMOKE.read_text() + '\n[template.motion]\nspeed_mps = 3.0\n')
    r = _shm("scenarios", "sample", str(spec), "--count", "1", "--seed", "1", "--out", str(tmp_path / "p"),
             cwd=tmp_path)
    assert r.returncode == 2 and f"{spec}: template.motion.speed_mps:" in r.stderr, r.stderr


def test_documented_commands_run(tmp_path: Path) -> None:
    text = DOC.read_text()
    section = text.split("## Scenario populations", 1)[1].split("\n## ", 1)[0]
    block = re.search(r"```console\n(.*?)```", section, re.S)
    assert block, "no console block in the Scenario populations section"
    commands = [line[2:].split() for line in block.group(1).splitlines() if line.startswith("$ shm ")]
    assert commands
    for argv in commands:
        argv = [str(ROOT / a) if a.startswith("configs/") else a for a in argv[1:]]
        r = _shm(*argv, cwd=tmp_path)
        assert r.returncode == 0, (argv, r.stderr)
