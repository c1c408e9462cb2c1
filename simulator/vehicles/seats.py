"""Passengers on seats, coupled to their car bodies: extra DOFs of a vehicle model.

A seat is a spring ``k`` and dashpot ``c`` between a floor point of a car body and a passenger mass ``m``
(a one-DOF mass–spring–damper on the body, the model of Jorge et al. 2014 for passenger comfort). The floor
point at ``ξ`` ahead of the body's centre of gravity moves by ``p = z + ξ θ`` (bounce ``z``, pitch ``θ``,
:mod:`simulator.vehicles.models`); the passenger's absolute displacement ``y`` is a new DOF, and

    m ÿ + c (ẏ − ṗ) + k (y − p) = −m g₀

with the reaction on the body at ``ξ``. The seat is *coupled*: its mass, spring and dashpot enter the
vehicle's ``M, C, K`` exactly like a suspension, so the body feels its passengers (their weight goes to the
bogies by the lever rule; their inertia changes the body's motion) and nothing is approximated. A one-way
filter of the body motion would be as accurate only while ``m ≪`` the body mass; coupling costs one DOF per
seat and needs no second pass over the results.

The floor point itself is not a DOF (a massless DOF would leave the trapezoidal rule a parasitic mode, as a
constrained contact DOF does without its rail kinematics): it is an *output point* of the model, the row
``r`` with ``p = r · q``, which the solver evaluates after each block (``Response.q``/``qdd`` columns past
the DOFs, :class:`simulator.interaction.vehicle_set.VehicleSet`).

Glossary (physics kernel symbols)
---------------------------------
``m, k, c``  passenger mass (kg), seat spring (N/m) and dashpot (N·s/m) from the seat's fixed-base
             frequency ``f`` and damping ratio ``ζ``: ``k = m (2π f)²``, ``c = 2 ζ m (2π f)``.
``ξ``        the floor point ahead of the body's centre of gravity (the bounce and pitch reference), m.
``M, C, K``  the vehicle's mass, damping and stiffness matrices; ``g`` its gravity loads, N.

Names: the seats of a vehicle are numbered in the order of its ``[[vehicles.seats]]`` table; seat ``K``
adds the DOF ``seatK`` (the passenger, m, up) and the output point ``seatK_floor`` (the floor under it).

References
----------
.. [1] Jorge, P., Neves, S., Calçada, R., Delgado, R. (2014). Dynamic behaviour of a railway viaduct with a
   precast deck under traffic loads. Bauhaus Summer School in Forecast Engineering, Weimar (seat and
   passenger as a mass–spring–damper system of one DOF on the car bodies; accelerations under the seat and
   at the passenger).
.. [2] Chopra, A. K. (2012). *Dynamics of Structures*, 4th ed., Pearson, ch. 3 (harmonic ground motion and
   vibration isolation: the transmissibility of a system on a moving base).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from simulator.seat_config import SeatConfig
from simulator.vehicles.models import GRAVITY_MPS2, VehicleModel

__all__ = ["SeatMount", "add_seats"]


@dataclass(frozen=True)
class SeatMount:
    """Where a seat stands on the model: the carrying body's DOFs and the floor point on it.

    Attributes
    ----------
    seat
        The seat's data.
    body_dof, pitch_dof
        DOF indices of the body's bounce and pitch in the vehicle model.
    xi_m
        Floor point ahead of the body's centre of gravity, m.
    """

    seat: SeatConfig
    body_dof: int
    pitch_dof: int
    xi_m: float


def add_seats(model: VehicleModel, mounts: Sequence[SeatMount], *, mass_factor: float = 1.0) -> VehicleModel:
    """``model`` with one passenger DOF per seat appended after its DOFs, and the floor points as outputs.

    Parameters
    ----------
    model
        A vehicle model with car bodies (``railcar_10dof``, ``articulated``).
    mounts
        The seats and where they stand (:class:`SeatMount`).
    mass_factor
        Scales the passenger masses like every mass of the vehicle; the springs and dashpots keep their
        nominal values (``k``, ``c`` of the nominal mass).

    Returns
    -------
    VehicleModel
        DOFs ``model.dof_names + (seat1, seat2, …)``; the existing DOFs keep their indices (contacts
        included); ``output_names`` gains ``seat1_floor, …`` with rows ``p = z + ξ θ`` (shape (p, n_dof)).
    """
    if not mounts:
        return model
    if model.output_names:
        raise ValueError(f"model {model.model!r} has its seats already ({', '.join(model.output_names)})")
    n0, ns = model.n_dof, len(mounts)
    n = n0 + ns
    M, C, K = (np.zeros((n, n)) for _ in range(3))
    M[:n0, :n0], C[:n0, :n0], K[:n0, :n0] = model.M, model.C, model.K
    g = np.concatenate([model.gravity_n, np.zeros(ns)])
    rows = np.zeros((ns, n))
    for j, mt in enumerate(mounts):
        s = mt.seat
        y = n0 + j
        d = np.zeros(n)  # stretch of the seat: y − p
        d[y] = 1.0
        d[mt.body_dof] = -1.0
        d[mt.pitch_dof] = -mt.xi_m
        K += s.stiffness_n_per_m * np.outer(d, d)
        C += s.damping_ns_per_m * np.outer(d, d)
        M[y, y] = s.mass_kg * mass_factor
        g[y] = -GRAVITY_MPS2 * M[y, y]
        rows[j, mt.body_dof], rows[j, mt.pitch_dof] = 1.0, mt.xi_m
    names = tuple(f"seat{j + 1}" for j in range(ns))
    return replace(model, dof_names=model.dof_names + names, M=M, C=C, K=K, gravity_n=g,
                   output_names=tuple(f"{name}_floor" for name in names), output_rows=rows)
