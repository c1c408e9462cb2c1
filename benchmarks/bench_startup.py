"""Whole-process wall time of the ``shm`` commands documented in docs/performance.md, section "Start-up".

Usage: ``.venv/bin/python benchmarks/bench_startup.py [--repeat 7] [--only simulate ...] [--no-warm-up]
[--trees DIR ...]``

Each command runs as a fresh process (the console script ``shm`` next to this interpreter, else
``python -m shm.cli.main``), ``--repeat`` times after one untimed warm-up run (the first ``shm simulate``
after a kernel change compiles the numba kernels into their on-disk cache; later runs load them). Printed
per command: median, minimum and maximum wall time, and the median CPU time (user + system of the child),
which a loaded machine inflates less than the wall time. The header names the machine, the date, the
interpreter, the load average before and after, and whether the project's sources have bytecode caches
(``__pycache__/*.pyc``; with ``PYTHONDONTWRITEBYTECODE`` set and no caches, every run compiles the project's
sources again).

``--trees`` compares source trees, e.g. a copy of an older commit (``git archive REV | tar -x -C DIR``)
against this one (``.``): every command runs in each tree in turn, round by round (``PYTHONPATH`` = the
tree, working directory = the tree), so that all trees see the same load.

``interpreter`` (``python -c pass``) is the floor no command can go below.
"""

from __future__ import annotations

import argparse
import datetime as dt
import importlib.util
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import cpu_model  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _shm() -> list[str]:
    script = Path(sys.executable).with_name("shm")
    return [str(script)] if script.exists() else [sys.executable, "-m", "shm.cli.main"]


def commands(tmp: Path) -> dict[str, list[str]]:
    """Name -> argv of the commands measured (paths relative to the tree the command runs in)."""
    shm = _shm()
    return {
        "interpreter": [sys.executable, "-c", "pass"],
        "help": [*shm, "--help"],
        "version": [*shm, "--version"],
        "info": [*shm, "info", "recordings/sample.mcap"],
        # the 1 s sprung-mass pass (25 m at 27.8 m/s, dt = 1 ms, 2 sensors): the VBI-2D comparison case
        "simulate": [*shm, "simulate", "configs/scenarios/sprung_mass_25m.toml", "--out", str(tmp / "sim.mcap"),
                     "--no-progress"],
    }


def _cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_once(argv: list[str], tree: Path) -> tuple[float, float]:
    """Wall and CPU seconds of one run of ``argv`` on the sources of ``tree``; ``RuntimeError`` when it fails."""
    env = dict(os.environ, PYTHONPATH=str(tree))  # ahead of the editable install, which points at one tree
    c0 = _cpu_s()
    t0 = time.perf_counter()
    proc = subprocess.run(argv, cwd=tree, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                          check=False)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(argv)} (in {tree}) exited {proc.returncode}: {proc.stderr.strip()[-500:]}")
    return wall, _cpu_s() - c0


def _bytecode(tree: Path) -> str:
    sources = [p for d in ("shm", "simulator", "pipelines") for p in (tree / d).rglob("*.py")]
    cached = sum(Path(importlib.util.cache_from_source(str(p))).exists() for p in sources)
    return f"{cached}/{len(sources)} project modules have .pyc"


def _load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--repeat", type=int, default=7, help="timed runs per command (default 7)")
    p.add_argument("--only", nargs="+", metavar="NAME", help="measure only these commands")
    p.add_argument("--no-warm-up", action="store_true", help="time the first run too")
    p.add_argument("--trees", nargs="+", type=Path, metavar="DIR", help="source trees to compare (default: this one)")
    args = p.parse_args()
    if args.repeat < 1:
        p.error(f"--repeat={args.repeat} must be >= 1")
    trees = [t.resolve() for t in (args.trees or [ROOT])]
    missing = [str(t) for t in trees if not (t / "shm" / "cli" / "main.py").is_file()]
    if missing:
        p.error(f"not a source tree of this project: {', '.join(missing)}")
    with tempfile.TemporaryDirectory() as tmp_dir:
        cmds = commands(Path(tmp_dir))
        unknown = sorted(set(args.only or ()) - set(cmds))
        if unknown:
            p.error(f"unknown command(s) {', '.join(unknown)}; choose from {', '.join(cmds)}")
        names = [n for n in cmds if not args.only or n in args.only]
        now = dt.datetime.now().astimezone().isoformat(timespec="seconds")
        writes = "not written (PYTHONDONTWRITEBYTECODE)" if os.environ.get("PYTHONDONTWRITEBYTECODE") else "written"
        print(f"# bench_startup {now}; {platform.node()}, {cpu_model()}, {os.cpu_count()} CPU(s), "
              f"Python {platform.python_version()}")
        print(f"# bytecode: {'; '.join(f'{t}: {_bytecode(t)}' for t in trees)}; new ones {writes}")
        print(f"# load average before: {_load()}; {args.repeat} timed runs per command and tree")
        print(f"{'command':<12} {'median s':>9} {'min s':>7} {'max s':>7} {'cpu s':>7}  {'tree':<24} argv")
        for name in names:
            argv = cmds[name]
            if not args.no_warm_up:
                for tree in trees:
                    run_once(argv, tree)
            runs: dict[Path, list[tuple[float, float]]] = {t: [] for t in trees}
            for _ in range(args.repeat):
                for tree in trees:
                    runs[tree].append(run_once(argv, tree))
            shown = " ".join(os.path.relpath(a, ROOT) if a.startswith(str(ROOT)) else a for a in argv)
            for tree in trees:
                walls, cpus = zip(*runs[tree], strict=True)
                print(f"{name:<12} {statistics.median(walls):>9.3f} {min(walls):>7.3f} {max(walls):>7.3f} "
                      f"{statistics.median(cpus):>7.3f}  {str(tree):<24} {shown}", flush=True)
        print(f"# load average after: {_load()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
