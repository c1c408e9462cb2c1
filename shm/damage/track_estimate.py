"""The rail profile under the wheels, estimated from axle accelerometers of healthy passes.

A wheel in contact with the rail at speed ``v`` has the vertical acceleration ``v²·(z''(x) + w''(x))`` to
first order, with ``z`` the track irregularity and ``w`` the bridge deflection under the wheel, both as
functions of position ``x`` (Yang, Lin & Yau 2004; the contact-point response of Bowe et al. 2015).
Dividing an axle acceleration by ``v²``, resampling it on a position grid and averaging over passes and
axles (the track is the same at every pass, the noise is not) gives the profile's curvature; integrated
twice and high-passed at ``wavelength_max_m`` (double integration amplifies the longest wavelengths of
the noise), it is the profile a digital twin of the bridge needs to reproduce the vehicle's response to
the track — the dominant part of a train-mounted record on rough track, and more than half of the
change a local stiffness loss causes in it (the dynamic wheel loads it creates load the softened zone).
The estimate carries the healthy bridge's deflection under the wheel too; a twin that adds its own
deflection counts it twice, an error of the order of the deflection's curvature over the profile's.

References
----------
.. [1] Y. B. Yang, C. W. Lin, J. D. Yau, "Extracting bridge frequencies from the dynamic response of a
   passing vehicle", J. Sound Vib. 272, 471-493 (2004).
.. [2] C. Bowe, P. Quirke, D. Cantero, E. J. OBrien, "Drive-by structural health monitoring of railway
   bridges using train mounted accelerometers", EVACES 2015.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shm.bundle import Bundle
from shm.damage._bundle import lowpass_in_wavelength, pass_windows, record_on_grid, sensor_info
from shm.dsp.filters import butter_sos, filtfilt

__all__ = ["AxleCurvature", "axle_curvature", "profile_from_curvature"]


@dataclass(frozen=True)
class AxleCurvature:
    """``a(x)/v²`` of one pass's axle accelerometers on a common grid of the axle's position.

    Parameters
    ----------
    sensors
        Axle sensor names (one row each).
    position_m
        Grid from the bridge start, m, shape ``(n,)``.
    curvature_1_m
        Acceleration over the squared speed, 1/m, shape ``(n_sensors, n)``.
    """

    sensors: tuple[str, ...]
    position_m: NDArray[np.float64]
    curvature_1_m: NDArray[np.float64]


def axle_curvature(bundle: Bundle, *, sensors: Sequence[str], x_start_m: float, x_end_m: float,
                   dx_m: float = 0.125) -> AxleCurvature:
    """``a(x)/v²`` of axle accelerometers of one pass on the grid ``[x_start_m, x_end_m]`` (step ``dx_m``).

    Each record is low-passed (zero phase) at ``v/(2·dx_m)`` before resampling; positions the record does not
    cover are NaN (ignored when averaging in :func:`profile_from_curvature`).
    """
    if not (dx_m > 0 and math.isfinite(dx_m)) or not x_end_m > x_start_m:
        raise ValueError(f"need dx_m > 0 and x_end_m > x_start_m, got {dx_m}, [{x_start_m}, {x_end_m}]")
    grid = np.asarray(x_start_m + dx_m * np.arange(int(math.floor((x_end_m - x_start_m) / dx_m)) + 1), dtype=np.float64)
    rows = []
    for name in sensors:
        info = sensor_info(bundle, name)
        if info.on != "vehicle" or info.quantity != "acceleration" or not (info.dof or "").startswith("axle"):
            raise ValueError(f"sensor {name!r} is not an axle accelerometer")
        rec = bundle.record(name)
        win = pass_windows(bundle, info)
        x, t_ns, pos = lowpass_in_wavelength(rec, win, wavelength_min_m=2 * dx_m)
        row = record_on_grid(x, t_ns, win, grid) / win.speed_mps**2
        row[(grid < pos.min()) | (grid > pos.max())] = np.nan
        rows.append(row)
    return AxleCurvature(tuple(sensors), grid, np.stack(rows))


def profile_from_curvature(curvatures: Sequence[AxleCurvature], *, wavelength_max_m: float = 40.0
                           ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The profile ``(x_m, z_m)`` from the mean curvature of several passes and axles.

    The mean over every finite value at each position is integrated twice (trapezoidal) over the longest
    stretch where some pass covers the grid and high-passed at ``1/wavelength_max_m`` cycles/m (zero-phase
    Butterworth, order 2).

    Raises
    ------
    ValueError
        If the passes have different grids or fewer than 16 covered positions.
    """
    if not curvatures:
        raise ValueError("need at least one pass")
    grid = curvatures[0].position_m
    for c in curvatures[1:]:
        if c.position_m.shape != grid.shape or not np.allclose(c.position_m, grid):
            raise ValueError("the passes' axle curvatures lie on different grids")
    stack = np.concatenate([c.curvature_1_m for c in curvatures])
    ok = np.isfinite(stack)
    count = ok.sum(axis=0)
    mean = np.where(count > 0, np.where(ok, stack, 0.0).sum(axis=0) / np.maximum(count, 1), np.nan)
    covered = np.flatnonzero(np.isfinite(mean))
    if covered.size < 16:
        raise ValueError(f"only {covered.size} positions covered by the axle records")
    i0, i1 = int(covered[0]), int(covered[-1]) + 1
    x = grid[i0:i1]
    k = np.interp(x, x[np.isfinite(mean[i0:i1])], mean[i0:i1][np.isfinite(mean[i0:i1])])
    dx = float(x[1] - x[0])
    slope = np.concatenate([[0.0], np.cumsum(0.5 * (k[1:] + k[:-1])) * dx])
    z = np.concatenate([[0.0], np.cumsum(0.5 * (slope[1:] + slope[:-1])) * dx])
    if x.shape[0] > 30 and wavelength_max_m > 4 * dx:
        z = filtfilt(z, sos=butter_sos(fs_hz=1.0 / dx, f_low_hz=1.0 / wavelength_max_m, order=2))
    return x, np.asarray(z, dtype=np.float64)
