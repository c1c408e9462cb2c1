"""The ``[measurement]`` table of a scenario: how the measured stream differs from the simulated reality.

Every error is off by default (an omitted table or key changes nothing), so a scenario without
``[measurement]`` gives the same stream as before these keys existed. The models are defined in
:mod:`simulator.measurement`; docs/configs.md lists every key and docs/simulator.md the definitions.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import NoReturn

from shm.config import param

MAX_RELATIVE_ERROR = 10.0
"""Upper bound of the relative TrainInfo errors (a register off by a factor of 11)."""
MAX_OFFSET = 1e6
"""Sensor offsets and drifts per second, in the sensor's unit."""

__all__ = [
    "LoadWeighingConfig",
    "MeasurementConfig",
    "OdometryErrorConfig",
    "SensorErrorConfig",
    "TrainInfoErrorConfig",
]

Err = Callable[[str, str], NoReturn]
"""The checker :func:`shm.config.bind` hands to ``_validate``: reports a bad key and raises."""


@dataclass(frozen=True)
class OdometryErrorConfig:
    """Odometry (GNSS fixes + tachometer dead reckoning) and axle-counter errors."""

    gnss_sigma_m: float = param(0.0, ge=0.0, le=1e4,
                                doc="standard deviation of each GNSS position fix, m (drawn per fix)")
    gnss_rate_hz: float | None = param(None, gt=0.0, doc="GNSS fix rate, Hz; omit: one fix at the start of "
                                                         "each pass, dead reckoning after it")
    scale_error: float = param(0.0, gt=-1.0, lt=1.0, doc="tachometer scale error (wheel radius off by this "
                                                          "fraction): distance and speed × (1 + scale_error)")
    drift_mps: float = param(0.0, ge=-100.0, le=100.0,
                             doc="tachometer drift: position error growing at this rate since the last fix, m/s")
    axle_event_jitter_s: float = param(0.0, ge=0.0, le=10.0, doc="standard deviation of each axle event's time, s")
    axle_event_miss_rate: float = param(0.0, ge=0.0, lt=1.0, doc="probability that an axle event is lost")
    axle_event_extra_rate: float = param(0.0, ge=0.0, le=10.0, doc="spurious axle events per true event (Poisson mean)")

    def _validate(self, err: Err) -> None:
        if self.gnss_rate_hz is not None and self.gnss_rate_hz > 1e3:
            err("gnss_rate_hz", f"must be <= 1000 Hz, got {self.gnss_rate_hz}")


@dataclass(frozen=True)
class TrainInfoErrorConfig:
    """Relative errors of the vehicle parameters the stream's ``TrainInfo`` carries (the register is off)."""

    mass_error: float = param(0.0, gt=-1.0, le=MAX_RELATIVE_ERROR,
                              doc="masses and inertias (kg, kg·m²) and moving-force axle loads "
                                  "reported × (1 + mass_error)")
    stiffness_error: float = param(0.0, gt=-1.0, le=MAX_RELATIVE_ERROR,
                                   doc="stiffnesses (N/m) reported × (1 + stiffness_error)")
    damping_error: float = param(0.0, gt=-1.0, le=MAX_RELATIVE_ERROR,
                                 doc="damping coefficients (N·s/m) reported × (1 + damping_error)")
    axle_spacing_error: float = param(0.0, gt=-1.0, le=MAX_RELATIVE_ERROR,
                                      doc="axle offsets and spacings (m) reported × "
                                          "(1 + axle_spacing_error)")


@dataclass(frozen=True)
class SensorErrorConfig:
    """Sensor imperfections beyond white noise."""

    gain_sigma: float = param(0.0, ge=0.0, lt=0.5, doc="relative standard deviation of each sensor's gain, "
                                                       "drawn once per sensor per run")
    offset: dict[str, float] = param(default_factory=dict, ge=-MAX_OFFSET, le=MAX_OFFSET,
                                     doc="constant offset per sensor name, in the "
                                         "sensor's unit")
    drift_per_s: dict[str, float] = param(default_factory=dict, ge=-MAX_OFFSET, le=MAX_OFFSET,
                                          doc="offset growth per sensor name since the "
                                              "run start, in the sensor's unit per s")
    clock_skew_ppm: float = param(0.0, gt=-1e4, lt=1e4, doc="vehicle clock rate relative to the bridge clock, ppm "
                                                            "(vehicle sensors and odometry are stamped by it)")


@dataclass(frozen=True)
class LoadWeighingConfig:
    """Load weighing of every vehicle at every pass (a ``measured_load_n`` in ``TrainInfo``)."""

    relative_sigma: float | None = param(None, ge=0.0, lt=0.5, doc="relative standard deviation of the "
                                                                   "measured load; omit: no load weighing")


@dataclass(frozen=True)
class MeasurementConfig:
    """What the measured stream gets wrong (all off by default)."""

    odometry: OdometryErrorConfig = param(default_factory=OdometryErrorConfig, doc="odometry and axle events")
    train_info: TrainInfoErrorConfig = param(default_factory=TrainInfoErrorConfig,
                                             doc="relative errors of TrainInfo")
    sensors: SensorErrorConfig = param(default_factory=SensorErrorConfig, doc="gain, offset, drift, clock skew")
    load: LoadWeighingConfig = param(default_factory=LoadWeighingConfig, doc="per-pass load weighing")
