"""Bundle helpers shared by the method modules: sensor look-up, pass windows per sensor, nominal band."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from shm.bundle import Bundle
from shm.damage.frequencies import simply_supported_frequency_hz
from shm.damage.segmentation import PassWindows, from_axle_events, from_odometry, sensor_offset_m
from shm.meta import SensorInfo
from shm.record import Record

__all__ = ["lowpass_in_wavelength", "nominal_band_hz", "pass_windows", "record_on_grid", "sensor_info"]


def sensor_info(bundle: Bundle, name: str) -> SensorInfo:
    """The asset-register entry of sensor ``name`` (bridge or train)."""
    sensors = list(bundle.bridge.sensors) + (list(bundle.train.sensors) if bundle.train is not None else [])
    for s in sensors:
        if s.name == name:
            return s
    raise KeyError(f"no sensor {name!r} in the bundle's bridge or train; available: "
                   f"{', '.join(sorted(s.name for s in sensors))}")


def pass_windows(bundle: Bundle, sensor: SensorInfo, *, span: int | None = None, approach_s: float = 2.0,
                 leaving_s: float = 2.0) -> PassWindows:
    """Phase windows of ``bundle``'s pass as seen by ``sensor``.

    Train-mounted sensors use odometry and their own axle's offset. Bridge sensors use axle events when
    there are any, else odometry with the last axle ending the traverse.
    """
    if sensor.on == "vehicle":
        if bundle.odometry is None or bundle.train is None:
            raise ValueError(f"train-mounted sensor {sensor.name!r} needs odometry and train metadata")
        off = sensor_offset_m(bundle.train, sensor)
        return from_odometry(bundle.odometry, bridge=bundle.bridge, offset_m=off, span=span,
                             approach_s=approach_s, leaving_s=leaving_s)
    if bundle.axle_events:
        return from_axle_events(bundle.axle_events, bridge=bundle.bridge, span=span, approach_s=approach_s,
                                leaving_s=leaving_s)
    if bundle.odometry is None:
        raise ValueError(f"bridge sensor {sensor.name!r}: the bundle has neither axle events nor odometry")
    last = float(bundle.train.axle_offsets_m().max()) if bundle.train is not None else 0.0
    return from_odometry(bundle.odometry, bridge=bundle.bridge, offset_m=0.0, last_offset_m=last, span=span,
                         approach_s=approach_s, leaving_s=leaving_s)


def nominal_band_hz(bundle: Bundle, *, low: float = 0.6, high: float = 1.6) -> tuple[float, float]:
    """``[low, high]`` times the first nominal frequency of the (first) span from the bridge properties."""
    p = bundle.bridge.properties
    missing = [k for k in ("E_pa", "I_m4", "mass_per_m_kg") if k not in p]
    if missing:
        raise ValueError(f"bridge {bundle.bridge.bridge_id!r} lacks nominal properties {missing}: give the band")
    f1 = simply_supported_frequency_hz(span_m=bundle.bridge.spans_m[0], E_pa=p["E_pa"], I_m4=p["I_m4"],
                                       mass_per_m_kg=p["mass_per_m_kg"])
    return low * f1, high * f1


def record_on_grid(values: NDArray[np.float64], t_ns: NDArray[np.int64], windows: PassWindows,
                   grid_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """Resample ``values[..., n]`` sampled at ``t_ns`` onto reference-point positions ``grid_m`` (linear)."""
    x = windows.position_m(t_ns)
    order = np.argsort(x, kind="stable")
    xs = x[order]
    v = np.asarray(values)[..., order]
    if v.ndim == 1:
        return np.interp(grid_m, xs, v)
    return np.stack([np.interp(grid_m, xs, row) for row in v])


def lowpass_in_wavelength(record: Record, windows: PassWindows, *, wavelength_min_m: float
                          ) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.float64]]:
    """``record``'s samples low-passed (zero-phase Butterworth, order 4) at ``v / wavelength_min_m`` Hz (``v``
    the traverse speed; skipped when that is above 0.45 × the sampling rate), their times (ns) and the
    reference point's positions (m): a cut in wavelength keeps passes at different speeds comparable.

    Raises
    ------
    ValueError
        If the record is shorter than 32 samples or not finite.
    """
    from shm.dsp.filters import butter_sos, filtfilt

    x = np.asarray(record.samples, dtype=np.float64)
    if x.ndim != 1 or x.shape[0] < 32 or not np.all(np.isfinite(x)):
        raise ValueError(f"record {record.stream!r} is too short or not finite")
    f_cut = windows.speed_mps / wavelength_min_m
    if f_cut < 0.45 * record.fs_hz:
        x = filtfilt(x, sos=butter_sos(fs_hz=record.fs_hz, f_high_hz=f_cut, order=4))
    t_ns = record.t0_ns + np.round(np.arange(x.shape[0]) * 1e9 / record.fs_hz).astype(np.int64)
    return x, t_ns, windows.position_m(t_ns)


def check_record(record: Record, windows: PassWindows) -> None:
    """``ValueError`` if ``record`` does not cover the traverse of ``windows``."""
    if windows.traverse.start_ns < record.t0_ns or windows.traverse.end_ns > record.end_ns:
        raise ValueError(f"record {record.stream!r} does not cover the traverse window")
