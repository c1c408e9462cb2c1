"""A digital twin of a monitored bridge and train, built from what the stream says about them.

:func:`template_bank` turns the :class:`~shm.meta.BridgeInfo` (spans, continuity, published E, I, mass
per metre, damping) and :class:`~shm.meta.TrainInfo` (vehicle models, parameters and axle layout) of a
recording into a scenario on smooth track, and runs it noise-free to obtain, on the layout of a
feature function, the damage templates of the matched-subspace detector (:mod:`shm.damage.subspace`):
the change of the features caused by a stiffness loss in each zone of a bank, and the nuisance
directions (finite differences with respect to speed, vehicle load and bridge bending stiffness).

The twin does not know the track irregularity: its templates carry the quasi-static part of the damage
signal (the vehicle feels the extra deflection of the softened zone), which dominates the body response
to a local stiffness loss at monitoring speeds; the part due to the irregularity's dynamic loads is left
to the healthy baseline's covariance.

It is found by the pipelines through the ``shm.twins`` entry-point group (name ``fe``), so the
pipelines' runtime never imports the simulator.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from shm.bundle import Bundle
from shm.damage.subspace import TemplateBank
from shm.meta import BridgeInfo, SensorInfo, TrainInfo
from simulator.scenario import (
    BridgeConfig,
    DamageZone,
    MotionConfig,
    PassesConfig,
    Scenario,
    SensorConfig,
    SolverConfig,
    TrackConfig,
    VehicleConfig,
)

__all__ = ["NUISANCE", "twin_scenario", "template_bank", "zone_bank"]

NUISANCE = ("speed", "load", "stiffness")
"""Nuisance directions of :func:`template_bank`, in order."""
TWIN_MODES = 12
"""Bridge modes of the twin (modal superposition): the body response to a local stiffness loss lives in the
first few modes, and the modal kernel is several times faster than the full FE one."""
REL_STEP = 0.01
"""Relative finite-difference step of the nuisance directions (1 %: inside the linear range of each)."""
_VEHICLE_KEYS = frozenset(f.name for f in dataclasses.fields(VehicleConfig)) - {"model", "x0_m", "instrumented"}


def zone_bank(bridge: BridgeInfo, *, zones_per_span: int = 12, overlap: bool = True) -> NDArray[np.float64]:
    """Damage zones ``[x0, x1]`` (m from the bridge start): each span cut into ``zones_per_span`` equal
    zones, plus the zones shifted by half a zone when ``overlap``; shape ``(K, 2)``."""
    if zones_per_span < 1:
        raise ValueError(f"zones_per_span={zones_per_span} must be >= 1")
    edges = bridge.span_edges_m()
    out = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        w = (b - a) / zones_per_span
        out += [(a + i * w, a + (i + 1) * w) for i in range(zones_per_span)]
        if overlap:
            out += [(a + (i + 0.5) * w, a + (i + 1.5) * w) for i in range(zones_per_span - 1)]
    z = np.array(sorted(out), dtype=np.float64)
    return z


def _vehicle_config(v: object, x0_m: float, k: int) -> VehicleConfig:
    params = dict(getattr(v, "parameters", {}))
    model = str(getattr(v, "model", ""))
    kw = {key: float(val) for key, val in params.items() if key in _VEHICLE_KEYS}
    if "mass_kg" not in kw:
        raise ValueError(f"vehicle {k} ({model}): the TrainInfo carries no mass_kg; the twin cannot model it")
    try:
        return VehicleConfig(model=model, x0_m=x0_m, instrumented=bool(getattr(v, "instrumented", False)),
                             **kw)  # type: ignore[arg-type]
    except TypeError as exc:
        raise ValueError(f"vehicle {k} ({model}): {exc}") from None


def twin_scenario(bridge: BridgeInfo, train: TrainInfo, sensors: Sequence[SensorInfo], *, speed_mps: float,
                  before_m: float = 10.0, after_s: float = 1.5, elements_per_span: int | None = None) -> Scenario:
    """A noise-free scenario on smooth track of ``bridge`` and ``train`` with the given vehicle ``sensors``.

    Raises
    ------
    ValueError
        If the asset info lacks what the simulator needs (published properties, vehicle parameters).
    """
    props = bridge.properties
    missing = [k for k in ("E_pa", "I_m4", "mass_per_m_kg") if k not in props]
    if missing:
        raise ValueError(f"bridge {bridge.bridge_id!r} lacks published properties {missing}")
    span = max(bridge.spans_m)
    n_el = elements_per_span or int(min(40, max(16, math.ceil(span / 1.5))))
    bcfg = BridgeConfig(spans_m=tuple(float(s) for s in bridge.spans_m), E_pa=float(props["E_pa"]),
                        I_m4=float(props["I_m4"]), mass_per_m_kg=float(props["mass_per_m_kg"]),
                        continuous=bool(bridge.continuous), elements_per_span=n_el,
                        damping_ratio=float(props["damping_ratio"]) if "damping_ratio" in props else None,
                        support_stiffness_n_per_m=(float(props["support_stiffness_n_per_m"])
                                                   if "support_stiffness_n_per_m" in props else None),
                        bridge_id="twin", modes=TWIN_MODES)
    offsets = [float(v.axle_offsets_m[0]) if v.axle_offsets_m else 0.0 for v in train.vehicles]
    train_len = max(float(max(v.axle_offsets_m)) if v.axle_offsets_m else 0.0 for v in train.vehicles)
    x_lead = -(before_m + train_len + 2.0)
    vehicles = tuple(_vehicle_config(v, x_lead - off, k) for k, (v, off) in enumerate(zip(train.vehicles, offsets,
                                                                                          strict=True)))
    scfg = tuple(SensorConfig(name=s.name, on="vehicle", quantity=s.quantity,  # type: ignore[arg-type]
                              fs_hz=float(s.fs_hz), vehicle=int(s.vehicle or 0), dof=s.dof) for s in sensors)
    return Scenario(bridge=bcfg, motion=MotionConfig(speed_mps=float(speed_mps)), vehicles=vehicles,
                    track=TrackConfig(profile="smooth", approach_m=-x_lead, exit_m=20.0),
                    solver=SolverConfig(free_vibration_s=after_s), sensors=scfg, passes=PassesConfig(),
                    site="twin", train_id="twin", name="digital twin")


def _with(sc: Scenario, *, damage: tuple[DamageZone, ...] = (), speed_factor: float = 1.0, load_factor: float = 1.0,
          stiffness_factor: float = 1.0) -> Scenario:
    b = dataclasses.replace(sc.bridge, damage=damage, E_pa=sc.bridge.E_pa * stiffness_factor)
    m = dataclasses.replace(sc.motion, speed_mps=sc.motion.speed_mps * speed_factor)
    v = tuple(dataclasses.replace(x, mass_kg=x.mass_kg * load_factor) for x in sc.vehicles)
    return dataclasses.replace(sc, bridge=b, motion=m, vehicles=v)


def template_bank(bridge: BridgeInfo, train: TrainInfo, sensors: Sequence[str], *, speeds_mps: Sequence[float],
                  features: Callable[[Bundle], NDArray[np.float64]], severity: float = 0.2,
                  zones: NDArray[np.float64] | None = None, zones_per_span: int = 12,
                  overlap: bool = True) -> TemplateBank:
    """Damage templates and nuisance directions of the twin at each speed.

    Parameters
    ----------
    bridge, train
        Asset info from the stream (published values).
    sensors
        The vehicle sensors the features use (names in ``train.sensors``).
    speeds_mps
        Speeds at which to run the twin, m/s (e.g. the healthy passes' range).
    features
        The detector's feature function: a pass (:class:`~shm.bundle.Bundle`) to its feature vector.
    severity
        Stiffness loss of the templates (the detector uses their direction; 0.2 is inside the range
        where the response change is close to linear in the loss).
    zones, zones_per_span, overlap
        Zones ``(K, 2)``, m; default :func:`zone_bank` with ``zones_per_span`` and ``overlap``.
    """
    from simulator.run import simulate_pass

    by_name = {s.name: s for s in train.sensors}
    unknown = [s for s in sensors if s not in by_name]
    if unknown:
        raise ValueError(f"train {train.train_id!r} has no sensor(s) {unknown}")
    infos = [by_name[s] for s in sensors]
    z = (zone_bank(bridge, zones_per_span=zones_per_span, overlap=overlap) if zones is None
         else np.asarray(zones, dtype=np.float64))
    speeds = np.unique(np.asarray(speeds_mps, dtype=np.float64))
    if speeds.size == 0 or not np.all(np.isfinite(speeds)) or speeds[0] <= 0:
        raise ValueError(f"speeds_mps must be finite and > 0, got {list(speeds_mps)}")

    def run(sc: Scenario) -> NDArray[np.float64]:
        return np.asarray(features(simulate_pass(sc, pass_index=0)), dtype=np.float64)

    templates, nuisance = [], []
    for v in speeds:
        sc = twin_scenario(bridge, train, infos, speed_mps=float(v))
        y0 = run(sc)
        templates.append([run(_with(sc, damage=(DamageZone(x_start_m=float(a), x_end_m=float(b),
                                                           severity=severity),))) - y0 for a, b in z])
        nuisance.append([(run(_with(sc, speed_factor=1 + REL_STEP)) - y0) / REL_STEP,
                         (run(_with(sc, load_factor=1 + REL_STEP)) - y0) / REL_STEP,
                         (run(_with(sc, stiffness_factor=1 + REL_STEP)) - y0) / REL_STEP])
    return TemplateBank(speeds_mps=speeds, zone_edges_m=z, templates=np.asarray(templates),
                        nuisance=np.asarray(nuisance), nuisance_names=NUISANCE)
