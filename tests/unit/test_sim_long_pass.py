"""Long passes in bounded memory (:mod:`simulator.streaming`): a pass marched and resampled in blocks is the
pass computed in one block; its peak memory does not grow with the simulated time; a pass whose output cannot
fit is refused before any step, naming ``solver.t_end_s``; a long pass shows its progress.

Oracles: the one-block pass (one solve of every step, one resampling of the whole history: the former
implementation), bit for bit; a law (peak memory independent of the duration, beyond the sensor-rate records);
the configuration contract (``ConfigError(file, key, reason)``).
"""

from __future__ import annotations

import dataclasses
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

import simulator.streaming as streaming
from shm.config import ConfigError
from simulator.run import simulate_pass
from simulator.scenario import Scenario, load_scenario

ROOT = Path(__file__).resolve().parents[2]

GROWTH_BYTES = 4 * 2**20
"""Allowed growth of the peak traced memory from a 20 s to an 80 s pass (blocks of 4096 steps): the sensor-rate
records (2 × 200 Hz × 60 s × 8 B × a few copies ≈ 1 MB) and slack; the former whole-history arrays grew by
~100 MB (60 s × 3000 steps/s × ~600 B)."""


def _long(t_end_s: float) -> Scenario:
    """The memory benchmark's case (benchmarks/bench_memory.py): a slow sprung mass over a 60-element span."""
    s = load_scenario(ROOT / "configs" / "scenarios" / "sprung_mass_mc.toml")
    bridge = dataclasses.replace(s.bridge, elements_per_span=60, modes=None)
    sensors = tuple(dataclasses.replace(x, fs_hz=200.0) for x in s.sensors)
    return dataclasses.replace(s, bridge=bridge, sensors=sensors,
                               motion=dataclasses.replace(s.motion, speed_mps=0.5),
                               passes=dataclasses.replace(s.passes, speed_spread_mps=0.0),
                               solver=dataclasses.replace(s.solver, t_end_s=t_end_s))


def _skewed_iso() -> Scenario:
    """Four wheels on ISO class A track, HHT-α, every sensor error on (gain, offset, drift, vehicle clock skew)."""
    s = load_scenario(ROOT / "configs" / "scenarios" / "two_axle_pair_iso_a.toml")
    err = dataclasses.replace(s.measurement.sensors, gain_sigma=0.02, clock_skew_ppm=300.0,
                              offset={s.sensors[0].name: 0.01}, drift_per_s={s.sensors[-1].name: 1e-4})
    return dataclasses.replace(s, measurement=dataclasses.replace(s.measurement, sensors=err),
                               solver=dataclasses.replace(s.solver, method="hht"))


@pytest.mark.parametrize("make", [_skewed_iso, lambda: _long(12.0)], ids=["iso_skew_hht", "sprung_mass_fe"])
def test_a_pass_in_blocks_is_the_pass_in_one_block(make, monkeypatch: pytest.MonkeyPatch) -> None:  # type: ignore[no-untyped-def]
    s = make()
    one = simulate_pass(s, pass_index=1, t_start_ns=10**18)  # one block: these passes are under 2^16 steps
    monkeypatch.setattr(streaming, "MAX_BLOCK_STEPS", 997)
    monkeypatch.setattr(streaming, "MIN_BLOCK_STEPS", 1)
    blocks = simulate_pass(s, pass_index=1, t_start_ns=10**18)
    assert set(blocks.records) == set(one.records)
    for name, r in one.records.items():
        np.testing.assert_array_equal(blocks.records[name].samples, r.samples, err_msg=name)
        assert blocks.records[name].t0_ns == r.t0_ns
    assert blocks.odometry is not None and one.odometry is not None
    for f in ("t_ns", "position_m", "speed_mps"):
        np.testing.assert_array_equal(getattr(blocks.odometry, f), getattr(one.odometry, f))
    assert blocks.axle_events == one.axle_events


def _peak_bytes(s: Scenario) -> int:
    tracemalloc.start()
    try:
        simulate_pass(s)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_peak_memory_does_not_grow_with_the_simulated_time(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(streaming, "MAX_BLOCK_STEPS", 4096)  # both passes are many blocks long
    simulate_pass(_long(1.0))  # warm caches (kernel, operators) outside the measurement
    short, long = _peak_bytes(_long(20.0)), _peak_bytes(_long(80.0))
    assert long - short < GROWTH_BYTES, (short, long)


def test_an_output_that_cannot_fit_is_refused_before_any_step(monkeypatch: pytest.MonkeyPatch) -> None:
    s = _long(50_000.0)  # 2 sensors × 200 Hz: ~1 GB of output; budget lowered to 0.5 GiB
    monkeypatch.setattr(streaming, "OUTPUT_BUDGET_BYTES", 2**29)
    monkeypatch.setattr("simulator.run.prepare", lambda *a, **k: pytest.fail("time stepping started"))
    with pytest.raises(ConfigError) as e:
        simulate_pass(s)
    assert e.value.key == "solver.t_end_s"
    assert "50000 s" in str(e.value) and "GiB" in str(e.value)


def test_the_budget_counts_records_odometry_and_skewed_channels() -> None:
    s = _long(100.0)
    base = streaming.output_bytes(s, t_end_s=100.0, dt_s=1e-3)
    n = 100 * 200 + 1
    assert base == 8 * (5 * 2 * n + 8 * n)
    err = dataclasses.replace(s.measurement.sensors, clock_skew_ppm=100.0)
    skewed = dataclasses.replace(s, measurement=dataclasses.replace(s.measurement, sensors=err))
    assert streaming.output_bytes(skewed, t_end_s=100.0, dt_s=1e-3) == base + 8 * 8 * (100_000 + 1)


def test_a_long_pass_shows_its_simulated_time(capsys: pytest.CaptureFixture[str]) -> None:
    simulate_pass(_long(streaming.LONG_PASS_S + 1.0), progress=True)
    assert "simulated s" in capsys.readouterr().err
    simulate_pass(_long(5.0), progress=True)
    simulate_pass(_long(streaming.LONG_PASS_S + 1.0), progress=False)
    assert "simulated s" not in capsys.readouterr().err


def test_block_size_follows_the_train() -> None:
    assert streaming.block_steps(n_axles=1, n_contacts=1, n_outputs=6) == streaming.MAX_BLOCK_STEPS
    hslm = streaming.block_steps(n_axles=50, n_contacts=0, n_outputs=60)
    assert streaming.MIN_BLOCK_STEPS <= hslm < streaming.MAX_BLOCK_STEPS
    assert hslm * 8 * 2 * 24 * 50 <= streaming.BLOCK_BYTES
