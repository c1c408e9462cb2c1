"""The run API: bundles carry one record per sensor, odometry, axle events and metadata; the truth beside them.

Oracles: kinematics (constant speed: the first axle enters at x0 = 0 at t = 0 and leaves at L / v), the
sensor contract (rate, length, t0), seeded determinism and the documented pass timing.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from shm.timebase import NS_PER_S
from simulator.run import (
    operational,
    pass_truth,
    simulate_pass,
    simulate_pass_with_truth,
    simulate_passes,
    simulate_passes_with_truth,
)
from simulator.scenario import PassesConfig, SensorConfig, load_scenario


@pytest.fixture
def scenario(repo_root: Path):  # type: ignore[no-untyped-def]
    return load_scenario(repo_root / "configs" / "scenarios" / "sprung_mass_25m.toml")


def test_bundle_contents(scenario) -> None:  # type: ignore[no-untyped-def]
    simulated = simulate_pass_with_truth(scenario, t_start_ns=10 * NS_PER_S)
    b = simulated.bundle
    assert set(b.records) == {s.name for s in scenario.sensors}
    mid = b.record("midspan_disp")
    assert mid.fs_hz == 1000.0 and mid.t0_ns == 10 * NS_PER_S and mid.unit == "m"
    assert mid.samples.min() < 0  # a loaded span deflects downward
    v = scenario.motion.speed_mps
    leave = [e for e in b.axle_events if e.kind == "leave"]
    enter = [e for e in b.axle_events if e.kind == "enter"]
    assert enter[0].t_ns == 10 * NS_PER_S
    assert (leave[0].t_ns - 10 * NS_PER_S) / NS_PER_S == pytest.approx(25.0 / v, abs=1e-6)
    assert b.odometry is not None
    np.testing.assert_allclose(np.diff(b.odometry.position_m), v / 1000.0, rtol=1e-9)
    assert b.bridge.properties["E_pa"] == scenario.bridge.E_pa
    assert simulated.truth is not None and simulated.truth.operational["speed_mps"] == pytest.approx(v)
    assert not hasattr(b, "truth")  # what a method is given cannot reach the truth
    assert b.train is not None and b.train.vehicles[0].axle_offsets_m == (0.0,)
    duration = 25.0 / v + scenario.solver.free_vibration_s
    assert len(mid) == pytest.approx(duration * 1000.0, abs=2)


def test_passes_are_deterministic_and_vary(scenario) -> None:  # type: ignore[no-untyped-def]
    s = replace(scenario, passes=PassesConfig(count=3, speed_spread_mps=1.0, mass_spread=0.05,
                                              temperature_spread_c=5.0, seed=7))
    a_t = list(simulate_passes_with_truth(s))
    a = [x.bundle for x in a_t]
    b = list(simulate_passes(s))
    assert len(a) == 3
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x.record("body_acc").samples, y.record("body_acc").samples)
    speeds = [x.truth.operational["speed_mps"] for x in a_t]
    assert [x.truth for x in a_t] == [pass_truth(s, k) for k in range(3)]  # the truth is the scenario's
    assert len(set(speeds)) == 3
    assert operational(s, 1).speed_mps == pytest.approx(speeds[1])
    gap_ns = a[1].record("midspan_disp").t0_ns - a[0].record("midspan_disp").end_ns
    assert gap_ns == pytest.approx(5 * NS_PER_S, abs=2e6)


def test_decimation_and_noise(scenario) -> None:  # type: ignore[no-untyped-def]
    sensors = (SensorConfig(name="d200", on="bridge", quantity="displacement", x_m=12.5, fs_hz=200.0),
               SensorConfig(name="d1k", on="bridge", quantity="displacement", x_m=12.5, fs_hz=1000.0),
               SensorConfig(name="noisy", on="bridge", quantity="displacement", x_m=12.5, fs_hz=1000.0,
                            noise_std=1e-4),
               SensorConfig(name="snr", on="bridge", quantity="displacement", x_m=12.5, fs_hz=1000.0, snr_db=20.0))
    b = simulate_pass(replace(scenario, sensors=sensors))
    d1k = b.record("d1k").samples
    d200 = b.record("d200").samples
    # a low-frequency signal survives anti-aliased decimation (compare away from the edges)
    np.testing.assert_allclose(d200[20:-20], d1k[::5][20:-20], atol=0.02 * np.abs(d1k).max())
    resid = b.record("noisy").samples - d1k
    assert np.std(resid) == pytest.approx(1e-4, rel=0.1)
    resid = b.record("snr").samples - d1k
    assert np.std(resid) == pytest.approx(np.sqrt(np.mean(d1k**2)) / 10.0, rel=0.1)


def test_sensor_errors_name_the_key(scenario) -> None:  # type: ignore[no-untyped-def]
    from shm.config import ConfigError

    bad = (SensorConfig(name="x", on="vehicle", quantity="acceleration", vehicle=0, dof="bogie1", fs_hz=100.0),)
    with pytest.raises(ConfigError, match=r"sensors\[0\].dof"):
        simulate_pass(replace(scenario, sensors=bad))


def test_decelerating_train_stops_and_stays(scenario) -> None:  # type: ignore[no-untyped-def]
    from simulator.scenario import MotionConfig

    s = replace(scenario, motion=MotionConfig(speed_mps=5.0, acceleration_mps2=-2.0),
                solver=replace(scenario.solver, t_end_s=4.0))
    b = simulate_pass(s)
    assert b.odometry is not None
    # kinematics: stops after v/|a| = 2.5 s at v²/(2|a|) = 6.25 m and stays there
    assert b.odometry.position_m[-1] == pytest.approx(6.25, abs=1e-9)
    assert np.all(np.diff(b.odometry.position_m) >= -1e-12)
    assert b.odometry.speed_mps[-1] == 0.0
    assert not [e for e in b.axle_events if e.kind == "leave"]
    assert np.all(np.isfinite(b.record("midspan_disp").samples))
