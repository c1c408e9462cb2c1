"""The train-mounted ``twin`` method through the documented commands: ``shm simulate`` → ``shm baseline`` →
``shm analyze`` on real MCAP files.

Oracles: the simulated truth of a 30 % stiffness loss over 10 % of the span (the detector never sees it):
on ISO 8608 class A track, with the rail profile estimated from the axle accelerometers, the per-pass
``score`` of damaged passes lies above every healthy pass's, the pooled ``fleet_score`` of damaged passes
lies above the threshold (1.0) while healthy windows stay below it, and the located zone lies within 10 %
of the span of the true zone; the baseline file carries the fleet calibration and says the twin ran on
the estimated profile.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import pandas as pd

from pipelines.baseline import load_baseline

SCENARIO = """name = "twin integration"
[bridge]
spans_m = [16.0]
E_pa = 3.0e10
I_m4 = 0.5
mass_per_m_kg = 6000.0
damping_ratio = 0.02
elements_per_span = 16
[motion]
speed_mps = 14.0
[track]
profile = "iso8608"
class = "A"
seed = 3
approach_m = 12.0
exit_m = 20.0
[solver]
free_vibration_s = 1.5
[passes]
count = 12
speed_spread_mps = 0.3
mass_spread = 0.02
seed = 1
[[vehicles]]
model = "quarter_car"
mass_kg = 8000.0
stiffness_n_per_m = 6.0e5
damping_ns_per_m = 2.0e4
axle_mass_kg = 800.0
tyre_stiffness_n_per_m = 8.0e6
x0_m = -12.0
[[vehicles]]
model = "quarter_car"
mass_kg = 8000.0
stiffness_n_per_m = 6.0e5
damping_ns_per_m = 2.0e4
axle_mass_kg = 800.0
tyre_stiffness_n_per_m = 8.0e6
x0_m = -20.0
[[sensors]]
name = "v1_body"
on = "vehicle"
vehicle = 0
dof = "body"
quantity = "acceleration"
fs_hz = 100.0
snr_db = 30.0
[[sensors]]
name = "v2_body"
on = "vehicle"
vehicle = 1
dof = "body"
quantity = "acceleration"
fs_hz = 100.0
snr_db = 30.0

[[sensors]]
name = "v1_axle"
on = "vehicle"
vehicle = 0
dof = "axle1"
quantity = "acceleration"
fs_hz = 100.0
snr_db = 30.0

[[sensors]]
name = "v2_axle"
on = "vehicle"
vehicle = 1
dof = "axle1"
quantity = "acceleration"
fs_hz = 100.0
snr_db = 30.0
"""
PIPELINE = """
site = "demo"
alarms = ""
[[methods]]
name = "twin"
[methods.params]
fleet_passes = 4
"""
SPAN_M = 16.0
ZONE_CENTRE_M = 6.8


def run(cmd: list[str], *args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    out = subprocess.run([*cmd, *args], capture_output=True, text=True, timeout=300, cwd=cwd)
    assert out.returncode == 0, out.stdout + out.stderr
    return out


def test_twin_detects_and_locates_through_the_cli(shm_exe: list[str], tmp_path: Path) -> None:
    (tmp_path / "healthy.toml").write_text(SCENARIO)
    test = SCENARIO.replace("seed = 1\n", "seed = 500\n").replace("count = 12", "count = 8")
    (tmp_path / "test.toml").write_text(test)
    damaged = SCENARIO.replace("seed = 1\n", "seed = 900\n").replace("count = 12", "count = 8").replace(
        "elements_per_span = 16", "elements_per_span = 16\n[[bridge.damage]]\nx_start_m = 6.0\nx_end_m = 7.6\n"
        "severity = 0.3")
    (tmp_path / "damaged.toml").write_text(damaged)
    (tmp_path / "p.toml").write_text(PIPELINE)
    for name in ("healthy", "test", "damaged"):
        run(shm_exe, "simulate", f"{name}.toml", "--out", f"{name}.mcap", "--no-progress", cwd=tmp_path)
    run(shm_exe, "baseline", "healthy.mcap", "--config", "p.toml", "--out", "b.npz", cwd=tmp_path)
    fleet = load_baseline(tmp_path / "b.npz").methods["twin"].fleet
    assert fleet is not None and fleet.passes == 4 and fleet.threshold > 0
    assert load_baseline(tmp_path / "b.npz").methods["twin"].reference.twin_track == "estimated"
    rows = {}
    for name in ("test", "damaged"):
        run(shm_exe, "analyze", f"{name}.mcap", "--config", "p.toml", "--baseline", "b.npz", "--out", f"{name}.csv",
            cwd=tmp_path)
        rows[name] = pd.read_csv(tmp_path / f"{name}.csv")
    fh = rows["test"].query("metric == 'fleet_score'").value
    fd = rows["damaged"].query("metric == 'fleet_score'").value
    assert len(fh) == len(fd) == 8 - 4 + 1  # one fleet score per pass once the window is full
    assert fh.max() < 1.0 < fd.min()
    assert rows["test"].query("metric == 'score'").value.max() < rows["damaged"].query("metric == 'score'").value.min()
    loc = rows["damaged"].query("metric == 'score'").location_m
    assert abs(loc.median() - ZONE_CENTRE_M) < 0.1 * SPAN_M
