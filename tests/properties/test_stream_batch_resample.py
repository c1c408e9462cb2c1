"""Streaming resampler == batch resampler (hypothesis): :class:`simulator.sensors.StreamResampler` fed the
integration-rate signal in blocks of any sizes gives, once stitched, :func:`simulator.sensors.resample` of the
whole signal.

Oracle: the batch :func:`~simulator.sensors.resample` (``scipy.signal.resample_poly``); equality is bit for bit,
since the stream sums the same products in the same order.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from simulator.sensors import StreamResampler, resample

RATES_HZ = [(3000.0, 200.0), (1000.0, 100.0), (1000.0, 1000.0), (7000.0, 2000.0), (5000.0, 3000.0),
            (2000.0, 2000.0 / 3.0), (1000.0, 999.0)]


def _stream(x: np.ndarray, cuts: list[int], fs_in_hz: float, fs_out_hz: float) -> np.ndarray:
    r = StreamResampler(fs_in_hz=fs_in_hz, fs_out_hz=fs_out_hz)
    state = r.start()
    blocks = []
    for piece in np.split(x, sorted(cuts)):
        y, state = r.step(piece, state)
        blocks.append(y)
    return r.end(state).stitch(blocks)


@settings(max_examples=60, deadline=None)
@given(rates=st.sampled_from(RATES_HZ), n=st.integers(0, 6000), seed=st.integers(0, 2**32 - 1),
       n_cuts=st.integers(0, 8), offset=st.floats(-1e3, 1e3), trend=st.floats(-10.0, 10.0))
def test_blocks_of_any_size_give_the_batch_output(rates: tuple[float, float], n: int, seed: int, n_cuts: int,
                                                  offset: float, trend: float) -> None:
    rng = np.random.default_rng(seed)
    x = offset + trend * np.linspace(0.0, 1.0, n) + rng.standard_normal(n)
    cuts = [int(c) for c in rng.integers(0, n + 1, size=n_cuts)]
    with np.errstate(invalid="ignore", divide="ignore"):  # n = 1: the line through one sample is NaN in both
        batch = resample(x, fs_in_hz=rates[0], fs_out_hz=rates[1])
        streamed = _stream(x, cuts, *rates)
    np.testing.assert_array_equal(streamed, batch)


def test_memory_is_bounded_by_the_filter_not_the_signal() -> None:
    r = StreamResampler(fs_in_hz=3000.0, fs_out_hz=200.0)
    state = r.start()
    for k in range(50):
        _, state = r.step(np.full(4096, float(k)), state)
    assert state.buf.size + state.head.size < 2000  # 301-tap filter at 15:1
    assert state.n_in == 50 * 4096


def test_outputs_come_as_soon_as_their_inputs_have_arrived() -> None:
    r = StreamResampler(fs_in_hz=1000.0, fs_out_hz=100.0)
    state = r.start()
    y, state = r.step(np.ones(10_000), state)
    end = r.end(state)
    assert end.head.size + y.size + end.tail.size == 1000
    assert end.tail.size <= 11 and end.head.size <= 11  # 201 taps at 10:1 reach 10 outputs either side
