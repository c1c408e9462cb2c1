"""``shm simulate`` and ``shm sweep`` find a scenario's relative paths next to the scenario file, from any cwd.

Oracle: the scenario contract (docs/configs.md: relative ``train`` and ``track.file`` resolve next to the
scenario file first) — the recording made from another working directory holds the same samples as the
in-process run of the scenario loaded by its absolute path.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pipelines.transport.testing import Proc, shm_command
from shm.io import read_bundles

pytestmark = [pytest.mark.integration, pytest.mark.timeout(120)]

TRAIN = """
[[vehicles]]
model = "two_axle"
mass_kg = 10000.0
stiffness_n_per_m = 1e6
damping_ns_per_m = 1e4
axle_mass_kg = 500.0
pitch_inertia_kgm2 = 1e4
axle_spacing_m = 5.0
"""

SCENARIO = """
train = "train.toml"
[bridge]
spans_m = [12.0]
E_pa = 3.0e10
I_m4 = 0.5
mass_per_m_kg = 8000.0
elements_per_span = 8
[motion]
speed_mps = 25.0
[track]
profile = "file"
file = "rail.csv"
approach_m = 5.0
exit_m = 0.0
[solver]
free_vibration_s = 0.1
[[sensors]]
name = "acc"
on = "bridge"
quantity = "acceleration"
x_m = 6.0
fs_hz = 200.0
[[sensors]]
name = "axle"
on = "vehicle"
dof = "axle1"
quantity = "acceleration"
fs_hz = 200.0
"""


@pytest.fixture
def case(tmp_path: Path) -> Path:
    d = tmp_path / "case"
    d.mkdir()
    (d / "train.toml").write_text(TRAIN)
    x = np.linspace(-30.0, 40.0, 701)
    (d / "rail.csv").write_text("x_m,z_m\n" + "".join(f"{a},{1e-3 * np.sin(a)}\n" for a in x))
    (d / "scenario.toml").write_text(SCENARIO)
    (tmp_path / "elsewhere").mkdir()
    return d


SAME_RUN_ATOL = 1e-6
"""Relative to each record's peak: round-off across processes is ~1e-9 of it, a wrong file O(1)."""


def test_simulate_from_another_directory(case: Path) -> None:
    from simulator.run import simulate_pass
    from simulator.scenario import load_scenario

    cwd = case.parent / "elsewhere"
    p = Proc([*shm_command(), "simulate", "../case/scenario.toml", "--out", "out.mcap", "--no-progress"], cwd,
             "simulate", cwd=cwd)
    assert p.wait(90) == 0
    got = read_bundles(cwd / "out.mcap")[0]
    expected = simulate_pass(load_scenario(case / "scenario.toml"))
    for name, r in expected.records.items():
        # Same scenario and files in two processes: equal up to the summation order of the linear algebra
        # (measured up to 7e-12 absolute, 1e-6 of the peak would be a different profile or scenario by far).
        peak = float(np.max(np.abs(r.samples)))
        np.testing.assert_allclose(got.records[name].samples, r.samples, rtol=0, atol=SAME_RUN_ATOL * peak)
    assert np.abs(expected.records["axle"].samples).max() > 0.1  # the profile file is really in use


def test_sweep_from_another_directory(case: Path) -> None:
    cwd = case.parent / "elsewhere"
    p = Proc([*shm_command(), "sweep", "../case/scenario.toml", "--speeds-kmh", "80:100:20", "--out", "sw", "--quiet"],
             cwd, "sweep", cwd=cwd)
    assert p.wait(90) == 0
    lines = (cwd / "sw" / "sweep.csv").read_text().splitlines()
    assert len(lines) == 3
