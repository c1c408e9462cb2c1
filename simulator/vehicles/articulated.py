"""Articulated rakes: car bodies that share Jacobs bogies with their neighbours, as one vertical model.

A rake of ``n`` car bodies rests on ``n + 1`` bogies: the first and last bogies carry one body end each,
every bogie between two bodies (a Jacobs bogie, as under the trailers of the TGV, Thalys and Eurostar)
carries the rear end of one body and the front end of the next. The model follows the conventions of
:mod:`simulator.vehicles.models`: every body and bogie has bounce ``z`` (m, up) and pitch ``θ`` (rad, front
up); a point ``ξ`` ahead of a body's reference point moves by ``z + ξ θ``; the secondary suspension is a
spring–dashpot ``k2, c2`` from each body end to its bogie's centre; the primary suspension a spring–dashpot
``k1, c1`` from each end of a bogie (``±w/2``) to its wheelset; wheelsets are point masses whose DOFs are
the contact DOFs, following the rail (rigid contact).

Glossary (physics kernel symbols)
---------------------------------
``L``   pivot spacing: distance between the two bogie centres under one body (``bogie_spacing_m``), m.
``w``   bogie wheelbase (``wheelbase_m``), m.
``e``   centre-of-gravity offset of an end body from its pivot midpoint towards the rake end, m.
``k1, c1`` primary suspension per wheelset; ``k2, c2`` secondary suspension per body end (a Jacobs bogie
        has two body ends on it, so ``2 k2`` in all; an end bogie ``k2``).
``M, C, K`` mass (kg, kg·m² on pitch), damping (N·s/m) and stiffness (N/m) matrices.

Layout along the rake, measured behind the first axle: bogie ``j`` (0-based) has its centre at
``w/2 + j L`` and its axles at ``j L`` and ``j L + w``; body ``i`` spans bogies ``i`` and ``i + 1``. The
two end bodies may differ from the others (mass, pitch inertia, offset centre of gravity ``e``: on the TGV
the end trailers overhang towards the power cars).

DOF order: ``body1, body1_pitch, …, bodyN, bodyN_pitch, bogie1, bogie1_pitch, …, bogie(N+1)_pitch,
axle1 … axle(2N+2)``. Static loads follow the lever rule: each body's weight ``m g`` is shared between its
two bogies in inverse proportion to their distances from its centre of gravity; a bogie adds its own weight
and each wheelset carries half its bogie's load plus its own weight.

Passenger seats (``[[vehicles.seats]]``, :mod:`simulator.vehicles.seats`) stand on body ``body`` at
``offset_ahead_m`` ahead of its pivot midpoint (on an end body with ``e ≠ 0`` that is ``offset_ahead_m − e``
ahead of its centre of gravity); their DOFs follow the axles.

The body-and-bogie topology is general (:func:`assemble`): a conventional car (a body on its own two bogies)
is the special case with no shared bogie, which is how the power cars of a TGV set are modelled
(``railcar_10dof`` vehicles before and after the rake; their vertical coupling to the rake is neglected, as
is the articulation hinge between neighbouring bodies: body ends meet only through their shared bogie).

References
----------
.. [1] Jorge, P., Neves, S., Calçada, R., Delgado, R. (2014). Dynamic behaviour of a railway viaduct with a
   precast deck under traffic loads. Bauhaus Summer School in Forecast Engineering, Weimar (a double TGV:
   power cars, transition and passenger trailers on shared bogies, rigid bodies on primary and secondary
   suspensions).
.. [2] Xia, H., Zhang, N., De Roeck, G. (2003). Dynamic analysis of high speed railway bridge under
   articulated trains. *Computers & Structures* 81, 2467–2478 (the Thalys articulated vehicle model).
.. [3] Yang, Y.-B., Yau, J.-D., Wu, Y.-S. (2004). *Vehicle–Bridge Interaction Dynamics*. World Scientific.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from simulator.scenario import VehicleConfig
from simulator.vehicles.models import VehicleModel, _Builder, _need
from simulator.vehicles.seats import SeatMount, add_seats

__all__ = ["BodySpec", "BogieSpec", "assemble", "build_articulated", "rake_specs"]


@dataclass(frozen=True)
class BogieSpec:
    """One bogie and its two wheelsets.

    Attributes
    ----------
    centre_m
        Bogie centre behind the rake's first axle, m.
    mass_kg, pitch_inertia_kgm2
        Bogie frame, kg and kg·m².
    wheelbase_m
        Distance between its two wheelsets, m.
    wheelset_mass_kg
        Each wheelset, kg.
    primary_stiffness_n_per_m, primary_damping_ns_per_m
        Primary suspension per wheelset.
    """

    centre_m: float
    mass_kg: float
    pitch_inertia_kgm2: float
    wheelbase_m: float
    wheelset_mass_kg: float
    primary_stiffness_n_per_m: float
    primary_damping_ns_per_m: float = 0.0


@dataclass(frozen=True)
class BodySpec:
    """One car body resting on two bogies (shared with a neighbour or its own).

    Attributes
    ----------
    cg_m
        Centre of gravity (the bounce and pitch reference point) behind the rake's first axle, m.
    mass_kg, pitch_inertia_kgm2
        Body, kg and kg·m² about its centre of gravity.
    front_bogie, rear_bogie
        Indices into the bogie list; the secondary springs act at those bogies' centres.
    secondary_stiffness_n_per_m, secondary_damping_ns_per_m
        Secondary suspension per body end.
    """

    cg_m: float
    mass_kg: float
    pitch_inertia_kgm2: float
    front_bogie: int
    rear_bogie: int
    secondary_stiffness_n_per_m: float
    secondary_damping_ns_per_m: float = 0.0


def assemble(bodies: Sequence[BodySpec], bogies: Sequence[BogieSpec], *, model: str = "articulated",
             mass_factor: float = 1.0) -> VehicleModel:
    """The vertical model of ``bodies`` on ``bogies``: masses, springs and contacts.

    Parameters
    ----------
    bodies, bogies
        Topology and data (see :class:`BodySpec`, :class:`BogieSpec`); bogies in order along the rake,
        the first one's front wheelset at 0.
    model
        Name stored in the model.
    mass_factor
        Scales every mass and inertia (load variation across passes); springs and dashpots unchanged.

    Returns
    -------
    VehicleModel
        DOFs ``body1, body1_pitch, …, bogie1, bogie1_pitch, …, axle1, …``; the axles (wheelsets) are the
        contact DOFs, in order along the rake; ``front_xi_m`` and ``body_pitch`` refer to the first body.
    """
    if not bodies or not bogies:
        raise ValueError("an articulated model needs at least one body and one bogie")
    for i, b in enumerate(bodies):
        for j in (b.front_bogie, b.rear_bogie):
            if not 0 <= j < len(bogies):
                raise ValueError(f"body {i + 1} rests on bogie {j + 1}, but there are {len(bogies)} bogies")
    centres = [g.centre_m for g in bogies]
    if any(b > a for a, b in zip(centres[1:], centres[:-1], strict=True)):
        raise ValueError(f"bogie centres must be in order along the rake, got {centres}")
    names = [n for i in range(len(bodies)) for n in (f"body{i + 1}", f"body{i + 1}_pitch")]
    names += [n for j in range(len(bogies)) for n in (f"bogie{j + 1}", f"bogie{j + 1}_pitch")]
    n_axles = 2 * len(bogies)
    names += [f"axle{k + 1}" for k in range(n_axles)]
    bld = _Builder(names)
    mf = mass_factor
    for i, b in enumerate(bodies):
        body = f"body{i + 1}"
        bld.mass(body, b.mass_kg * mf)
        bld.mass(f"{body}_pitch", b.pitch_inertia_kgm2 * mf, translation=False)
        for j in (b.front_bogie, b.rear_bogie):
            # ξ is positive forward, offsets grow backward: the pivot lies cg − centre ahead of the body's CG
            xi = b.cg_m - bogies[j].centre_m
            bld.spring(bld.point(body, xi, f"{body}_pitch"), bld.point(f"bogie{j + 1}"),
                       b.secondary_stiffness_n_per_m, b.secondary_damping_ns_per_m)
    offsets: list[float] = []
    for j, g in enumerate(bogies):
        bogie = f"bogie{j + 1}"
        bld.mass(bogie, g.mass_kg * mf)
        bld.mass(f"{bogie}_pitch", g.pitch_inertia_kgm2 * mf, translation=False)
        for s, xw in enumerate((0.5 * g.wheelbase_m, -0.5 * g.wheelbase_m)):
            axle = f"axle{2 * j + s + 1}"
            bld.mass(axle, g.wheelset_mass_kg * mf)
            bld.spring(bld.point(bogie, xw, f"{bogie}_pitch"), bld.point(axle),
                       g.primary_stiffness_n_per_m, g.primary_damping_ns_per_m)
            offsets.append(g.centre_m - xw)
    if abs(offsets[0]) > 1e-12:
        raise ValueError(f"the first bogie's front wheelset must lie at 0 m, got {offsets[0]} m")
    if any(b < a for a, b in zip(offsets[:-1], offsets[1:], strict=True)):
        raise ValueError(f"wheelsets overlap: axle offsets {offsets} are not in order (bogies too close)")
    first_axle = names.index("axle1")
    return VehicleModel(model, tuple(names), bld.M, bld.C, bld.K, bld.gravity(), tuple(offsets),
                        tuple(range(first_axle, first_axle + n_axles)), (0.0,) * n_axles,
                        front_xi_m=bodies[0].cg_m, body_pitch=True)


def rake_specs(cfg: VehicleConfig) -> tuple[tuple[BodySpec, ...], tuple[BogieSpec, ...]]:
    """Bodies and bogies of the articulated rake ``cfg`` (``model = "articulated"``), before mass scaling."""
    if cfg.cars is None:
        raise ValueError(f"model {cfg.model!r} needs cars")
    n = int(cfg.cars)
    span, wb = _need(cfg, "bogie_spacing_m"), _need(cfg, "wheelbase_m")
    bogies = tuple(BogieSpec(centre_m=0.5 * wb + j * span, mass_kg=_need(cfg, "bogie_mass_kg"),
                             pitch_inertia_kgm2=_need(cfg, "bogie_pitch_inertia_kgm2"), wheelbase_m=wb,
                             wheelset_mass_kg=_need(cfg, "wheelset_mass_kg"),
                             primary_stiffness_n_per_m=_need(cfg, "primary_stiffness_n_per_m"),
                             primary_damping_ns_per_m=cfg.primary_damping_ns_per_m or 0.0)
                   for j in range(n + 1))
    k2, c2 = _need(cfg, "secondary_stiffness_n_per_m"), cfg.secondary_damping_ns_per_m or 0.0
    bodies = []
    for i in range(n):
        mid = 0.5 * wb + (i + 0.5) * span
        m, j_body, cg = cfg.mass_kg, _need(cfg, "pitch_inertia_kgm2"), mid
        if n > 1 and i in (0, n - 1):
            m = cfg.end_mass_kg if cfg.end_mass_kg is not None else m
            j_body = cfg.end_pitch_inertia_kgm2 if cfg.end_pitch_inertia_kgm2 is not None else j_body
            # towards the rake end: forward (smaller offset) on the first body, backward on the last
            cg = mid - cfg.end_cg_offset_m if i == 0 else mid + cfg.end_cg_offset_m
        bodies.append(BodySpec(cg_m=cg, mass_kg=m, pitch_inertia_kgm2=j_body, front_bogie=i, rear_bogie=i + 1,
                               secondary_stiffness_n_per_m=k2, secondary_damping_ns_per_m=c2))
    return tuple(bodies), bogies


def build_articulated(cfg: VehicleConfig, *, mass_factor: float = 1.0) -> VehicleModel:
    """The articulated rake ``cfg``: ``cars`` bodies on ``cars + 1`` bogies (see the module docstring).

    With ``cars = 1`` the rake is a conventional car on two bogies (the end-body keys are ignored then).

    Parameters
    ----------
    cfg
        ``model = "articulated"``; ``mass_kg``/``pitch_inertia_kgm2`` are those of the intermediate bodies,
        ``end_mass_kg``/``end_pitch_inertia_kgm2``/``end_cg_offset_m`` those of the two end bodies.
    mass_factor
        Scales every mass and inertia.
    """
    if not mass_factor > 0:
        raise ValueError(f"mass_factor={mass_factor} must be > 0")
    bodies, bogies = rake_specs(cfg)
    rake = assemble(bodies, bogies, model="articulated", mass_factor=mass_factor)
    if not cfg.seats:
        return rake
    mounts = []
    for s in cfg.seats:
        if not 1 <= s.body <= len(bodies):
            raise ValueError(f"a seat on body {s.body}, but the rake has {len(bodies)} bodies")
        b = bodies[s.body - 1]
        # the offset is from the pivot midpoint; ξ from the centre of gravity (offsets grow backward)
        mid = 0.5 * (bogies[b.front_bogie].centre_m + bogies[b.rear_bogie].centre_m)
        mounts.append(SeatMount(s, rake.dof(f"body{s.body}"), rake.dof(f"body{s.body}_pitch"),
                                b.cg_m - mid + s.offset_ahead_m))
    return add_seats(rake, mounts, mass_factor=mass_factor)
