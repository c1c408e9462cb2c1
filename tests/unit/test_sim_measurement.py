"""Measurement errors, each tested against its definition (``simulator.measurement`` module docstring).

Oracles: the definitions themselves — closed forms where an error is deterministic (scale error, drift,
TrainInfo factors, clock skew, offset and drift of a sensor) and the laws of sampling statistics where it is
random (the standard deviation of n normal draws has a relative standard error 1/sqrt(2(n-1)); a binomial
fraction sqrt(p(1-p)/n); a Poisson count sqrt(λ)). Statistical checks allow ``Z_TOL`` standard errors.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest

from shm.config import ConfigError, bind
from shm.meta import AxleEvent, VehicleInfo
from shm.timebase import NS_PER_S
from simulator.measurement import (
    measured_loads_n,
    measured_odometry,
    measurement_rng,
    perturb_axle_events,
    reported_vehicle,
    sensor_gains,
    vehicle_clock_ns,
)
from simulator.measurement_config import TrainInfoErrorConfig
from simulator.run import (
    operational,
    prepare_pass,
    simulate_pass,
    simulate_pass_with_truth,
    simulate_passes,
    simulate_passes_with_truth,
)
from simulator.scenario import Scenario

Z_TOL = 4.0
"""Standard errors allowed by a statistical check: a seeded draw passes or fails for ever, and 4 SE keeps a
correct model from failing (p ≈ 6e-5 per check) while a wrong σ by 10 % or more fails at these sample sizes."""

G = 9.81

BASE: dict[str, Any] = {
    "name": "measurement test",
    "bridge": {"spans_m": [10.0], "E_pa": 3.0e10, "I_m4": 0.5, "mass_per_m_kg": 10000.0, "elements_per_span": 8,
               "modes": 3, "damping_ratio": 0.02, "temperature_coefficient_per_c": -0.003},
    "vehicles": [{"model": "sprung_mass", "mass_kg": 5000.0, "stiffness_n_per_m": 1.0e6,
                  "damping_ns_per_m": 5.0e3}],
    "motion": {"speed_mps": 25.0},
    "track": {"approach_m": 0.0, "exit_m": 0.0},
    "solver": {"free_vibration_s": 0.2},
    "passes": {"count": 3, "mass_spread": 0.05, "temperature_spread_c": 5.0, "seed": 11},
    "sensors": [
        {"name": "acc", "on": "bridge", "quantity": "acceleration", "x_m": 5.0, "fs_hz": 200.0},
        {"name": "disp", "on": "bridge", "quantity": "displacement", "x_m": 5.0, "fs_hz": 200.0},
        {"name": "body", "on": "vehicle", "dof": "body", "quantity": "acceleration", "fs_hz": 200.0},
    ],
}


def scenario(**tables: Any) -> Scenario:
    """BASE with top-level tables replaced or merged (``measurement``, ``passes``, ``bridge`` ...)."""
    data = copy.deepcopy(BASE)
    for key, value in tables.items():
        data[key] = {**data[key], **value} if isinstance(data.get(key), dict) else value
    return bind(Scenario, data, file="test.toml")


# -- odometry -------------------------------------------------------------------------------------------------

def _kinematics(duration_s: float = 600.0, fs_hz: float = 50.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.arange(int(duration_s * fs_hz)) / fs_hz
    v = 20.0 + 0.01 * t
    return t, 20.0 * t + 0.005 * t**2, v


def test_gnss_fix_errors_have_the_configured_sigma_and_hold_between_fixes() -> None:
    t, x, v = _kinematics()
    sigma, rate = 2.0, 1.0
    xm, vm = measured_odometry(t, x, v, rng=np.random.default_rng(1), gnss_sigma_m=sigma, gnss_rate_hz=rate)
    err = xm - x
    per_fix = err.reshape(-1, 50)  # 50 samples per 1 s fix period
    np.testing.assert_allclose(per_fix, per_fix[:, :1] * np.ones((1, 50)), rtol=0, atol=1e-9)  # held between fixes
    fixes = per_fix[:, 0]
    n = fixes.size
    assert abs(fixes.std(ddof=1) / sigma - 1.0) < Z_TOL / np.sqrt(2 * (n - 1))
    assert abs(fixes.mean()) < Z_TOL * sigma / np.sqrt(n)
    np.testing.assert_array_equal(vm, v)  # the tachometer speed is not affected by GNSS noise


def test_dead_reckoning_error_is_scale_times_distance_plus_drift_times_time() -> None:
    t, x, v = _kinematics(60.0)
    eps, d = 0.004, 0.02
    xm, vm = measured_odometry(t, x, v, rng=np.random.default_rng(2), scale_error=eps, drift_mps=d)
    np.testing.assert_allclose(xm - x, eps * (x - x[0]) + d * t, rtol=0, atol=1e-9)
    np.testing.assert_allclose(vm, (1 + eps) * v + d, rtol=1e-15)
    # with fixes every 2 s the error restarts from the fix error at every fix
    xm, _ = measured_odometry(t, x, v, rng=np.random.default_rng(2), gnss_sigma_m=0.5, gnss_rate_hz=0.5,
                              scale_error=eps, drift_mps=d)
    f = (np.arange(t.size) // 100) * 100
    e = xm - x
    np.testing.assert_allclose(e - e[f], eps * (x - x[f]) + d * (t - t[f]), rtol=0, atol=1e-9)


def test_odometry_errors_through_the_simulator_match_sigma_and_drift() -> None:
    sigma, d = 0.8, 0.05
    base = scenario(passes={"count": 40, "mass_spread": 0.0})
    s = scenario(passes={"count": 40, "mass_spread": 0.0},
                 measurement={"odometry": {"gnss_sigma_m": sigma, "gnss_rate_hz": 20.0, "drift_mps": d}})
    fix_errors = []
    for k in range(40):
        true, meas = simulate_pass(base, pass_index=k).odometry, simulate_pass(s, pass_index=k).odometry
        assert true is not None and meas is not None
        np.testing.assert_array_equal(meas.t_ns, true.t_ns)
        e = meas.position_m - true.position_m
        t = (true.t_ns - true.t_ns[0]) / NS_PER_S
        fix = np.floor(t * 20.0 + 1e-9)
        first = np.concatenate([[True], fix[1:] != fix[:-1]])
        idx = np.maximum.accumulate(np.where(first, np.arange(t.size), 0))
        np.testing.assert_allclose(e - e[idx], d * (t - t[idx]), atol=1e-9)  # drift since the last fix
        np.testing.assert_allclose(meas.speed_mps, true.speed_mps + d, rtol=1e-12)
        fix_errors.extend(e[first])
    n = len(fix_errors)
    assert n > 400
    assert abs(np.std(fix_errors, ddof=1) / sigma - 1.0) < Z_TOL / np.sqrt(2 * (n - 1))


# -- axle events ----------------------------------------------------------------------------------------------

def _events(n: int) -> tuple[AxleEvent, ...]:
    """``n`` events 1 s apart: a jitter of milliseconds never reorders them."""
    return tuple(AxleEvent(bridge_id="B1", t_ns=(i + 1) * NS_PER_S, axle=i % 4, span=0,
                           kind="enter" if i % 2 else "leave", train_id="T1") for i in range(n))


def test_axle_event_jitter_miss_and_extra_rates() -> None:
    n, sigma, p, lam = 20_000, 0.002, 0.05, 0.02
    true = _events(n)
    jittered = perturb_axle_events(true, rng=np.random.default_rng(3), jitter_s=sigma, n_axles=4, n_spans=2)
    assert [(e.axle, e.kind) for e in jittered] == [(e.axle, e.kind) for e in true]
    dt = np.array([j.t_ns - e.t_ns for j, e in zip(jittered, true, strict=True)]) / NS_PER_S
    assert abs(dt.std(ddof=1) / sigma - 1.0) < Z_TOL / np.sqrt(2 * (n - 1))
    assert abs(dt.mean()) < Z_TOL * sigma / np.sqrt(n)
    both = perturb_axle_events(true, rng=np.random.default_rng(3), jitter_s=sigma, miss_rate=p, extra_rate=lam,
                               n_axles=4, n_spans=2)
    kept = {(e.t_ns, e.axle, e.kind) for e in jittered}
    survivors = [e for e in both if (e.t_ns, e.axle, e.kind) in kept]  # each keeps its own jitter draw
    extras = [e for e in both if (e.t_ns, e.axle, e.kind) not in kept]
    lost = n - len(survivors)
    assert abs(lost / n - p) < Z_TOL * np.sqrt(p * (1 - p) / n)
    assert abs(len(extras) - lam * n) < Z_TOL * np.sqrt(lam * n)
    assert all(true[0].t_ns <= e.t_ns <= true[-1].t_ns and 0 <= e.axle < 4 and 0 <= e.span < 2 for e in extras)
    assert {e.span for e in extras} == {0, 1} and {e.kind for e in extras} == {"enter", "leave"}
    assert [e.t_ns for e in both] == sorted(e.t_ns for e in both)


def test_axle_events_without_errors_are_returned_unchanged() -> None:
    ev = _events(10)
    assert perturb_axle_events(ev, rng=np.random.default_rng(0), n_axles=4, n_spans=1) is ev


# -- TrainInfo, load weighing ---------------------------------------------------------------------------------

def test_train_info_relative_errors() -> None:
    info = VehicleInfo(index=0, model="two_axle", axle_offsets_m=(0.0, 8.0), instrumented=True,
                       parameters={"mass_kg": 1e4, "pitch_inertia_kgm2": 2e5, "stiffness_n_per_m": 1e6,
                                   "damping_ns_per_m": 5e3, "axle_spacing_m": 8.0, "tyre_damping_ns_per_m": 1e3})
    cfg = TrainInfoErrorConfig(mass_error=0.1, stiffness_error=-0.2, damping_error=0.5, axle_spacing_error=0.01)
    r = reported_vehicle(info, cfg)
    assert r.parameters == pytest.approx({"mass_kg": 1.1e4, "pitch_inertia_kgm2": 2.2e5, "stiffness_n_per_m": 8e5,
                                          "damping_ns_per_m": 7.5e3, "axle_spacing_m": 8.08,
                                          "tyre_damping_ns_per_m": 1.5e3})
    assert r.axle_offsets_m == pytest.approx((0.0, 8.08))
    assert reported_vehicle(info, TrainInfoErrorConfig()) is info


def test_train_info_errors_on_the_stream_leave_the_physics_alone() -> None:
    base = scenario()
    s = scenario(measurement={"train_info": {"mass_error": 0.1, "stiffness_error": -0.05}})
    a, b = simulate_pass(base), simulate_pass(s)
    assert a.train is not None and b.train is not None
    pa, pb = a.train.vehicles[0].parameters, b.train.vehicles[0].parameters
    assert pb["mass_kg"] == pytest.approx(1.1 * pa["mass_kg"])
    assert pb["stiffness_n_per_m"] == pytest.approx(0.95 * pa["stiffness_n_per_m"])
    assert pb["damping_ns_per_m"] == pa["damping_ns_per_m"]
    for name in a.records:
        np.testing.assert_array_equal(a.records[name].samples, b.records[name].samples)


def test_measured_load_statistics() -> None:
    w = np.full(50_000, 4.0e5)
    sigma = 0.03
    rel = measured_loads_n(w, rng=np.random.default_rng(4), relative_sigma=sigma) / w - 1.0
    n = rel.size
    assert abs(rel.std(ddof=1) / sigma - 1.0) < Z_TOL / np.sqrt(2 * (n - 1))
    assert abs(rel.mean()) < Z_TOL * sigma / np.sqrt(n)


def test_measured_load_on_the_stream_is_the_true_pass_load_times_its_draw() -> None:
    sigma = 0.02
    s = scenario(measurement={"load": {"relative_sigma": sigma}})
    rel = []
    for k in range(3):
        b = simulate_pass(s, pass_index=k)
        assert b.train is not None
        true = operational(s, k).mass_factor * 5000.0 * G
        got = b.train.vehicles[0].parameters["measured_load_n"]
        z = measurement_rng(s.passes.seed, "load", k).standard_normal(1)[0]
        assert got == pytest.approx(true * (1 + sigma * z), rel=1e-12)
        rel.append(got / true - 1)
    assert len(set(rel)) == 3  # a new weighing per pass
    assert "measured_load_n" not in simulate_pass(scenario()).train.vehicles[0].parameters  # type: ignore[union-attr]


# -- bridge as published --------------------------------------------------------------------------------------

def test_published_bridge_differs_from_the_simulated_one_in_bridge_info_only() -> None:
    base = scenario()
    s = scenario(bridge={"published": {"E_pa": 3.6e10, "damping_ratio": 0.05}})
    a, b = simulate_pass(base), simulate_pass(s)
    assert a.bridge.properties["E_pa"] == 3.0e10 and a.bridge.properties["damping_ratio"] == 0.02
    assert b.bridge.properties == {**a.bridge.properties, "E_pa": 3.6e10, "damping_ratio": 0.05}
    assert prepare_pass(s).bridge.E_pa == prepare_pass(base).bridge.E_pa  # the physics uses the simulated E
    for name in a.records:
        np.testing.assert_array_equal(a.records[name].samples, b.records[name].samples)


# -- sensors: gain, offset, drift, clock skew, temperature ----------------------------------------------------

def test_sensor_gain_statistics_and_per_run_draw() -> None:
    g = sensor_gains(20_000, rng=np.random.default_rng(5), gain_sigma=0.02)
    assert abs((g - 1).std(ddof=1) / 0.02 - 1) < Z_TOL / np.sqrt(2 * (g.size - 1))
    s = scenario(measurement={"sensors": {"gain_sigma": 0.05}})
    expected = sensor_gains(3, rng=measurement_rng(11, "sensor_gain"), gain_sigma=0.05)
    for k in range(2):  # the same gain in every pass of the run
        a, b = simulate_pass(scenario(), pass_index=k), simulate_pass(s, pass_index=k)
        for i, name in enumerate(("acc", "disp", "body")):
            np.testing.assert_allclose(b.records[name].samples, expected[i] * a.records[name].samples,
                                       rtol=1e-12, atol=1e-15)


def test_sensor_offset_and_drift_since_the_run_start() -> None:
    s = scenario(passes={"start": "2026-12-18T06:00:00Z", "gap_s": 10.0},
                 measurement={"sensors": {"offset": {"disp": 1e-3}, "drift_per_s": {"disp": 2e-6, "acc": -1e-4}}})
    clean = list(simulate_passes(scenario(passes={"start": "2026-12-18T06:00:00Z", "gap_s": 10.0})))
    run0 = clean[0].records["disp"].t0_ns
    for a, b in zip(clean, simulate_passes(s), strict=True):
        r = a.records["disp"]
        t = (r.t0_ns - run0) / NS_PER_S + np.arange(len(r)) / r.fs_hz
        np.testing.assert_allclose(b.records["disp"].samples - r.samples, 1e-3 + 2e-6 * t, rtol=0, atol=1e-12)
        np.testing.assert_allclose(b.records["acc"].samples - a.records["acc"].samples, -1e-4 * t, rtol=0,
                                   atol=1e-12)
        np.testing.assert_array_equal(b.records["body"].samples, a.records["body"].samples)


def test_vehicle_clock_skew_stamps_vehicle_streams_in_vehicle_time() -> None:
    ppm = 200.0
    s = scenario(passes={"start": "2026-12-18T06:00:00Z", "gap_s": 600.0},
                 measurement={"sensors": {"clock_skew_ppm": ppm}})
    passes = list(simulate_passes(s))
    run0 = passes[0].records["acc"].t0_ns
    for k, b in enumerate(passes):
        bridge_t0 = b.records["acc"].t0_ns
        expected = bridge_t0 + round((bridge_t0 - run0) * ppm * 1e-6)
        assert vehicle_clock_ns(bridge_t0, ref_ns=run0, skew_ppm=ppm) == expected
        assert b.records["body"].t0_ns == expected and b.odometry is not None
        assert b.odometry.t_ns[0] == expected
        assert [e.t_ns for e in b.axle_events][0] == bridge_t0  # the bridge clock is the reference
        if k:
            assert b.records["body"].t0_ns - bridge_t0 > 0
        # odometry sample i is taken at vehicle time i/fs, i.e. true time (i/fs)/(1 + s) after the pass start
        tau = (b.odometry.t_ns - expected) / NS_PER_S
        x_true = operational(s, k).speed_mps * tau / (1 + ppm * 1e-6)
        np.testing.assert_allclose(b.odometry.position_m, x_true, rtol=0, atol=1e-9)


def test_temperature_sensor_reports_the_pass_temperature_that_sets_E() -> None:
    noise = 0.2
    sensors = [*BASE["sensors"], {"name": "temp", "on": "bridge", "quantity": "temperature", "x_m": 5.0,
                                  "fs_hz": 10.0, "noise_std": noise}]
    s = scenario(sensors=sensors, passes={"count": 30})
    resid = []
    for k in range(30):
        simulated = simulate_pass_with_truth(s, pass_index=k)
        b = simulated.bundle
        r = b.records["temp"]
        assert (r.quantity, r.unit, r.fs_hz, r.t0_ns) == ("temperature", "degC", 10.0, b.records["acc"].t0_ns)
        temp = simulated.truth.operational["temperature_c"]  # type: ignore[union-attr]
        resid.extend(r.samples - temp)
        e = prepare_pass(s, k).bridge.E_pa
        assert e == pytest.approx(3.0e10 * (1 - 0.003 * (temp - 20.0)), rel=1e-12)
    n = len(resid)
    assert abs(np.std(resid, ddof=1) / noise - 1.0) < Z_TOL / np.sqrt(2 * (n - 1))
    assert abs(np.mean(resid)) < Z_TOL * noise / np.sqrt(n)
    info = [x for x in simulate_pass(s).bridge.sensors if x.name == "temp"][0]
    assert (info.quantity, info.unit) == ("temperature", "degC")
    # the temperature sensor changes neither the integration step nor the other streams
    a, b = simulate_pass(scenario()), simulate_pass(s)
    for name in a.records:
        np.testing.assert_array_equal(a.records[name].samples, b.records[name].samples)


# -- defaults, seeding, bad input -----------------------------------------------------------------------------

def test_zero_errors_give_the_stream_without_errors() -> None:
    zero = {"odometry": {"gnss_sigma_m": 0.0, "gnss_rate_hz": 5.0, "scale_error": 0.0, "axle_event_jitter_s": 0.0},
            "sensors": {"gain_sigma": 0.0, "clock_skew_ppm": 0.0}, "train_info": {"mass_error": 0.0}}
    a, b = simulate_pass(scenario(), pass_index=1), simulate_pass(scenario(measurement=zero), pass_index=1)
    for name in a.records:
        np.testing.assert_array_equal(a.records[name].samples, b.records[name].samples)
    assert a.odometry is not None and b.odometry is not None
    np.testing.assert_array_equal(a.odometry.position_m, b.odometry.position_m)
    assert a.axle_events == b.axle_events and a.train == b.train and a.bridge == b.bridge


def test_measurement_draws_are_seeded_and_independent_of_other_streams() -> None:
    s = scenario(measurement={"odometry": {"gnss_sigma_m": 1.0, "axle_event_jitter_s": 0.01}})
    a, b = simulate_pass(s, pass_index=2), simulate_pass(s, pass_index=2)
    np.testing.assert_array_equal(a.odometry.position_m, b.odometry.position_m)  # type: ignore[union-attr]
    assert a.axle_events == b.axle_events
    # different models, and other seeded draws of the simulator, never share a stream
    draws = [measurement_rng(11, m, 2).random() for m in ("odometry", "axle_events", "load")]
    draws += [np.random.default_rng([11, 2, i]).random() for i in range(3)] + [np.random.default_rng(13).random()]
    assert len(set(draws)) == len(draws)
    with pytest.raises(ValueError, match="model='gnss'"):
        measurement_rng(1, "gnss")  # type: ignore[arg-type]


@pytest.mark.parametrize(("tables", "key", "reason"), [
    ({"passes": {"start": "18/12/2026"}}, "passes.start", "not an ISO 8601"),
    ({"passes": {"start": "2026-12-18T06:00:00"}}, "passes.start", "no UTC offset"),
    ({"passes": {"gap_s": -1.0}}, "passes.gap_s", ">= 0.0"),
    ({"measurement": {"odometry": {"gnss_sigma_m": -0.1}}}, "measurement.odometry.gnss_sigma_m", ">= 0.0"),
    ({"measurement": {"odometry": {"gnss_rate_hz": 0.0}}}, "measurement.odometry.gnss_rate_hz", "> 0.0"),
    ({"measurement": {"odometry": {"axle_event_miss_rate": 1.0}}}, "measurement.odometry.axle_event_miss_rate",
     "< 1.0"),
    ({"measurement": {"odometry": {"drift_mps": float("nan")}}}, "measurement.odometry.drift_mps", "finite"),
    ({"measurement": {"odometry": {"speed_sigma": 1.0}}}, "measurement.odometry.speed_sigma", "unknown key"),
    ({"measurement": {"load": {"relative_sigma": -0.01}}}, "measurement.load.relative_sigma", ">= 0.0"),
    ({"measurement": {"train_info": {"mass_error": -1.0}}}, "measurement.train_info.mass_error", "> -1.0"),
    ({"measurement": {"sensors": {"offset": {"nope": 1.0}}}}, "measurement.sensors.offset.nope", "no sensor"),
    ({"measurement": {"sensors": {"drift_per_s": {"acc": float("inf")}}}}, "measurement.sensors.drift_per_s.acc",
     "finite"),
    ({"measurement": {"sensors": {"clock_skew_ppm": 1e5}}}, "measurement.sensors.clock_skew_ppm", "< 10000.0"),
    ({"bridge": {"published": {"E_pa": 0.0}}}, "bridge.published.E_pa", "> 0.0"),
    ({"bridge": {"published": {"support_stiffness_n_per_m": 1e9}}}, "bridge.published.support_stiffness_n_per_m",
     "rigid supports"),
    ({"bridge": {"published": {"EI": 1.0}}}, "bridge.published.EI", "unknown key"),
    ({"sensors": [{"name": "t", "on": "vehicle", "quantity": "temperature", "fs_hz": 1.0, "dof": "body"}]},
     "sensors[0].quantity", "bridge quantity"),
    ({"sensors": [{"name": "t", "on": "bridge", "quantity": "temperature", "x_m": 1.0, "fs_hz": 1.0,
                   "snr_db": 20.0}]}, "sensors[0].snr_db", "noise_std"),
])
def test_bad_measurement_keys_name_the_key(tables: dict[str, Any], key: str, reason: str) -> None:
    with pytest.raises(ConfigError) as exc:
        scenario(**tables)
    assert exc.value.key == key and reason in exc.value.reason and exc.value.file == "test.toml"



def test_vehicle_samples_are_taken_at_the_vehicle_clock_instants() -> None:
    """Sample k of a vehicle sensor is the signal at true time (k/fs)/(1 + s) after the pass start."""
    ppm = 5000.0  # large, so that the stretch within one pass is many samples' worth of phase
    a, b = simulate_pass(scenario()), simulate_pass(scenario(measurement={"sensors": {"clock_skew_ppm": ppm}}))
    from scipy.interpolate import CubicSpline

    ra, rb = a.records["body"], b.records["body"]
    t_true = np.arange(len(rb)) / rb.fs_hz / (1 + ppm * 1e-6)
    expected = CubicSpline(np.arange(len(ra)) / ra.fs_hz, ra.samples)(t_true)  # the unskewed signal at those times
    inner = slice(5, -5)  # away from the resampling edges
    stretch = np.abs(rb.samples - ra.samples)[inner].max()
    assert stretch > 0.01 * np.abs(ra.samples).max()  # the skew is visible in one pass
    # cubic interpolation of a 200 Hz record of a ≤ 30 Hz response: errors far below the skew's own effect
    assert np.abs(rb.samples - expected)[inner].max() < 0.01 * stretch


def test_damage_onset_and_growth_per_pass() -> None:
    zone = {"x_start_m": 4.0, "x_end_m": 6.0, "severity": 0.3, "onset_pass": 2, "growth_per_pass": 0.4}
    steady = {"x_start_m": 1.0, "x_end_m": 2.0, "severity": 0.1}
    s = scenario(bridge={"damage": [zone, steady]}, passes={"count": 5})
    z = s.bridge.damage[0]
    assert [z.severity_at(k) for k in range(5)] == [None, None, 0.3, pytest.approx(0.7), 0.99]  # capped
    healthy = scenario(bridge={"damage": [steady]}, passes={"count": 5})
    for k, (b, truth) in enumerate((x.bundle, x.truth) for x in simulate_passes_with_truth(s)):
        assert truth is not None
        sev = [d["severity"] for d in truth.damage]
        assert sev == ([0.1] if k < 2 else [pytest.approx(z.severity_at(k)), 0.1])
        ref = simulate_pass(healthy, pass_index=k)
        same = np.array_equal(b.records["disp"].samples, ref.records["disp"].samples)
        assert same == (k < 2)  # before the onset the bridge is the one without the zone
    assert s.bridge.at_pass(0).damage == healthy.bridge.damage
    assert healthy.bridge.at_pass(3) is healthy.bridge  # no onset or growth: one model for every pass


def test_iso8601_start() -> None:
    from shm.timebase import iso8601_to_ns, ns_to_iso8601

    t = iso8601_to_ns("2026-12-18T06:00:00Z")
    assert t == 1_797_573_600 * NS_PER_S and iso8601_to_ns("2026-12-18T07:00:00.000001+01:00") == t + 1000
    assert ns_to_iso8601(t + 1500) == "2026-12-18T06:00:00.000001Z"
    with pytest.raises(ValueError, match="before 1970"):
        iso8601_to_ns("1969-12-31T23:59:59Z")
    b = simulate_pass(scenario(passes={"start": "2026-12-18T06:00:00Z"}), t_start_ns=t)
    assert b.records["acc"].t0_ns == t and b.axle_events[0].t_ns == t
    first = next(iter(simulate_passes(scenario(passes={"start": "2026-12-18T06:00:00Z"}))))
    assert first.records["acc"].t0_ns == t
