"""Pass segmentation: approach, traverse and leaving windows, and time → position on the bridge.

A bridge response to a passing train has three phases (Mostafa et al. 2022): the *approach*
(entrance) before the first axle reaches the bridge, the *traverse* while axles are on it (forced,
vehicle–bridge interaction response) and the *leaving* phase after the last axle has left (free
vibration). For a bridge-mounted sensor the traverse runs from the first axle's entry to the last
axle's exit; for a train-mounted sensor it is the time its own axle (or bogie, or body reference
point) is on the bridge. Windows come from axle-counter events (bridge sensors) or from odometry
(train-mounted sensors); both also give the position of an axle on the bridge at any time.

All times are integer nanoseconds; positions are metres from the bridge start, along the direction of
travel. Windows are half-open ``[start_ns, end_ns)``.

References
----------
.. [1] N. Mostafa, D. Di Maio, R. Loendersloot, T. Tinga, "Railway bridge damage detection based on
   extraction of instantaneous frequency by Wavelet Synchrosqueezed Transform", Advances in Bridge
   Engineering 3, 10 (2022).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shm.meta import AxleEvent, BridgeInfo, Odometry, SensorInfo, TrainInfo
from shm.record import Record
from shm.timebase import NS_PER_S, s_to_ns

__all__ = [
    "PassWindows",
    "Window",
    "from_axle_events",
    "from_odometry",
    "sensor_offset_m",
    "window_record",
]


@dataclass(frozen=True)
class Window:
    """A half-open time window ``[start_ns, end_ns)``."""

    start_ns: int
    end_ns: int

    def __post_init__(self) -> None:
        if self.end_ns < self.start_ns:
            raise ValueError(f"window end_ns={self.end_ns} before start_ns={self.start_ns}")

    @property
    def duration_s(self) -> float:
        """Length of the window, s."""
        return (self.end_ns - self.start_ns) / NS_PER_S


@dataclass(frozen=True)
class PassWindows:
    """One pass cut into phases, with the reference axle's motion over the bridge.

    Parameters
    ----------
    approach, traverse, leaving
        Phase windows. ``traverse`` starts when the reference axle (bridge sensors: the first axle)
        enters and ends when the last axle considered leaves.
    x_start_m, x_end_m
        Positions from the bridge start that bound the traversed stretch (a span or the whole bridge), m.
    speed_mps
        Mean speed over the traverse, m/s.
    offset_m
        Position of the reference point behind the first axle, m (train-mounted sensors).
    odometry
        Odometry used for the time → position map, or ``None`` when derived from axle events.
    t_ref_ns, x_ref_m
        Time/position pairs of the reference point used by :meth:`position_m` (piecewise linear).
    """

    approach: Window
    traverse: Window
    leaving: Window
    x_start_m: float
    x_end_m: float
    speed_mps: float
    offset_m: float
    t_ref_ns: NDArray[np.int64]
    x_ref_m: NDArray[np.float64]

    @property
    def length_m(self) -> float:
        """Length of the traversed stretch, m."""
        return self.x_end_m - self.x_start_m

    def position_m(self, t_ns: NDArray[np.int64] | int) -> NDArray[np.float64]:
        """Position of the reference point from the bridge start at times ``t_ns``, m (linear extrapolation)."""
        t = np.asarray(t_ns, dtype=np.float64)
        tr = self.t_ref_ns.astype(np.float64)
        x = np.interp(t, tr, self.x_ref_m)
        if tr.shape[0] >= 2:
            v0 = (self.x_ref_m[1] - self.x_ref_m[0]) / (tr[1] - tr[0])
            v1 = (self.x_ref_m[-1] - self.x_ref_m[-2]) / (tr[-1] - tr[-2])
            x = np.where(t < tr[0], self.x_ref_m[0] + v0 * (t - tr[0]), x)
            x = np.where(t > tr[-1], self.x_ref_m[-1] + v1 * (t - tr[-1]), x)
        return np.asarray(x, dtype=np.float64)

    def time_ns(self, x_m: NDArray[np.float64] | float) -> NDArray[np.int64]:
        """Time at which the reference point is at ``x_m`` (inverse of :meth:`position_m`, monotone motion)."""
        x = np.asarray(x_m, dtype=np.float64)
        return np.round(np.interp(x, self.x_ref_m, self.t_ref_ns.astype(np.float64))).astype(np.int64)


def _span_bounds(bridge: BridgeInfo, span: int | None) -> tuple[float, float]:
    edges = bridge.span_edges_m()
    if span is None:
        return 0.0, float(edges[-1])
    if not 0 <= span < len(bridge.spans_m):
        raise ValueError(f"span={span} out of range: bridge {bridge.bridge_id!r} has {len(bridge.spans_m)} spans")
    return float(edges[span]), float(edges[span + 1])


def _phases(t_in: int, t_out: int, approach_s: float, leaving_s: float) -> tuple[Window, Window, Window]:
    if approach_s < 0 or leaving_s < 0:
        raise ValueError(f"approach_s={approach_s} and leaving_s={leaving_s} must be >= 0")
    return (Window(t_in - s_to_ns(approach_s), t_in), Window(t_in, t_out), Window(t_out, t_out + s_to_ns(leaving_s)))


def from_axle_events(events: Sequence[AxleEvent], *, bridge: BridgeInfo, span: int | None = None,
                     approach_s: float = 2.0, leaving_s: float = 2.0) -> PassWindows:
    """Phases of a pass at a bridge sensor from axle-counter events.

    The traverse runs from the first axle entering the first span considered to the last axle leaving
    the last one. The first axle's position is linear between its enter and leave events (constant
    speed over the stretch, the axle counter's resolution).

    Parameters
    ----------
    events
        Axle events of one pass (any order).
    bridge
        The bridge.
    span
        Restrict to one span (index), or ``None`` for the whole bridge.
    approach_s, leaving_s
        Lengths of the approach and leaving windows, s.

    Raises
    ------
    ValueError
        If the events do not contain the first axle's entry and exit and a last axle's exit.
    """
    x0, x1 = _span_bounds(bridge, span)
    spans = range(len(bridge.spans_m)) if span is None else [span]
    first_span, last_span = min(spans), max(spans)
    evs = [e for e in events if e.bridge_id == bridge.bridge_id or not e.bridge_id]
    enter0 = [e.t_ns for e in evs if e.axle == 0 and e.kind == "enter" and e.span == first_span]
    leave0 = [e.t_ns for e in evs if e.axle == 0 and e.kind == "leave" and e.span == last_span]
    leave_all = [e.t_ns for e in evs if e.kind == "leave" and e.span == last_span]
    if not enter0 or not leave0:
        raise ValueError(f"axle events lack the first axle's enter (span {first_span}) or leave (span {last_span})")
    t_in, t_first_out, t_out = min(enter0), min(leave0), max(leave_all)
    if t_first_out <= t_in:
        raise ValueError("first axle leaves before it enters: axle events out of order")
    speed = (x1 - x0) / ((t_first_out - t_in) / NS_PER_S)
    a, tr, lv = _phases(t_in, t_out, approach_s, leaving_s)
    return PassWindows(approach=a, traverse=tr, leaving=lv, x_start_m=x0, x_end_m=x1, speed_mps=float(speed),
                       offset_m=0.0, t_ref_ns=np.array([t_in, t_first_out], dtype=np.int64),
                       x_ref_m=np.array([x0, x1]))


def from_odometry(odometry: Odometry, *, bridge: BridgeInfo, offset_m: float = 0.0,
                  last_offset_m: float | None = None, span: int | None = None,
                  approach_s: float = 2.0, leaving_s: float = 2.0) -> PassWindows:
    """Phases of a pass from odometry.

    Parameters
    ----------
    odometry
        First-axle chainage and speed samples (increasing positions).
    bridge
        The bridge.
    offset_m
        Reference point (e.g. the instrumented axle) behind the first axle, m. Its entry starts the traverse.
    last_offset_m
        The point whose exit ends the traverse (default ``offset_m``: a train-mounted sensor's own axle; give
        the last axle's offset for a bridge sensor).
    span
        Restrict to one span, or ``None`` for the whole bridge.
    approach_s, leaving_s
        Lengths of the approach and leaving windows, s.

    Raises
    ------
    ValueError
        If the odometry does not cover the entry and the exit, or positions are not increasing.
    """
    x0, x1 = _span_bounds(bridge, span)
    t = np.asarray(odometry.t_ns, dtype=np.int64)
    rel = np.asarray(odometry.position_m, dtype=np.float64) - bridge.chainage_m
    if t.shape[0] < 2 or np.any(np.diff(rel) < 0) or np.any(np.diff(t) <= 0):
        raise ValueError("odometry needs >= 2 samples with increasing times and non-decreasing positions")
    last = offset_m if last_offset_m is None else last_offset_m
    need_lo, need_hi = x0 + offset_m, x1 + last
    if rel[0] > need_lo or rel[-1] < need_hi:
        raise ValueError(f"odometry covers first-axle positions [{rel[0]:.2f}, {rel[-1]:.2f}] m from the bridge "
                         f"start; the pass needs [{need_lo:.2f}, {need_hi:.2f}] m")
    tf = t.astype(np.float64)
    t_in = int(round(float(np.interp(need_lo, rel, tf))))
    t_first_out = int(round(float(np.interp(x1 + offset_m, rel, tf))))
    t_out = int(round(float(np.interp(need_hi, rel, tf))))
    speed = (x1 - x0) / ((t_first_out - t_in) / NS_PER_S)
    a, tr, lv = _phases(t_in, t_out, approach_s, leaving_s)
    return PassWindows(approach=a, traverse=tr, leaving=lv, x_start_m=x0, x_end_m=x1, speed_mps=float(speed),
                       offset_m=float(offset_m), t_ref_ns=t.copy(), x_ref_m=rel - offset_m)


def sensor_offset_m(train: TrainInfo, sensor: SensorInfo) -> float:
    """Position behind the first axle of the point a vehicle sensor follows, m.

    ``axleN`` → the vehicle's N-th axle; ``bogie1``/``bogie2`` → the mean of the first/second half of
    its axles; ``body`` and anything else → the mean of all its axles.
    """
    if sensor.vehicle is None:
        raise ValueError(f"sensor {sensor.name!r} is not on a vehicle")
    vehicles = {v.index: v for v in train.vehicles}
    if sensor.vehicle not in vehicles:
        raise ValueError(f"sensor {sensor.name!r}: train {train.train_id!r} has no vehicle {sensor.vehicle}")
    offsets = np.asarray(vehicles[sensor.vehicle].axle_offsets_m, dtype=np.float64)
    if offsets.size == 0:
        raise ValueError(f"vehicle {sensor.vehicle} has no axle offsets")
    dof = sensor.dof or ""
    if dof.startswith("axle") and dof[4:].isdigit():
        k = int(dof[4:]) - 1
        if not 0 <= k < offsets.size:
            raise ValueError(f"sensor {sensor.name!r}: vehicle {sensor.vehicle} has no {dof}")
        return float(offsets[k])
    half = max(1, offsets.size // 2)
    if dof.startswith("bogie1"):
        return float(offsets[:half].mean())
    if dof.startswith("bogie2"):
        return float(offsets[half:].mean() if offsets.size > 1 else offsets.mean())
    return float(offsets.mean())


def window_record(record: Record, window: Window, *, pad_s: float = 0.0) -> Record:
    """The samples of ``record`` inside ``window`` widened by ``pad_s`` on both sides.

    Raises
    ------
    ValueError
        If the window (without padding) is not covered by the record.
    """
    if window.start_ns < record.t0_ns or window.end_ns > record.end_ns:
        raise ValueError(f"record {record.stream!r} [{record.t0_ns}, {record.end_ns}) ns does not cover the "
                         f"window [{window.start_ns}, {window.end_ns}) ns")
    pad = s_to_ns(pad_s)
    return record.slice_time(max(record.t0_ns, window.start_ns - pad), min(record.end_ns, window.end_ns + pad))
