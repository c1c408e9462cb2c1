"""``shm sweep`` parts that do not need the simulator: speed parsing, scenario preparation, table, plot.

Oracles: the parsing contract (inclusive ranges, exit code 2 with the option named), the table's
arithmetic recomputed by hand from known peaks, and the PNG file read back with matplotlib.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from shm.cli import CommandError
from shm.cli.main import main
from simulator.commands.sweep import parse_speeds_kmh, plot_sweep, sweep_table
from simulator.scenario import load_scenario
from simulator.sweep import SpeedPeaks, SweepResult, prepare_scenario


def test_range_is_inclusive() -> None:
    speeds = parse_speeds_kmh("140:460:5")
    assert len(speeds) == (460 - 140) // 5 + 1 == 65
    assert speeds[0] == 140 and speeds[-1] == 460
    np.testing.assert_allclose(np.diff(speeds), 5.0)
    # a stop that is not on the grid is not exceeded; float steps do not lose the last point
    assert parse_speeds_kmh("100:112:5") == (100.0, 105.0, 110.0)
    assert parse_speeds_kmh("0.1:0.3:0.1") == (0.1, 0.2, 0.3)
    assert parse_speeds_kmh("300:300:10") == (300.0,)


def test_lists_and_single_values() -> None:
    assert parse_speeds_kmh("300, 200,250") == (200.0, 250.0, 300.0)
    assert parse_speeds_kmh(" 320 ") == (320.0,)


@pytest.mark.parametrize(("text", "reason"), [
    ("", "empty"), ("140:460", "START:STOP:STEP"), ("140:460:5:1", "START:STOP:STEP"),
    ("a:460:5", "'a' is not a number"), ("140:460:0", "STEP must be > 0"), ("140:460:-5", "STEP must be > 0"),
    ("460:140:5", "must not be below START"), ("0:100:10", "must be > 0"), ("-5", "must be > 0"),
    ("200,200", "repeat"), ("1:100000:1", "at most"), ("nan", "finite"), ("200,,300", "not a number"),
])
def test_bad_speeds_are_rejected_with_the_option_named(text: str, reason: str) -> None:
    with pytest.raises(CommandError) as exc:
        parse_speeds_kmh(text)
    assert "--speeds-kmh" in str(exc.value) and reason in str(exc.value)


def test_cli_parse_error_exits_2_before_loading_the_scenario(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["sweep", "does_not_exist.toml", "--speeds-kmh", "140:oops:5"])
    err = capsys.readouterr().err
    assert code == 2
    assert "--speeds-kmh" in err and "'oops' is not a number" in err
    assert err.count("\n") == 1  # one line


SCENARIO = """
name = "two spans"
[bridge]
spans_m = [20.0, 30.0]
E_pa = 3.0e10
I_m4 = 2.0
mass_per_m_kg = 15000.0
damping_ratio = 0.01
[[vehicles]]
model = "moving_force"
mass_kg = 10000.0
x0_m = -5.0
[motion]
speed_mps = 30.0
acceleration_mps2 = 0.5
[solver]
t_end_s = 3.0
[passes]
count = 5
speed_spread_mps = 2.0
mass_spread = 0.1
temperature_spread_c = 4.0
[[sensors]]
name = "acc"
on = "bridge"
quantity = "acceleration"
x_m = 10.0
fs_hz = 500.0
snr_db = 20.0
"""


def test_prepare_scenario_is_deterministic_and_noise_free(tmp_path: Path) -> None:
    path = tmp_path / "s.toml"
    path.write_text(SCENARIO, encoding="utf-8")
    sc = prepare_scenario(load_scenario(path))
    assert sc.passes.count == 1
    assert sc.passes.speed_spread_mps == sc.passes.mass_spread == sc.passes.temperature_spread_c == 0.0
    assert sc.motion.acceleration_mps2 == 0.0 and sc.solver.t_end_s is None
    by_name = {s.name: s for s in sc.sensors}
    assert by_name["acc"].snr_db is None and by_name["acc"].noise_std is None
    # the scenario has an acceleration sensor but no displacement sensor: one per mid-span is added
    added = [s for s in sc.sensors if s.quantity == "displacement"]
    assert [s.x_m for s in added] == [10.0, 35.0]
    assert not [s for s in sc.sensors if s.quantity == "acceleration" and s.name != "acc"]


def _result() -> SweepResult:
    static = SpeedPeaks(displacement_m={"mid1": 2.0e-3, "mid2": 1.0e-3}, acceleration_mps2={"a1": 0.01})
    peaks = (
        SpeedPeaks({"mid1": 2.2e-3, "mid2": 1.5e-3}, {"a1": 1.0, "a2": 2.0}),
        SpeedPeaks({"mid1": 3.0e-3, "mid2": 3.5e-3}, {"a1": 4.0, "a2": 3.0}),
    )
    return SweepResult(speeds_kmh=(200.0, 300.0), peaks=peaks, static=static, static_speed_kmh=5.0)


def test_table_columns_and_arithmetic() -> None:
    table = sweep_table(_result())
    assert list(table["speed_kmh"]) == [200.0, 300.0]
    assert table["speed_mps"].iloc[1] == pytest.approx(300 / 3.6)
    assert list(table["peak_acc_mps2"]) == [2.0, 4.0]
    assert list(table["peak_acc_sensor"]) == ["a2", "a1"]
    assert list(table["acc_ok"]) == [True, False]  # 4.0 > 3.5 m/s² ballasted
    assert list(table["peak_disp_m"]) == [2.2e-3, 3.5e-3]
    # dynamic factor at the sensor with the largest static peak (mid1): 2.2/2.0 and 3.0/2.0
    assert list(table["dynamic_factor"]) == pytest.approx([1.1, 1.5])
    assert list(table["static_disp_m"]) == [2.0e-3, 2.0e-3]
    assert table["disp_mid2_m"].iloc[1] == 3.5e-3 and table["acc_a2_mps2"].iloc[0] == 2.0
    direct = sweep_table(_result(), track="direct_fastening")
    assert list(direct["acc_ok"]) == [True, True] and direct["acc_limit_mps2"].iloc[0] == 5.0


def test_table_without_a_static_response_gives_nan() -> None:
    r = _result()
    zero = SweepResult(r.speeds_kmh, r.peaks, SpeedPeaks({"mid1": 0.0, "mid2": 0.0}, {}), 5.0)
    assert all(math.isnan(v) for v in sweep_table(zero)["dynamic_factor"])


def test_plot_is_a_png(tmp_path: Path) -> None:
    import matplotlib.image

    out = plot_sweep(sweep_table(_result()), tmp_path / "sweep.png", title="test")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    img = matplotlib.image.imread(out)
    assert img.shape[0] > 500 and img.shape[1] > 500


def test_en_acceleration_cutoff() -> None:
    from simulator.sweep import en_acceleration_cutoff_hz

    # max(30 Hz, 1.5 f1, f3)
    assert en_acceleration_cutoff_hz(np.array([4.78, 19.1, 43.0])) == 43.0
    assert en_acceleration_cutoff_hz(np.array([2.0, 8.0, 18.0])) == 30.0
    assert en_acceleration_cutoff_hz(np.array([25.0, 26.0, 27.0])) == 37.5


def test_acceleration_filter_gain() -> None:
    # Oracle: steady-state sinusoids; a digital (bilinear) Butterworth of order 8 has
    # |H|² = 1 / (1 + (tan(πf/fs) / tan(πf_0/fs))^16), f_0 = 1.2 f_c, and forward-backward applies |H|².
    from simulator.sweep import ACC_FILTER_CORNER, ACC_FILTER_ORDER, lowpass

    fs, f_c = 1000.0, 40.0
    t = np.arange(20_000) / fs
    for f in (0.5 * f_c, f_c, 2.0 * f_c):
        y = lowpass(np.sin(2 * np.pi * f * t), fs, ACC_FILTER_CORNER * f_c, ACC_FILTER_ORDER)
        gain = np.sqrt(2.0 * np.mean(y[5000:-5000] ** 2))
        ratio = np.tan(np.pi * f / fs) / np.tan(np.pi * ACC_FILTER_CORNER * f_c / fs)
        expected = 1.0 / (1.0 + ratio ** (2 * ACC_FILTER_ORDER))
        assert gain == pytest.approx(expected, rel=1e-3, abs=1e-6)
    assert 1.0 / (1.0 + (1 / ACC_FILTER_CORNER) ** 16) >= 0.948  # the documented gain at f_c (analog limit)


def test_filter_edges() -> None:
    # Oracle: the same signal embedded in a longer record (zeros before: the bridge at rest; the signal
    # continued after), filtered, then cut back. The start is exact (zero extension); only the last
    # edge_s seconds may differ, and the sweep leaves them out of the peak search.
    from simulator.sweep import edge_s, lowpass

    fs, corner = 1000.0, 50.0
    t = np.arange(3000) / fs
    x = np.sin(2 * np.pi * 20 * t) + 3.0 * np.sin(2 * np.pi * 300 * t + 0.7)  # starts abruptly at t = 0
    n = 1237
    y = lowpass(x[:n], fs, corner, 8)
    ref = lowpass(np.concatenate([np.zeros(2000), x]), fs, corner, 8)[2000:2000 + n]
    keep = n - int(np.ceil(edge_s(corner) * fs))
    np.testing.assert_allclose(y[:keep], ref[:keep], atol=1e-3)
    assert np.max(np.abs(y[:keep])) == pytest.approx(np.max(np.abs(ref[:n])), abs=0.01)


def test_hslm_names() -> None:
    from simulator.commands.sweep import parse_hslm

    assert parse_hslm("all") == tuple(f"A{i}" for i in range(1, 11))
    assert parse_hslm("a1, HSLM-A4,A10") == ("A1", "A4", "A10")
    for bad, reason in (("A11", "not one of"), ("A1,A1", "twice"), ("", "not one of")):
        with pytest.raises(CommandError, match=reason):
            parse_hslm(bad)


def test_envelope_takes_the_largest_train_per_speed() -> None:
    from simulator.commands.sweep import envelope_table

    a = _result()
    b = SweepResult(a.speeds_kmh, (SpeedPeaks({"mid1": 5.0e-3, "mid2": 1.0e-3}, {"a1": 0.5}),
                                   SpeedPeaks({"mid1": 1.0e-3, "mid2": 1.0e-3}, {"a1": 5.0})),
                    SpeedPeaks({"mid1": 4.0e-3, "mid2": 1.0e-3}, {}), 5.0)
    env = envelope_table({"A1": a, "A2": b})
    # per speed: acc max(2.0, 0.5) = 2.0 (A1), max(4.0, 5.0) = 5.0 (A2)
    assert list(env["peak_acc_mps2"]) == [2.0, 5.0] and list(env["peak_acc_train"]) == ["A1", "A2"]
    assert list(env["acc_ok"]) == [True, False]
    # displacement: max(2.2, 5.0) mm (A2), max(3.5, 1.0) mm (A1)
    assert list(env["peak_disp_m"]) == [5.0e-3, 3.5e-3] and list(env["peak_disp_train"]) == ["A2", "A1"]
    # dynamic factors, each train with its own static reference: A1 1.1, 1.5; A2 5/4 = 1.25, 1/4 = 0.25
    assert list(env["dynamic_factor"]) == pytest.approx([1.25, 1.5])
    assert list(env["dynamic_factor_train"]) == ["A2", "A1"]
    assert list(env["df_A2"]) == pytest.approx([1.25, 0.25]) and list(env["acc_A1_mps2"]) == [2.0, 4.0]


def test_envelope_plot(tmp_path: Path) -> None:
    from simulator.commands.sweep import envelope_table

    a = _result()
    out = plot_sweep(envelope_table({"A1": a, "A3": a}), tmp_path / "env.png", trains=("A1", "A3"))
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_static_filter_keeps_the_quasi_static_peak() -> None:
    # Oracle: the mid-span deflection influence line of a simply supported span, x(3L² − 4x²)/48EI,
    # swept at speed v; filtering at f_c = r·v/L must leave its peak (the static deflection) intact.
    from simulator.sweep import STATIC_FILTER_ORDER, lowpass

    span = 25.0

    def influence(x: np.ndarray) -> np.ndarray:
        xs = np.where(x <= span / 2, x, span - x)
        return np.where((x >= 0) & (x <= span), xs * (3 * span**2 - 4 * xs**2) / 48, 0.0)

    for ratio, tol in ((5.0, 5e-4), (10.0, 5e-5)):
        f_c = ratio / span  # v = 1 m/s
        fs = 100 * f_c
        t = np.arange(0.0, span + 12 / f_c, 1 / fs)
        w = influence(t)
        assert np.max(lowpass(w, fs, f_c, STATIC_FILTER_ORDER)) == pytest.approx(np.max(w), rel=tol)


def test_static_speed_warning(tmp_path: Path) -> None:
    from simulator.sweep import _check_static_speed

    path = tmp_path / "s.toml"
    path.write_text(SCENARIO, encoding="utf-8")
    sc = load_scenario(path)  # shortest span 20 m
    with pytest.warns(RuntimeWarning, match="static speed"):
        _check_static_speed(sc, 5.0, 1.0)  # v/L = 0.25 Hz > 1.0/5
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _check_static_speed(sc, 0.5, 1.0)  # v/L = 0.025 Hz


def test_table_reports_car_body_comfort() -> None:
    r = _result()
    peaks = (SpeedPeaks(r.peaks[0].displacement_m, r.peaks[0].acceleration_mps2, {"body": 0.8, "body2": 1.2}),
             SpeedPeaks(r.peaks[1].displacement_m, r.peaks[1].acceleration_mps2, {"body": 2.4, "body2": 0.1}))
    table = sweep_table(SweepResult(r.speeds_kmh, peaks, r.static, 5.0))
    assert list(table["peak_body_acc_mps2"]) == [1.2, 2.4]
    assert list(table["peak_body_acc_sensor"]) == ["body2", "body"]
    assert list(table["comfort"]) == ["good", "not acceptable"]  # EN 1990 Table A2.9: ≤ 1.3 good, > 2.0
    assert "comfort" not in sweep_table(r)  # no car-body sensors, no comfort column


def test_summary_survives_missing_static_response() -> None:
    from simulator.commands.sweep import _summary

    r = _result()
    zero = SweepResult(r.speeds_kmh, r.peaks, SpeedPeaks({"mid1": 0.0, "mid2": 0.0}, {}), 5.0)
    text = _summary(sweep_table(zero))
    assert "max deck acceleration 4 m/s² at 300 km/h (a1)" in text
    assert "dynamic factor" not in text.splitlines()[-1]


def test_comfort_reads_every_car_body_and_seat_floor_but_not_the_passenger() -> None:
    # EN 1990 A2.4.4.3 rates the car-body acceleration b_v: a body's bounce (a rake's bodyK too) and the
    # floor under a seat are on the body; the passenger on the seat's spring is not. Oracle: the peak |a|
    # of each record, written by hand.
    from types import SimpleNamespace

    from shm.bundle import Bundle
    from shm.meta import BridgeInfo
    from shm.record import Record
    from simulator.sweep import car_body_dof, peaks_of_bundle

    assert [car_body_dof(d) for d in ("body", "body3", "seat2_floor", "seat2", "body_pitch", "axle1", None)] == [
        True, True, True, False, False, False, False]
    peaks = {"b": 0.3, "rake2": 0.5, "floor": 0.9, "passenger": 1.7, "pitch": 4.0}
    dofs = {"b": "body", "rake2": "body2", "floor": "seat1_floor", "passenger": "seat1", "pitch": "body_pitch"}
    recs = {n: Record(stream=n, quantity="acceleration", unit="m/s^2", fs_hz=100.0, t0_ns=0,
                      samples=np.array([0.0, -v, 0.5 * v])) for n, v in peaks.items()}
    bundle = Bundle(records=recs, odometry=None, axle_events=(), bridge=BridgeInfo(bridge_id="B", spans_m=(20.0,)),
                    train=None)
    scenario = SimpleNamespace(sensors=[SimpleNamespace(name=n, on="vehicle", quantity="acceleration", dof=d)
                                        for n, d in dofs.items()])
    got = peaks_of_bundle(bundle, scenario)  # type: ignore[arg-type]
    assert got.body_acceleration_mps2 == {"b": 0.3, "rake2": 0.5, "floor": 0.9}
