"""Synthetic bundles for tests, benchmarks and examples: sine waves on a made-up bridge and train.

The signals are closed-form (``amplitude * sin(2π f t)``), so a reader's output can be checked
against the formula rather than against the writer. :func:`sine_bundle` is the measurements alone;
:func:`sine_pass` and :func:`sine_passes` add a made-up truth beside them, as the simulator does, so
a recording written from them has a truth channel.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from shm.bundle import Bundle, BundleWithTruth
from shm.meta import AxleEvent, BridgeInfo, Odometry, SensorInfo, TrainInfo, Truth, VehicleInfo
from shm.record import Record
from shm.timebase import NS_PER_S, sample_times_ns

__all__ = ["sine", "sine_bundle", "sine_pass", "sine_passes"]


def sine(t_s: np.ndarray, *, freq_hz: float, amplitude: float = 1.0) -> np.ndarray:
    """``amplitude * sin(2π freq_hz t)``."""
    return amplitude * np.sin(2 * np.pi * freq_hz * t_s)


def sine_bundle(*, n_bridge: int = 2, n_train: int = 1, fs_hz: float = 1000.0, duration_s: float = 2.0,
                t0_ns: int = 0, bridge_id: str = "B1", train_id: str = "T1", speed_mps: float = 20.0,
                odometry_fs_hz: float = 100.0) -> Bundle:
    """One synthetic pass: ``n_bridge`` bridge and ``n_train`` vehicle sensors sampling sines.

    The axle enters span 0 at a quarter and leaves at three quarters of the pass.

    Sensor ``k`` (in order, bridge first) carries a sine of ``1 + k`` Hz with amplitude ``1e-3 (k+1)``.
    """
    n = int(round(duration_s * fs_hz))
    bsens = tuple(SensorInfo(f"acc{k}", "bridge", "acceleration", "m/s^2", fs_hz, x_m=2.0 + k) for k in range(n_bridge))
    tsens = tuple(SensorInfo(f"body{k}", "vehicle", "acceleration", "m/s^2", fs_hz, vehicle=0, dof="body")
                  for k in range(n_train))
    t = (sample_times_ns(t0_ns, n, fs_hz) - t0_ns) / NS_PER_S
    records = {}
    for k, s in enumerate(bsens + tsens):
        records[s.name] = Record(s.name, s.quantity, s.unit, fs_hz, t0_ns,
                                 sine(t, freq_hz=1.0 + k, amplitude=1e-3 * (k + 1)))
    bridge = BridgeInfo(bridge_id, (20.0,), chainage_m=1000.0, sensors=bsens,
                        properties={"E_pa": 3.0e10, "I_m4": 2.9, "mass_per_m_kg": 2303.0, "damping_ratio": 0.02})
    train = TrainInfo(train_id, (VehicleInfo(0, "sprung_mass", (0.0,), {"mass_kg": 5750.0}, True),),
                      sensors=tsens, name="synthetic")
    m = int(round(duration_s * odometry_fs_hz))
    to = sample_times_ns(t0_ns, m, odometry_fs_hz)
    odo = Odometry(train_id, to, 990.0 + speed_mps * (to - t0_ns) / NS_PER_S, np.full(m, speed_mps))
    events = (AxleEvent(bridge_id, t0_ns + int(0.25 * duration_s * NS_PER_S), 0, 0, "enter", train_id),
              AxleEvent(bridge_id, t0_ns + int(0.75 * duration_s * NS_PER_S), 0, 0, "leave", train_id))
    return Bundle(records, odo, events, bridge, train)


def sine_pass(*, pass_index: int = 0, speed_mps: float = 20.0, **kwargs: Any) -> BundleWithTruth:
    """:func:`sine_bundle` (same keywords) with a truth of run ``"run1"``, seed 7, no damage, its
    ``pass_index`` and ``speed_mps``."""
    bundle = sine_bundle(speed_mps=speed_mps, **kwargs)
    return BundleWithTruth(bundle, Truth("run1", 7, {"name": "synthetic"}, (), pass_index, {"speed_mps": speed_mps}))


def sine_passes(count: int, *, gap_s: float = 5.0, duration_s: float = 2.0, **kwargs: Any) -> list[BundleWithTruth]:
    """``count`` synthetic passes (:func:`sine_pass`), pass ``k`` starting ``gap_s`` after pass ``k-1`` ends."""
    out = []
    t0 = 0
    for k in range(count):
        out.append(sine_pass(t0_ns=t0, pass_index=k, duration_s=duration_s, **kwargs))
        t0 += int(round((duration_s + gap_s) * NS_PER_S))
    return out
