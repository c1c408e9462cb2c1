"""Corrupt recordings through the commands that read them: ``shm info``, ``shm analyze``, ``shm replay``.

Oracle: :func:`fuzz_recordings.problem` for every run: exit code 0, 1 or 2, no Python traceback, no
internal error behind the CLI's last-resort handler, no hang, and a truncation inside the data section
reported with the recovered messages whenever the command read the file. The variants are seeded
(:func:`fuzz_recordings.corrupt`, every kind of damage of :data:`fuzz_recordings.KINDS`) from
``recordings/sample.mcap``. Most runs are in-process (``shm.cli.main.main``: no interpreter start-up);
a few are real processes, started first so that they run beside the in-process ones. The long run is
``benchmarks/bench_fuzz.py``.
"""

from __future__ import annotations

import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from fuzz_recordings import KINDS, Run, Variant, corrupt, layout, problem, run_in_process

from pipelines.transport.testing import free_port, tcp

pytestmark = pytest.mark.integration

SEED = 20250917
INFO_ROUNDS = 2  # variants of each kind through shm info: the first plain, the second with --skip-corrupt
TIMEOUT_S = 60.0  # per run: a hang, not slowness on busy cores (a run takes well under 5 s)
# analyze with one cheap method: the reader, the decoders, the segmentation and a method, ~0.3 s a file
LIGHT_PIPELINE = 'site = ""\nalarms = ""\n[[methods]]\nname = "peaks"\nsensors = "auto"\nband_hz = [0.0, 30.0]\n'


def _spawn(cmd: list[str], cwd: Path) -> subprocess.Popen[str]:
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=cwd)


def _finish(p: subprocess.Popen[str], argv: list[str], t0: float) -> Run:
    try:
        out, err = p.communicate(timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        p.kill()
        out, err = p.communicate()
        return Run(tuple(argv), None, out, err, time.perf_counter() - t0)
    return Run(tuple(argv), p.returncode, out, err, time.perf_counter() - t0)


def test_corrupt_recordings_are_read_reported_or_refused_never_a_crash(
        shm_exe: list[str], repo_root: Path, tmp_path: Path) -> None:
    data = (repo_root / "recordings" / "sample.mcap").read_bytes()
    lay = layout(data)
    rng = np.random.default_rng(SEED)
    variants = [corrupt(data, kind, rng, lay) for _ in range(INFO_ROUNDS) for kind in KINDS]
    files: list[tuple[Variant, Path]] = []
    for i, v in enumerate(variants):
        path = tmp_path / f"{i:02d}-{v.kind}.mcap"
        path.write_bytes(v.data)
        files.append((v, path))
    light = tmp_path / "light.toml"
    light.write_text(LIGHT_PIPELINE)
    first = {v.kind: (v, p) for v, p in reversed(files)}  # the first variant of each kind

    # real processes (replay installs signal handlers: not in a thread), nobody listening: a readable
    # file gives exit 1 and the warning
    spawned = []
    for kind, extra in (("truncate", []), ("flip_chunk", ["--skip-corrupt"]), ("truncate_head", None)):
        v, p = first[kind]
        argv = ["info", str(p)] if extra is None else \
            ["replay", str(p), "--rate", "max", "--progress-s", "0", "--listen", tcp(free_port()), *extra]
        spawned.append((v, argv, _spawn([*shm_exe, *argv], tmp_path), time.perf_counter()))

    runs: list[tuple[Variant, Run]] = []
    for i, (v, p) in enumerate(files):
        runs.append((v, run_in_process(["info", str(p), *(["--skip-corrupt"] if i >= len(KINDS) else [])],
                                       timeout_s=TIMEOUT_S)))
    for v, p in first.values():
        runs.append((v, run_in_process(["analyze", str(p), "--config", str(light), "--no-progress"],
                                       timeout_s=TIMEOUT_S)))
    runs += [(v, _finish(proc, argv, t0)) for v, argv, proc, t0 in spawned]

    problems = [f"{r.argv[0]} {v.name}: {why} (exit {r.exit_code}): {r.stderr[-400:]}"
                for v, r in runs if (why := problem(r, v)) is not None]
    assert not problems, "\n".join(problems)
    codes = {(r.argv[0], r.exit_code) for _, r in runs}
    assert {("info", 0), ("info", 2), ("analyze", 0)} <= codes, codes  # read, refused, analysed
    replays = [r for _, r in runs if r.argv[0] == "replay"]
    assert replays[0].exit_code == 1 and "no subscriber received any of the" in replays[0].stderr
    assert "truncated at byte offset" in replays[0].stderr  # a partial replay says so
