"""Asset-register metadata and simulation truth carried beside the sample streams.

:class:`BridgeInfo` and :class:`TrainInfo` hold what an operator knows of a bridge and a train
(geometry, sensor layout, vehicle parameters): never damage or truth. :class:`Truth` holds the
scenario, damage and seed of a simulated run and travels on its own topic; pipelines never read it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "AxleEvent",
    "BridgeInfo",
    "Odometry",
    "SensorInfo",
    "TrainInfo",
    "Truth",
    "VehicleInfo",
]


@dataclass(frozen=True)
class SensorInfo:
    """One sensor as the asset register knows it.

    Parameters
    ----------
    name
        Sensor name, unique within its bridge or train; the last element of its topic.
    on
        ``"bridge"`` or ``"vehicle"``.
    quantity, unit
        Physical quantity and SI unit.
    fs_hz
        Sampling rate, Hz.
    x_m
        Bridge sensors: position from the bridge start, m. ``None`` for vehicle sensors.
    vehicle
        Vehicle sensors: index of the vehicle in the train. ``None`` for bridge sensors.
    dof
        Vehicle sensors: degree of freedom (``body``, ``body_pitch``, ``bogie1``, ``axle1`` ...).
    """

    name: str
    on: Literal["bridge", "vehicle"]
    quantity: str
    unit: str
    fs_hz: float
    x_m: float | None = None
    vehicle: int | None = None
    dof: str | None = None


@dataclass(frozen=True)
class BridgeInfo:
    """What an operator's asset register knows of a bridge.

    Parameters
    ----------
    bridge_id
        Identifier used in topics.
    spans_m
        Span lengths in order along the line, m.
    continuous
        ``True`` for a continuous beam over intermediate supports.
    chainage_m
        Position of the bridge start along the line, m (odometry positions are chainages).
    sensors
        Bridge-mounted sensors.
    properties
        Nominal design properties (e.g. ``E_pa``, ``I_m4``, ``mass_per_m_kg``, ``damping_ratio``).
    """

    bridge_id: str
    spans_m: tuple[float, ...]
    continuous: bool = False
    chainage_m: float = 0.0
    sensors: tuple[SensorInfo, ...] = ()
    properties: dict[str, float] = field(default_factory=dict)

    @property
    def length_m(self) -> float:
        """Total length of the bridge, m."""
        return float(sum(self.spans_m))

    def span_edges_m(self) -> NDArray[np.float64]:
        """Support positions from the bridge start, shape ``(n_spans + 1,)``, m."""
        return np.concatenate([[0.0], np.cumsum(self.spans_m)])


@dataclass(frozen=True)
class VehicleInfo:
    """One vehicle of a train and the parameters an operator knows.

    Parameters
    ----------
    index
        Position in the train, 0 = leading vehicle.
    model
        ``moving_force``, ``sprung_mass``, ``quarter_car``, ``two_axle`` or ``railcar_10dof``.
    axle_offsets_m
        Axle positions behind the train's first axle, m (the first vehicle's first axle is 0).
    parameters
        Model parameters in SI units (``mass_kg``, ``stiffness_n_per_m`` ...).
    instrumented
        Whether the vehicle carries sensors.
    """

    index: int
    model: str
    axle_offsets_m: tuple[float, ...]
    parameters: dict[str, float] = field(default_factory=dict)
    instrumented: bool = False


@dataclass(frozen=True)
class TrainInfo:
    """What the operator knows of a train: its vehicles, axle layout and on-board sensors."""

    train_id: str
    vehicles: tuple[VehicleInfo, ...]
    sensors: tuple[SensorInfo, ...] = ()
    name: str = ""

    def axle_offsets_m(self) -> NDArray[np.float64]:
        """All axle positions behind the first axle, sorted, m (empty for a train without vehicles)."""
        if not self.vehicles:  # the codec rejects such a train; a hand-made one must not crash here
            return np.empty(0)
        return np.sort(np.concatenate([np.asarray(v.axle_offsets_m, float) for v in self.vehicles]))


@dataclass(frozen=True)
class Odometry:
    """Train position and speed samples.

    Parameters
    ----------
    train_id
        Train identifier.
    t_ns
        Time stamps, shape ``(n,)``, int64 ns.
    position_m
        First axle's chainage along the line, shape ``(n,)``, m.
    speed_mps
        Speed, shape ``(n,)``, m/s.
    """

    train_id: str
    t_ns: NDArray[np.int64]
    position_m: NDArray[np.float64]
    speed_mps: NDArray[np.float64]


@dataclass(frozen=True)
class AxleEvent:
    """An axle entering or leaving a span, as an axle counter reports it.

    Parameters
    ----------
    bridge_id
        Bridge identifier.
    t_ns
        Time of the event, integer ns.
    axle
        Axle index along the train (0 = first axle).
    span
        Span index (0 = first span along the direction of travel).
    kind
        ``"enter"`` or ``"leave"``.
    train_id
        The train the axle belongs to.
    """

    bridge_id: str
    t_ns: int
    axle: int
    span: int
    kind: Literal["enter", "leave"]
    train_id: str = ""


@dataclass(frozen=True)
class Truth:
    """Ground truth of a simulated run (scenario, damage, seed); pipelines never read it."""

    run_id: str
    seed: int
    scenario: dict[str, Any]
    damage: tuple[dict[str, float], ...] = ()
    pass_index: int = 0
    operational: dict[str, float] = field(default_factory=dict)
