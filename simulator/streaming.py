"""Long passes in bounded memory: how many steps a block holds, what a pass's output may cost, and the sensor
channels that turn blocks of integration-rate response into sensor-rate records.

A pass is marched in blocks (:func:`simulator.interaction.solve.march`); each block's bridge and vehicle
response is resampled to the sensors' rates on the fly (:class:`simulator.sensors.StreamResampler`), so only the
sensor-rate records (a few MB an hour per sensor) grow with the simulated time, never the integration-rate
history. What a pass's records, odometry and clock-skewed vehicle channels would take is checked before any step
(:func:`check_output_size`), naming ``solver.t_end_s``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from shm.config import ConfigError
from simulator.scenario import Scenario, scenario_source
from simulator.sensors import ResampleState, StreamResampler, resample

__all__ = ["BLOCK_BYTES", "LONG_PASS_S", "MAX_BLOCK_STEPS", "OUTPUT_BUDGET_BYTES", "Channel", "block_steps",
           "check_output_size", "output_bytes"]

MAX_BLOCK_STEPS = 2**16
"""Most integration steps marched in one block."""

MIN_BLOCK_STEPS = 256
"""Fewest steps of a block (below this the per-block set-up would dominate)."""

BLOCK_BYTES = 64 * 2**20
"""Budget of one block's per-step arrays (interpolation rows of every axle, track terms, outputs), bytes: a long
train (HSLM, 50 moving forces) gets shorter blocks than a sprung mass."""

OUTPUT_BUDGET_BYTES = 2 * 2**30
"""Most memory one pass's output may take (records, odometry and the integration-rate history of clock-skewed
vehicle channels, with their working copies), bytes."""

LONG_PASS_S = 30.0
"""Passes longer than this (simulated seconds) show their own progress within the pass."""

_RECORD_COPIES = 5
"""Copies of a record sample alive at once at the end of a pass: clean, noisy and measured arrays, the record,
and the encoded messages."""

_ODOMETRY_WORDS = 8
"""8-byte words per odometry sample at once: times (float and ns), true times, position, speed, copies."""

_SKEW_WORDS = 8
"""8-byte words per integration step of a clock-skewed vehicle channel: the history and its cubic spline."""


def block_steps(*, n_axles: int, n_contacts: int, n_outputs: int) -> int:
    """Steps per block so that a block's arrays stay near :data:`BLOCK_BYTES`.

    ``n_axles`` axles (contacts and moving forces alike carry 4 interpolation rows, up to 3 derivatives and
    3 track terms), ``n_contacts`` wheels in contact, ``n_outputs`` values output per step.
    """
    per_step = 8 * (2 * 24 * n_axles + 6 * n_contacts + 2 * n_outputs + 16)  # ×2: the block and its kernel copy
    return int(min(MAX_BLOCK_STEPS, max(MIN_BLOCK_STEPS, BLOCK_BYTES // per_step)))


def output_bytes(scenario: Scenario, *, t_end_s: float, dt_s: float) -> int:
    """Memory the output of a pass of ``t_end_s`` takes at its peak, bytes (see :data:`OUTPUT_BUDGET_BYTES`)."""
    rates = [s.fs_hz for s in scenario.sensors if s.quantity != "temperature"]
    n_rec = sum(math.floor(t_end_s * s.fs_hz + 1e-9) + 1 for s in scenario.sensors)
    n_odo = math.floor(t_end_s * (max(rates) if rates else 100.0) + 1e-9) + 1
    n_skew = sum(1 for s in scenario.sensors if s.on == "vehicle" and s.quantity != "temperature")
    n_skew = n_skew if scenario.measurement.sensors.clock_skew_ppm else 0
    nt = round(t_end_s / dt_s) + 1
    return 8 * (_RECORD_COPIES * n_rec + _ODOMETRY_WORDS * n_odo + _SKEW_WORDS * n_skew * nt)


def check_output_size(scenario: Scenario, *, t_end_s: float, dt_s: float, pass_index: int) -> None:
    """:class:`~shm.config.ConfigError` naming ``solver.t_end_s`` when a pass's output would exceed
    :data:`OUTPUT_BUDGET_BYTES`."""
    need = output_bytes(scenario, t_end_s=t_end_s, dt_s=dt_s)
    if need <= OUTPUT_BUDGET_BYTES:
        return
    given = "" if scenario.solver.t_end_s is not None else " (last axle off + solver.free_vibration_s)"
    rate = sum(s.fs_hz for s in scenario.sensors)
    skew = " and the integration-rate history of clock-skewed vehicle channels" if \
        scenario.measurement.sensors.clock_skew_ppm else ""
    raise ConfigError(scenario_source(scenario), "solver.t_end_s",
                      f"pass {pass_index}: {t_end_s:.6g} s{given} of output ({len(scenario.sensors)} sensors, "
                      f"{rate:.6g} samples/s in all, odometry{skew}) needs about {need / 2**30:.3g} GiB, more than "
                      f"the {OUTPUT_BUDGET_BYTES / 2**30:.3g} GiB a pass may hold; shorten solver.t_end_s, lower the "
                      "sensors' fs_hz or split the run into passes")


@dataclass
class Channel:
    """One sensor's record built block by block: :meth:`push` the integration-rate response, then :meth:`clean`.

    With ``keep_raw`` (a clock-skewed vehicle channel: the vehicle clock's grid is interpolated over the whole
    history) the blocks are kept and resampled at the end, as a one-shot pass does; otherwise each block is
    resampled on arrival and only the sensor-rate output is kept. The first block waits for the second: a pass of
    one block is resampled in one go (:func:`~simulator.sensors.resample`, the same bits, less overhead).
    """

    resampler: StreamResampler
    keep_raw: bool = False
    state: ResampleState = field(default_factory=ResampleState)
    blocks: list[NDArray[np.float64]] = field(default_factory=list)
    first: NDArray[np.float64] | None = None

    def push(self, raw: NDArray[np.float64]) -> None:
        """Append the next block of integration-rate samples."""
        if self.keep_raw:
            self.blocks.append(np.array(raw, dtype=float))
            return
        x = np.ascontiguousarray(raw, dtype=float)
        if self.first is None and self.state.n_in == 0:
            self.first = x.copy()
            return
        for b in ([self.first] if self.first is not None else []) + [x]:
            y, self.state = self.resampler.step(b, self.state)
            self.blocks.append(y)
        self.first = None

    def raw(self) -> NDArray[np.float64]:
        """The integration-rate history (``keep_raw`` only)."""
        if not self.keep_raw:
            raise ValueError("raw() needs keep_raw=True")
        return np.concatenate(self.blocks) if self.blocks else np.zeros(0)

    def clean(self) -> NDArray[np.float64]:
        """The resampled record (without ``keep_raw``): equal to resampling the whole history at once."""
        if self.keep_raw:
            raise ValueError("a keep_raw channel is resampled by its owner (see raw())")
        r = self.resampler
        if self.first is not None:
            return resample(self.first, fs_in_hz=r.fs_in_hz, fs_out_hz=r.fs_out_hz)
        return r.end(self.state).stitch(self.blocks)
