"""Whole-process wall time of the ``shm`` commands documented in docs/performance.md, section "Start-up".

Usage: ``.venv/bin/python benchmarks/bench_startup.py [--repeat 7] [--only simulate ...] [--no-warm-up]``

Each command runs as a fresh process (the console script ``shm`` next to this interpreter, else
``python -m shm.cli.main``) from the repository root, ``--repeat`` times after one untimed warm-up run
(the first ``shm simulate`` after a kernel change compiles the numba kernels into their on-disk cache;
later runs load them). Printed per command: median, minimum and maximum wall time, and the median CPU
time (user + system of the child), which a loaded machine inflates less than the wall time. The header
names the machine, the date, the interpreter, the load average before and after, and whether the
project's sources have bytecode caches (``__pycache__/*.pyc``; with ``PYTHONDONTWRITEBYTECODE`` set and no
caches, every run compiles the project's sources again).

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

ROOT = Path(__file__).resolve().parents[1]


def _shm() -> list[str]:
    script = Path(sys.executable).with_name("shm")
    return [str(script)] if script.exists() else [sys.executable, "-m", "shm.cli.main"]


def commands(tmp: Path) -> dict[str, list[str]]:
    """Name -> argv of the commands measured (paths relative to the repository root)."""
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


def run_once(argv: list[str]) -> tuple[float, float]:
    """Wall and CPU seconds of one run of ``argv``; ``RuntimeError`` when it fails."""
    c0 = _cpu_s()
    t0 = time.perf_counter()
    proc = subprocess.run(argv, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, check=False)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(argv)} exited {proc.returncode}: {proc.stderr.strip()[-500:]}")
    return wall, _cpu_s() - c0


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _bytecode() -> str:
    sources = [p for d in ("shm", "simulator", "pipelines") for p in (ROOT / d).rglob("*.py")]
    cached = sum(Path(importlib.util.cache_from_source(str(p))).exists() for p in sources)
    writes = "not written (PYTHONDONTWRITEBYTECODE)" if os.environ.get("PYTHONDONTWRITEBYTECODE") else "written"
    return f"{cached}/{len(sources)} project modules have .pyc, new ones {writes}"


def _load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--repeat", type=int, default=7, help="timed runs per command (default 7)")
    p.add_argument("--only", nargs="+", metavar="NAME", help="measure only these commands")
    p.add_argument("--no-warm-up", action="store_true", help="time the first run too")
    args = p.parse_args()
    if args.repeat < 1:
        p.error(f"--repeat={args.repeat} must be >= 1")
    with tempfile.TemporaryDirectory() as tmp_dir:
        cmds = commands(Path(tmp_dir))
        unknown = sorted(set(args.only or ()) - set(cmds))
        if unknown:
            p.error(f"unknown command(s) {', '.join(unknown)}; choose from {', '.join(cmds)}")
        names = [n for n in cmds if not args.only or n in args.only]
        now = dt.datetime.now().astimezone().isoformat(timespec="seconds")
        print(f"# bench_startup {now}; {platform.node()}, {_cpu_model()}, {os.cpu_count()} CPU(s), "
              f"Python {platform.python_version()}")
        print(f"# bytecode: {_bytecode()}")
        print(f"# load average before: {_load()}; {args.repeat} timed runs per command")
        print(f"{'command':<12} {'median s':>9} {'min s':>7} {'max s':>7} {'cpu s':>7}  argv")
        for name in names:
            argv = cmds[name]
            if not args.no_warm_up:
                run_once(argv)
            walls, cpus = zip(*(run_once(argv) for _ in range(args.repeat)), strict=True)
            shown = " ".join(os.path.relpath(a, ROOT) if a.startswith(str(ROOT)) else a for a in argv)
            print(f"{name:<12} {statistics.median(walls):>9.3f} {min(walls):>7.3f} {max(walls):>7.3f} "
                  f"{statistics.median(cpus):>7.3f}  {shown}", flush=True)
        print(f"# load average after: {_load()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
