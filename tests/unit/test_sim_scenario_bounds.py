"""Hostile physical values in a scenario: rejected at load time naming the key, never NaN samples, a hang or
the wrong key.

Oracle: the scenario contract (docs/configs.md, "Plausible bounds"): a value outside its bounds is a
ConfigError (exit 2) naming the file and the key; a pass with non-finite output stops with exit 1 naming the
likely key; a bridge that cannot be assembled names a ``[bridge]`` key, not the temperature coefficient; a pass
of more than ``MAX_STEPS`` integration steps is refused before stepping.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from shm.cli.main import main
from shm.config import ConfigError
from simulator import run
from simulator.checks import SimulationError, check_finite_output, likely_key
from simulator.scenario import load_scenario

BASE = """
[bridge]
spans_m = [20.0]
E_pa = 3.0e10
I_m4 = 1.0
mass_per_m_kg = 10000.0
elements_per_span = 8
damping_ratio = 0.01
[motion]
speed_mps = 20.0
[track]
approach_m = 2.0
exit_m = 0.0
[solver]
free_vibration_s = 0.1
[[vehicles]]
model = "sprung_mass"
mass_kg = 1000.0
stiffness_n_per_m = 1e6
x0_m = -2.0
[[sensors]]
name = "mid"
on = "bridge"
quantity = "acceleration"
x_m = 10.0
fs_hz = 100.0
"""

LOAD_TIME_S = 5.0  # a rejected file is refused at load time: no time stepping (1 s typical, shared cores)


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "scenario.toml"
    p.write_text(text)
    return p


@pytest.mark.parametrize(("old", "new", "key"), [
    # findings: these exited 0 with NaN/inf samples, hung, or blamed bridge.temperature_coefficient_per_c
    ("speed_mps = 20.0", "speed_mps = 1e308", "motion.speed_mps"),
    ("speed_mps = 20.0", "speed_mps = 1e-300", "motion.speed_mps"),
    ("mass_kg = 1000.0", "mass_kg = 1e308", "vehicles[0].mass_kg"),
    ("E_pa = 3.0e10", "E_pa = 1e308", "bridge.E_pa"),
    ("I_m4 = 1.0", "I_m4 = 1e308", "bridge.I_m4"),
    ("spans_m = [20.0]", "spans_m = [1e308]", "bridge.spans_m[0]"),
    ("mass_per_m_kg = 10000.0", "mass_per_m_kg = 1e308", "bridge.mass_per_m_kg"),
    ("stiffness_n_per_m = 1e6", "stiffness_n_per_m = 1e308", "vehicles[0].stiffness_n_per_m"),
    ("elements_per_span = 8", "elements_per_span = 100000000", "bridge.elements_per_span"),
    ("elements_per_span = 8", "elements_per_span = 1000\nspans_m = [" + ", ".join(["20.0"] * 30) + "]",
     "bridge.elements_per_span"),
    ("fs_hz = 100.0", "fs_hz = 1e308", "sensors[0].fs_hz"),
    ("x_m = 10.0", "x_m = 10.0\nsnr_db = -1e308", "sensors[0].snr_db"),
    ("x_m = 10.0", "x_m = 10.0\nsnr_db = 1e308", "sensors[0].snr_db"),
    ("x_m = 10.0", "x_m = 10.0\nnoise_std = 1e308", "sensors[0].noise_std"),
    ("free_vibration_s = 0.1", "free_vibration_s = 1e308", "solver.free_vibration_s"),
    ("x0_m = -2.0", "x0_m = -1e308", "vehicles[0].x0_m"),
    ("approach_m = 2.0", "approach_m = 1e308", "track.approach_m"),
    ("speed_mps = 20.0", "speed_mps = 20.0\nacceleration_mps2 = -1e308", "motion.acceleration_mps2"),
    ("[motion]", "[passes]\ncount = 1000000000\n[motion]", "passes.count"),
    ("[motion]", "[passes]\ntemperature_c = 1e308\n[motion]", "passes.temperature_c"),
    ("[motion]", "[passes]\ntemperature_spread_c = 1e308\n[motion]", "passes.temperature_spread_c"),
    ("[motion]", "[passes]\ngap_s = 1e308\n[motion]", "passes.gap_s"),
    ("damping_ratio = 0.01", "damping_ratio = 0.01\ntemperature_coefficient_per_c = 1e308",
     "bridge.temperature_coefficient_per_c"),
    ("damping_ratio = 0.01", "damping_ratio = 0.01\nreference_temperature_c = -1e308",
     "bridge.reference_temperature_c"),
    ("[motion]", "[measurement.odometry]\naxle_event_extra_rate = 1e308\n[motion]",
     "measurement.odometry.axle_event_extra_rate"),
    ("[motion]", "[measurement.sensors]\ndrift_per_s = {mid = 1e308}\n[motion]", "measurement.sensors.drift_per_s.mid"),
    ("[motion]", "[measurement.train_info]\nmass_error = 1e308\n[motion]", "measurement.train_info.mass_error"),
])
def test_implausible_values_are_rejected_at_load_time(tmp_path: Path, old: str, new: str, key: str) -> None:
    assert old in BASE
    text = BASE.replace(old, new, 1)
    if "spans_m = [20.0, " in text:  # several spans: drop the single-span line
        text = text.replace("spans_m = [20.0]\n", "", 1)
    t0 = time.perf_counter()
    with pytest.raises(ConfigError) as exc:
        load_scenario(_write(tmp_path, text))
    assert exc.value.key == key
    assert time.perf_counter() - t0 < LOAD_TIME_S


def test_limits_read_as_numbers(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"must be <= 1e\+13, got 1e\+308"):
        load_scenario(_write(tmp_path, BASE.replace("E_pa = 3.0e10", "E_pa = 1e308")))


def test_the_bounds_accept_the_extremes(tmp_path: Path) -> None:
    text = BASE.replace("speed_mps = 20.0", "speed_mps = 200.0").replace("E_pa = 3.0e10", "E_pa = 1e13").replace(
        "[motion]", "[passes]\ncount = 100000\ntemperature_c = -80.0\n[motion]")
    s = load_scenario(_write(tmp_path, text))
    assert (s.motion.speed_mps, s.bridge.E_pa, s.passes.count) == (200.0, 1e13, 100000)


def test_non_finite_output_stops_the_run_with_exit_1_naming_the_key(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                                     capsys: pytest.CaptureFixture[str]) -> None:
    # a NaN produced anywhere below the sensors (here: injected into the noise) is caught before the pass is written
    p = _write(tmp_path, BASE.replace("stiffness_n_per_m = 1e6", "stiffness_n_per_m = 1e12"))
    monkeypatch.setattr(run, "add_noise", lambda clean, **_: np.where(np.arange(clean.size) == 3, np.nan, clean))
    out = tmp_path / "o.mcap"
    assert main(["simulate", str(p), "--out", str(out), "--no-progress"]) == 1
    err = capsys.readouterr().err
    assert "non-finite" in err and "sensor 'mid'" in err and "likely cause: vehicles[0].stiffness_n_per_m" in err
    assert "Traceback" not in err


def test_check_finite_output_names_the_stream(tmp_path: Path) -> None:
    from shm.record import Record

    s = load_scenario(_write(tmp_path, BASE))
    ok = {"a": Record(stream="a", quantity="acceleration", unit="m/s^2", fs_hz=10.0, t0_ns=0, samples=np.zeros(4))}
    check_finite_output(ok, s, pass_index=0, file="f.toml")
    bad = {"a": Record(stream="a", quantity="acceleration", unit="m/s^2", fs_hz=10.0, t0_ns=0,
                       samples=np.array([0.0, np.inf, np.nan, 1.0]))}
    with pytest.raises(SimulationError, match="sensor 'a' has 2 non-finite sample") as exc:
        check_finite_output(bad, s, pass_index=2, file="f.toml")
    assert exc.value.file == "f.toml" and "pass 2" in exc.value.reason


def test_bridge_that_cannot_be_built_names_a_bridge_key(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # finding: an overflow in E, I or spans was reported as bridge.temperature_coefficient_per_c
    s = load_scenario(_write(tmp_path, BASE.replace("I_m4 = 1.0", "I_m4 = 1e4")))

    def overflow(*_a: object, **_k: object) -> None:
        raise ValueError("array must not contain infs or NaNs")

    monkeypatch.setattr(run, "build_bridge", overflow)
    with pytest.raises(ConfigError, match="cannot be built") as exc:
        run.prepare_pass(s, 0)
    assert exc.value.key == "bridge.I_m4"
    assert likely_key(s, under="bridge", with_value=True) == "bridge.I_m4 = 10000"


def test_a_pass_of_too_many_steps_is_refused_before_stepping(tmp_path: Path) -> None:
    text = BASE.replace("[solver]", "[solver]\ndt_s = 1e-7\nt_end_s = 86400.0").replace("fs_hz = 100.0", "fs_hz = 1e5")
    s = load_scenario(_write(tmp_path, text))
    t0 = time.perf_counter()
    with pytest.raises(ConfigError, match="integration steps") as exc:
        run.prepare_pass(s, 0)
    assert exc.value.key == "solver.dt_s"
    assert time.perf_counter() - t0 < LOAD_TIME_S
