"""Peak memory and wall time of ``shm simulate`` against the simulated duration of one pass.

A sprung mass (5.75 t, 0.1 m/s) crosses a 25 m simply supported span of 60 elements (full FE, 120 DOFs, default
dt = 1/3000 s) and the bridge rings on after it has left; ``solver.t_end_s`` takes each value of ``--t-end-s``.
Two accelerometers at 200 Hz (mid-span, vehicle body). Every case runs ``shm simulate`` in a fresh subprocess;
its peak resident set size comes from ``os.wait4`` (that child's own ``ru_maxrss``). Figures go to
docs/performance.md, section "Simulator memory".

Usage::

    .venv/bin/python benchmarks/bench_memory.py [--t-end-s 60 150 300 600] [--fs-hz 200]
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

SCENARIO = """\
name = "memory benchmark: sprung mass over a 60-element span"
bridge_preset = "{root}/configs/bridges/ballasted_25m.toml"

[bridge]
elements_per_span = 60

[[vehicles]]
model = "sprung_mass"
mass_kg = 5750.0
stiffness_n_per_m = 1.595e6
damping_ns_per_m = 5.0e3
x0_m = 0.0

[motion]
speed_mps = 0.1

[track]
profile = "smooth"
approach_m = 0.0
exit_m = 0.0

[solver]
t_end_s = {t_end_s}

[[sensors]]
name = "midspan_acc"
on = "bridge"
quantity = "acceleration"
x_m = 12.5
fs_hz = {fs_hz}
noise_std = 0.002

[[sensors]]
name = "body_acc"
on = "vehicle"
vehicle = 0
dof = "body"
quantity = "acceleration"
fs_hz = {fs_hz}
"""


def run_case(t_end_s: float, fs_hz: float, folder: Path) -> tuple[float, float, int, str]:
    """Wall time (s), peak RSS (MB), exit code and the last line of stderr of one ``shm simulate`` run."""
    scenario = folder / f"memory_{t_end_s:g}s.toml"
    scenario.write_text(SCENARIO.format(root=ROOT, t_end_s=float(t_end_s), fs_hz=float(fs_hz)))
    out = folder / f"memory_{t_end_s:g}s.mcap"
    cmd = [str(ROOT / ".venv" / "bin" / "shm"), "simulate", str(scenario), "--out", str(out), "--no-progress"]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    assert proc.stderr is not None
    err = proc.stderr.read()
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    last = err.strip().splitlines()[-1] if err.strip() else ""
    return wall, usage.ru_maxrss / 1024.0, proc.returncode, last  # ru_maxrss is in KiB on Linux


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end-s", type=float, nargs="+", default=[60.0, 150.0, 300.0, 600.0])
    ap.add_argument("--fs-hz", type=float, default=200.0)
    a = ap.parse_args()
    print(f"# {platform.node()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
          f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, load average "
          f"{', '.join(f'{x:.1f}' for x in os.getloadavg())}")
    print(f"# {' '.join(sys.argv)}")
    print("| solver.t_end_s | wall | peak RSS | exit |")
    print("|---|---|---|---|")
    with tempfile.TemporaryDirectory(prefix="bench_memory_") as tmp:
        for t_end in a.t_end_s:
            wall, rss_mb, rc, last = run_case(t_end, a.fs_hz, Path(tmp))
            note = "" if rc == 0 else f" ({last})"
            print(f"| {t_end:g} s | {wall:.1f} s | {rss_mb:.0f} MB | {rc}{note} |", flush=True)


if __name__ == "__main__":
    main()
