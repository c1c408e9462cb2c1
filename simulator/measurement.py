"""Measurement errors: how the stream a monitoring system receives differs from the simulated reality.

Pure functions with an injected :class:`numpy.random.Generator`; :func:`measurement_rng` seeds it from the
scenario seed, the error model and (for per-pass draws) the pass index, so reruns are identical and turning
one model on does not change the draws of another (nor of the operational values or the sensor noise).
Configuration: :mod:`simulator.measurement_config` (``[measurement]``); all models are off by default.

Definitions
-----------
Odometry (per pass; ``t`` the time since the pass start, ``x``, ``v`` the true first-axle position and speed):
    GNSS fixes arrive at the first odometry sample of every fix period ``1/gnss_rate_hz`` (one fix at the pass
    start when the rate is omitted). A fix resets the position to the truth plus ``gnss_sigma_m · z_k`` (one
    standard normal per fix); between fixes the tachometer dead-reckons with a scale error ``ε`` and a drift
    ``d``. The error of sample ``i`` whose last fix is sample ``f`` is
    ``e_i = σ z_k + ε (x_i − x_f) + d (t_i − t_f)``; the measured speed is the tachometer's,
    ``(1 + ε) v + d``. ``ε`` (the wheel radius) and ``d`` are properties of the vehicle: fixed per run.
Axle events (per pass, per event):
    each true event's time gets ``axle_event_jitter_s · z``; each is lost with probability
    ``axle_event_miss_rate``; ``Poisson(axle_event_extra_rate · n_events)`` spurious events are added at
    uniform times between the first and last true event, with uniform axle, span and kind.
TrainInfo (deterministic): masses, inertias and moving-force loads × ``(1 + mass_error)``, stiffnesses ×
    ``(1 + stiffness_error)``, damping × ``(1 + damping_error)``, axle offsets and spacings ×
    ``(1 + axle_spacing_error)``.
Load weighing (per pass, per vehicle): ``measured_load_n = W (1 + relative_sigma · z)`` with ``W`` the
    vehicle's true static weight in that pass (its mass factor included).
Sensors: gain ``g_i = 1 + gain_sigma · z_i`` drawn once per sensor per run (scenario order); a measured
    sample is ``g_i y + offset_i + drift_i · (t − t_run) + n`` with ``y`` the clean signal, ``n`` the white
    noise of ``snr_db``/``noise_std`` and ``t_run`` the start of the run's first pass.
Clock skew: the vehicle clock agrees with the bridge clock at the run start and runs fast by
    ``clock_skew_ppm``: it reads ``τ(t) = t_run + (t − t_run)(1 + s)`` with ``s = ppm · 1e-6``. Vehicle
    samples and odometry are taken at the vehicle's nominal rate and stamped in vehicle time; bridge sensors and
    axle events are stamped by the bridge clock (the reference).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from shm.meta import AxleEvent, VehicleInfo
from shm.timebase import NS_PER_S
from simulator.measurement_config import TrainInfoErrorConfig

__all__ = [
    "ErrorModel",
    "measured_loads_n",
    "measured_odometry",
    "measurement_rng",
    "perturb_axle_events",
    "reported_vehicle",
    "sensor_gains",
    "vehicle_clock_ns",
    "vehicle_true_time_s",
]

ErrorModel = Literal["odometry", "axle_events", "load", "sensor_gain"]
_STREAM = {"odometry": 1, "axle_events": 2, "load": 3, "sensor_gain": 4}
_MEASUREMENT_TAG = 0x6D656173
"""First spawn-key word of every measurement generator ("meas"): keeps them apart from the other seeded
draws (``default_rng(seed + k)``, ``default_rng([seed, k, i])``), whose seed sequences have no spawn key."""


def measurement_rng(seed: int, model: ErrorModel, *keys: int) -> np.random.Generator:
    """The generator of error model ``model`` for ``keys`` (e.g. the pass index): independent streams per
    model and key, all derived from the scenario seed ``seed``."""
    if model not in _STREAM:
        raise ValueError(f"model={model!r} must be one of {', '.join(_STREAM)}")
    ss = np.random.SeedSequence(seed, spawn_key=(_MEASUREMENT_TAG, _STREAM[model], *keys))
    return np.random.default_rng(ss)


def measured_odometry(t_s: NDArray[np.float64], x_m: NDArray[np.float64], v_mps: NDArray[np.float64], /, *,
                      rng: np.random.Generator, gnss_sigma_m: float = 0.0, gnss_rate_hz: float | None = None,
                      scale_error: float = 0.0, drift_mps: float = 0.0
                      ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Measured position and speed of odometry samples (definition in the module docstring).

    Parameters
    ----------
    t_s
        Sample times since the pass start, shape ``(n,)``, s, increasing.
    x_m, v_mps
        True position (m) and speed (m/s) at ``t_s``, shape ``(n,)``.
    rng
        Per-pass generator (one standard normal per GNSS fix).
    gnss_sigma_m, gnss_rate_hz, scale_error, drift_mps
        See :class:`simulator.measurement_config.OdometryErrorConfig`.

    Returns
    -------
    position_m, speed_mps
        Shape ``(n,)`` each.
    """
    t = np.asarray(t_s, float)
    x = np.asarray(x_m, float)
    if t.size == 0:
        return x.copy(), np.asarray(v_mps, float).copy()
    if gnss_rate_hz is None:
        period = np.zeros(t.size, dtype=np.int64)
    else:
        period = np.floor((t - t[0]) * gnss_rate_hz + 1e-9).astype(np.int64)
    new_fix = np.concatenate([[True], period[1:] != period[:-1]])
    fix_index = np.maximum.accumulate(np.where(new_fix, np.arange(t.size), 0))
    z = rng.standard_normal(int(new_fix.sum()))
    fix_noise = z[np.cumsum(new_fix) - 1]
    err = gnss_sigma_m * fix_noise + scale_error * (x - x[fix_index]) + drift_mps * (t - t[fix_index])
    return x + err, (1.0 + scale_error) * np.asarray(v_mps, float) + drift_mps


def perturb_axle_events(events: tuple[AxleEvent, ...], /, *, rng: np.random.Generator, jitter_s: float = 0.0,
                        miss_rate: float = 0.0, extra_rate: float = 0.0, n_axles: int, n_spans: int
                        ) -> tuple[AxleEvent, ...]:
    """Axle events as a counter reports them: jittered, some lost, some spurious (module docstring).

    Returns
    -------
    tuple of AxleEvent
        Sorted by time; the input itself when all three rates are 0 (no draws).
    """
    if not 0.0 <= miss_rate < 1.0:
        raise ValueError(f"miss_rate={miss_rate} must lie in [0, 1)")
    if jitter_s < 0 or extra_rate < 0:
        raise ValueError(f"jitter_s={jitter_s} and extra_rate={extra_rate} must be >= 0")
    if not events or (jitter_s == 0.0 and miss_rate == 0.0 and extra_rate == 0.0):
        return events
    n = len(events)
    # fixed draw order: enabling one error never changes the draws of another
    z = rng.standard_normal(n)
    lost = rng.random(n) < miss_rate
    n_extra = int(rng.poisson(extra_rate * n))
    t_true = np.array([e.t_ns for e in events], dtype=np.int64)
    t_extra = rng.uniform(float(t_true.min()), float(t_true.max()), n_extra)
    axles = rng.integers(0, max(n_axles, 1), n_extra)
    spans = rng.integers(0, max(n_spans, 1), n_extra)
    kinds = rng.integers(0, 2, n_extra)
    out = [replace(e, t_ns=max(0, e.t_ns + int(round(jitter_s * float(z[i]) * NS_PER_S))))
           for i, e in enumerate(events) if not lost[i]]
    proto = events[0]
    out += [AxleEvent(bridge_id=proto.bridge_id, t_ns=int(round(t_extra[j])), axle=int(axles[j]),
                      span=int(spans[j]), kind="leave" if kinds[j] else "enter", train_id=proto.train_id)
            for j in range(n_extra)]
    return tuple(sorted(out, key=lambda e: (e.t_ns, e.axle, e.span, e.kind == "enter")))


_SPACINGS = ("axle_spacing_m", "bogie_spacing_m", "wheelbase_m")


def _factor(name: str, cfg: TrainInfoErrorConfig) -> float:
    if name.endswith(("_kg", "_kgm2")) or name == "axle_load_n":
        return 1.0 + cfg.mass_error
    if name.endswith("_ns_per_m"):
        return 1.0 + cfg.damping_error
    if name.endswith("_n_per_m"):
        return 1.0 + cfg.stiffness_error
    if name in _SPACINGS:
        return 1.0 + cfg.axle_spacing_error
    return 1.0


def reported_vehicle(info: VehicleInfo, cfg: TrainInfoErrorConfig, /) -> VehicleInfo:
    """``info`` as the asset register reports it: parameters and axle offsets off by ``cfg``'s relative errors.

    Parameter names select the error by their unit suffix (``_kg``/``_kgm2``/``axle_load_n``: mass,
    ``_n_per_m``: stiffness, ``_ns_per_m``: damping; ``axle_spacing_m``, ``bogie_spacing_m``,
    ``wheelbase_m``: spacing); other parameters are reported as they are.
    """
    if cfg == TrainInfoErrorConfig():
        return info
    params = {k: v * _factor(k, cfg) for k, v in info.parameters.items()}
    offs = tuple(o * (1.0 + cfg.axle_spacing_error) for o in info.axle_offsets_m)
    return replace(info, parameters=params, axle_offsets_m=offs)


def measured_loads_n(true_loads_n: NDArray[np.float64], /, *, rng: np.random.Generator,
                     relative_sigma: float) -> NDArray[np.float64]:
    """Weighed loads ``W (1 + relative_sigma · z)``, one standard normal per vehicle, shape of ``true_loads_n``, N."""
    w = np.asarray(true_loads_n, float)
    return w * (1.0 + relative_sigma * rng.standard_normal(w.shape))


def sensor_gains(n: int, /, *, rng: np.random.Generator, gain_sigma: float) -> NDArray[np.float64]:
    """Gains ``1 + gain_sigma · z_i`` of ``n`` sensors (per run), shape ``(n,)``."""
    if gain_sigma == 0.0:
        return np.ones(n)
    return 1.0 + gain_sigma * rng.standard_normal(n)


def vehicle_clock_ns(t_ns: int, /, *, ref_ns: int, skew_ppm: float) -> int:
    """The vehicle clock's reading at bridge (true) time ``t_ns``: ``ref + (t − ref)(1 + ppm · 1e-6)``, ns."""
    return int(t_ns) + int(round((int(t_ns) - int(ref_ns)) * skew_ppm * 1e-6))


def vehicle_true_time_s(tau_s: NDArray[np.float64], /, *, skew_ppm: float) -> NDArray[np.float64]:
    """True time since the pass start of vehicle-clock times ``tau_s`` since the pass start: ``τ / (1 + s)``, s.

    (Both clocks' pass-start readings map onto each other by :func:`vehicle_clock_ns`, so only the rate
    matters within a pass.)
    """
    return np.asarray(tau_s, float) / (1.0 + skew_ppm * 1e-6)

