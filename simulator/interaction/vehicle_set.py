"""All vehicles of a train stacked into one system, with their contacts sorted along the train."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from simulator.trains import PlacedVehicle

__all__ = ["VehicleSet", "stack_vehicles"]


@dataclass(frozen=True)
class VehicleSet:
    """Stacked vehicle matrices and contact layout.

    Attributes
    ----------
    M, C, K, gravity_n
        Block matrices over all vehicle DOFs (couplers add off-diagonal blocks).
    dof_start
        First global DOF of each vehicle.
    contact_dofs, contact_offsets_m, contact_axles
        Constrained contacts: global DOF, offset behind the train's first axle (m) and train axle index.
    force_loads_n, force_offsets_m, force_axles
        Moving forces: load (N), offset (m) and train axle index.
    axle_offsets_m
        Every axle of the train, sorted, m (index = train axle index).
    vehicle_axles
        Train axle indices of each vehicle's axles, in the vehicle's own order.
    vehicles
        The placed vehicles.
    output_rows
        The vehicles' output points (``VehicleModel.output_rows``, e.g. the car-body floor under a seat) over
        all vehicle DOFs, shape (p, n_dof): the solver's ``Response.q`` and ``qdd`` carry them in their columns
        ``n_dof …`` (point ``i`` in column ``n_dof + i``).
    output_start
        First row of each vehicle's output points in ``output_rows``.
    """

    M: NDArray[np.float64]
    C: NDArray[np.float64]
    K: NDArray[np.float64]
    gravity_n: NDArray[np.float64]
    dof_start: tuple[int, ...]
    contact_dofs: NDArray[np.int64]
    contact_offsets_m: NDArray[np.float64]
    contact_axles: NDArray[np.int64]
    force_loads_n: NDArray[np.float64]
    force_offsets_m: NDArray[np.float64]
    force_axles: NDArray[np.int64]
    axle_offsets_m: NDArray[np.float64]
    vehicle_axles: tuple[tuple[int, ...], ...]
    vehicles: tuple[PlacedVehicle, ...]
    output_rows: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 0)))
    output_start: tuple[int, ...] = ()

    @property
    def n_dof(self) -> int:
        return int(self.M.shape[0])


def stack_vehicles(vehicles: list[PlacedVehicle], *, coupler: tuple[float, float] = (0.0, 0.0)) -> VehicleSet:
    """Stack ``vehicles``; a non-zero ``coupler`` (N/m, N·s/m) joins consecutive bodies vertically between
    the leading body's last-axle point and the trailing body's first-axle point."""
    sizes = [v.model.n_dof for v in vehicles]
    starts = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
    m = int(starts[-1])
    M = np.zeros((m, m))
    C = np.zeros((m, m))
    K = np.zeros((m, m))
    g = np.zeros(m)
    for v, s in zip(vehicles, starts[:-1], strict=False):
        sl = slice(s, s + v.model.n_dof)
        M[sl, sl] = v.model.M
        C[sl, sl] = v.model.C
        K[sl, sl] = v.model.K
        g[sl] = v.model.gravity_n
    kc, cc = coupler
    if kc > 0 or cc > 0:
        for i in range(len(vehicles) - 1):
            a, b = vehicles[i].model, vehicles[i + 1].model
            if a.n_dof == 0 or b.n_dof == 0:
                continue
            d = np.zeros(m)
            d[starts[i]:starts[i + 1]] = a.body_point(a.axle_offsets_m[-1])
            d[starts[i + 1]:starts[i + 2]] -= b.body_point(0.0)
            K += kc * np.outer(d, d)
            C += cc * np.outer(d, d)
    axles = []  # (offset, vehicle, local axle)
    for i, v in enumerate(vehicles):
        for j, off in enumerate(v.model.axle_offsets_m):
            axles.append((v.offset_m + off, i, j))
    order = sorted(range(len(axles)), key=lambda k: (axles[k][0], k))
    axle_index = {(axles[k][1], axles[k][2]): rank for rank, k in enumerate(order)}
    c_dof, c_off, c_ax, f_load, f_off, f_ax = [], [], [], [], [], []
    for i, v in enumerate(vehicles):
        for j, off in enumerate(v.model.axle_offsets_m):
            dof = v.model.axle_dofs[j]
            if dof >= 0:
                c_dof.append(int(starts[i]) + dof)
                c_off.append(v.offset_m + off)
                c_ax.append(axle_index[(i, j)])
            else:
                f_load.append(v.model.axle_loads_n[j])
                f_off.append(v.offset_m + off)
                f_ax.append(axle_index[(i, j)])
    veh_axles = tuple(tuple(axle_index[(i, j)] for j in range(len(v.model.axle_offsets_m)))
                      for i, v in enumerate(vehicles))
    n_out = [len(v.model.output_names) for v in vehicles]
    out_starts = np.concatenate([[0], np.cumsum(n_out)]).astype(int)
    rows = np.zeros((int(out_starts[-1]), m))
    for v, s, r in zip(vehicles, starts[:-1], out_starts[:-1], strict=False):
        if n_out_v := len(v.model.output_names):
            rows[r:r + n_out_v, s:s + v.model.n_dof] = v.model.output_rows
    return VehicleSet(
        M=M, C=C, K=K, gravity_n=g, dof_start=tuple(int(s) for s in starts[:-1]),
        contact_dofs=np.array(c_dof, dtype=np.int64), contact_offsets_m=np.array(c_off, dtype=float),
        contact_axles=np.array(c_ax, dtype=np.int64), force_loads_n=np.array(f_load, dtype=float),
        force_offsets_m=np.array(f_off, dtype=float), force_axles=np.array(f_ax, dtype=np.int64),
        axle_offsets_m=np.array(sorted(a[0] for a in axles), dtype=float), vehicle_axles=veh_axles,
        vehicles=tuple(vehicles), output_rows=rows, output_start=tuple(int(r) for r in out_starts[:-1]),
    )
