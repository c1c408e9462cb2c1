"""The population spec file: distributions of scenario parameters, bound to frozen dataclasses.

Every distribution field is a :class:`simulator.distributions.Dist` (a constant or a small table such as
``{uniform = [10, 60]}``). Unknown keys, bad distributions and distributions that can give values outside a
key's range are rejected at load time with the file, the key and the reason. The keys are documented in
docs/simulator.md, "Scenario populations"; :mod:`simulator.population` draws the scenarios.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NoReturn

from shm.config import ConfigError, bind, load_toml, param
from simulator.distributions import Dist, const, wrap_constants

__all__ = [
    "BridgeSpec",
    "DamageSpec",
    "MotionSpec",
    "PassesSpec",
    "PopulationSpec",
    "QuarterCarSpec",
    "RailcarSpec",
    "SensorsSpec",
    "SprungMassSpec",
    "TrackSpec",
    "TwoAxleSpec",
    "VehiclesSpec",
    "load_population_spec",
]

Err = Callable[[str, str], NoReturn]
"""The checker :func:`shm.config.bind` hands to ``_validate``: reports a bad key and raises."""

_TOPIC_SAFE = re.compile(r"[A-Za-z0-9_-]+")
MODELS = ("sprung_mass", "quarter_car", "two_axle", "railcar_10dof")
BRIDGE_TYPES = ("steel_composite", "prestressed_concrete", "filler_beam_reinforced_concrete")
_KT_MARGIN = 1.05
"""Frequency checks: the stiffer spring must exceed the softer one by 5 % at the worst corner of the ranges."""


def _u(lo: float, hi: float) -> Dist:
    return Dist(uniform=(lo, hi))


def _check(err: Err, key: str, d: Dist | None, *, lo: float | None = None, hi: float | None = None,
           lo_open: bool = False, hi_open: bool = False, integer: bool = False, boolean: bool = False,
           allowed: tuple[Any, ...] = ()) -> None:
    """Reject a distribution that can give a value of the wrong type or outside ``[lo, hi]``."""
    if d is None:
        return
    if allowed:
        bad = [v for v in d.values() if v not in allowed]
        if not d.values() or bad:
            err(key, f"values must be among {', '.join(repr(a) for a in allowed)} (a constant or a choice); "
                f"got {bad[0] if bad else d.kind!r}")
        return
    if boolean:
        if not d.is_boolean():
            err(key, "expected true/false (a constant or a choice)")
        return
    if integer and not d.is_integer():
        err(key, "expected integers (a constant, a choice of integers or {integers = [low, high]})")
    s = d.support()
    if s is None:
        err(key, "expected numbers")
        return
    if lo is not None and not (s[0] > lo if lo_open else s[0] >= lo):
        err(key, f"can give {s[0]}; values must be {'>' if lo_open else '>='} {lo}")
    if hi is not None and not (s[1] < hi if hi_open else s[1] <= hi):
        err(key, f"can give {s[1]}; values must be {'<' if hi_open else '<='} {hi}")


@dataclass(frozen=True)
class BridgeSpec:
    """Spans, continuity, first frequency (EN 1991-2 Figure 6.10 band), mass, damping."""

    span_m: Dist = param(doc="span length, m (4–100 m, the range of Figure 6.10)")
    spans: Dist = param(const(1), doc="number of spans (integers >= 1)")
    equal_spans: Dist = param(const(True), doc="true: every span has the first span's length")
    continuous: Dist = param(const(False), doc="continuous beam over the piers")
    f1_range_hz: tuple[float, float] = param((2.0, 15.0), gt=0.0, doc="f1 is drawn inside this range ∩ the band")
    band_margin: float = param(0.0, ge=0.0, lt=1.0, doc="widen the Figure 6.10 band by this fraction each way")
    band_position: Dist = param(_u(0.0, 1.0), doc="f1 within the band, log scale: 0 lower limit, 1 upper limit")
    mass_per_m_kg: Dist = param(_u(5000.0, 25000.0), doc="deck mass per metre, kg/m")
    E_pa: Dist = param(const(3.5e10), doc="Young's modulus, Pa (I_m4 follows from f1, mass and E)")
    bridge_type: Dist = param(const("prestressed_concrete"), doc="EN 1991-2 Table 6.6 bridge type")
    damping_factor: Dist = param(const(1.0), doc="damping ratio as a multiple of the Table 6.6 minimum")
    temperature_coefficient_per_c: Dist = param(const(0.0), doc="relative change of E per °C")
    elements_per_span: int = param(40, ge=1)
    modes: int | None = param(None, ge=1, doc="modal reduction to N modes; omit for full FE")

    def _validate(self, err: Err) -> None:
        _check(err, "span_m", self.span_m, lo=4.0, hi=100.0)
        _check(err, "spans", self.spans, lo=1, integer=True)
        _check(err, "equal_spans", self.equal_spans, boolean=True)
        _check(err, "continuous", self.continuous, boolean=True)
        _check(err, "band_position", self.band_position, lo=0.0, hi=1.0)
        _check(err, "mass_per_m_kg", self.mass_per_m_kg, lo=0.0, lo_open=True)
        _check(err, "E_pa", self.E_pa, lo=0.0, lo_open=True)
        _check(err, "bridge_type", self.bridge_type, allowed=BRIDGE_TYPES)
        _check(err, "damping_factor", self.damping_factor, lo=0.0)
        _check(err, "temperature_coefficient_per_c", self.temperature_coefficient_per_c, lo=-0.05, hi=0.05)
        if not self.f1_range_hz[0] < self.f1_range_hz[1]:
            err("f1_range_hz", f"needs low < high, got {list(self.f1_range_hz)}")
        from simulator.population import f1_band_hz

        span = self.span_m.support()
        if span is not None:
            for length in span:
                try:
                    f1_band_hz(length, self.f1_range_hz, self.band_margin)
                except ValueError as exc:
                    err("span_m", str(exc))


@dataclass(frozen=True)
class SprungMassSpec:
    """Body on a spring: body frequency ``sqrt(k/m)/2π``."""

    mass_kg: Dist = param(_u(3000.0, 8000.0))
    body_hz: Dist = param(_u(0.8, 3.0), doc="sqrt(k/m)/2π, Hz")
    damping_ratio: Dist = param(_u(0.05, 0.2), doc="c = 2ζ sqrt(k m)")


@dataclass(frozen=True)
class QuarterCarSpec:
    """Body, suspension, axle, tyre: body ``sqrt(k/m)/2π`` (axle held), axle hop ``sqrt((k + k_t)/m_a)/2π``
    (body held)."""

    mass_kg: Dist = param(_u(4000.0, 10000.0), doc="sprung mass carried by the axle, kg")
    axle_mass_kg: Dist = param(_u(800.0, 1200.0))
    body_hz: Dist = param(_u(0.8, 2.0))
    axle_hop_hz: Dist = param(_u(8.0, 20.0))
    damping_ratio: Dist = param(_u(0.05, 0.2))
    tyre_damping_ratio: Dist = param(const(0.1), doc="c_t = 2ζ_t sqrt(k_t m_a)")


@dataclass(frozen=True)
class TwoAxleSpec:
    """Body bounce ``sqrt(2k/m)/2π`` (k per axle), pitch inertia ``m (r s)²`` with ``r`` the gyration ratio."""

    mass_kg: Dist = param(_u(2000.0, 6000.0))
    axle_mass_kg: Dist = param(_u(250.0, 500.0))
    axle_spacing_m: Dist = param(_u(2.5, 4.0))
    gyration_ratio: Dist = param(const(0.3), doc="pitch radius of gyration / axle spacing")
    body_hz: Dist = param(_u(1.0, 3.0))
    damping_ratio: Dist = param(_u(0.05, 0.2), doc="per axle: c = 2ζ sqrt(k m/2)")
    tyres: Dist = param(const(False), doc="axles on tyres (else in rigid contact with the rail)")
    axle_hop_hz: Dist = param(_u(8.0, 20.0), doc="with tyres: sqrt((k + k_t)/m_a)/2π")
    tyre_damping_ratio: Dist = param(const(0.02))


@dataclass(frozen=True)
class RailcarSpec:
    """10-DOF coach: body bounce ``sqrt(2 k2/m)/2π`` (k2 per bogie), bogie bounce ``sqrt((2 k1 + k2)/m_b)/2π``
    (body held; k1 per wheelset)."""

    mass_kg: Dist = param(_u(28000.0, 40000.0), doc="car body, kg")
    bogie_mass_kg: Dist = param(_u(2500.0, 3500.0))
    wheelset_mass_kg: Dist = param(_u(1200.0, 1800.0))
    bogie_spacing_m: Dist = param(_u(16.0, 19.0))
    wheelbase_m: Dist = param(_u(2.4, 2.8))
    body_gyration_ratio: Dist = param(const(0.47), doc="body pitch radius of gyration / bogie spacing")
    bogie_gyration_ratio: Dist = param(const(0.41), doc="bogie pitch radius of gyration / wheelbase")
    body_hz: Dist = param(_u(0.8, 1.5))
    bogie_hz: Dist = param(_u(5.0, 12.0))
    secondary_damping_ratio: Dist = param(const(0.2))
    primary_damping_ratio: Dist = param(const(0.2))


def _positive_all(err: Err, spec: object, prefix: str, skip: tuple[str, ...] = ()) -> None:
    for name, d in vars(spec).items():
        if isinstance(d, Dist) and name not in skip:
            _check(err, f"{prefix}.{name}", d, lo=0.0, lo_open=not name.endswith("damping_ratio"))


@dataclass(frozen=True)
class VehiclesSpec:
    """An instrumented group of identical vehicles (a pair by default) and each model's parameters."""

    model: Dist = param(const("two_axle"), doc="sprung_mass | quarter_car | two_axle | railcar_10dof")
    count: Dist = param(const(2), doc="identical vehicles in line (1–4)")
    spacing_m: Dist = param(_u(3.0, 10.0), doc="last axle of a vehicle to the first axle of the next, m")
    sprung_mass: SprungMassSpec = param(default_factory=SprungMassSpec)
    quarter_car: QuarterCarSpec = param(default_factory=QuarterCarSpec)
    two_axle: TwoAxleSpec = param(default_factory=TwoAxleSpec)
    railcar_10dof: RailcarSpec = param(default_factory=RailcarSpec)

    def _validate(self, err: Err) -> None:
        _check(err, "model", self.model, allowed=MODELS)
        _check(err, "count", self.count, lo=1, hi=4, integer=True)
        _check(err, "spacing_m", self.spacing_m, lo=0.0, lo_open=True)
        _positive_all(err, self.sprung_mass, "sprung_mass")
        _positive_all(err, self.quarter_car, "quarter_car")
        _positive_all(err, self.two_axle, "two_axle", skip=("tyres",))
        _check(err, "two_axle.tyres", self.two_axle.tyres, boolean=True)
        _positive_all(err, self.railcar_10dof, "railcar_10dof")
        # the derived tyre / primary stiffness must come out positive at the worst corner of the ranges
        q, t, r = self.quarter_car, self.two_axle, self.railcar_10dof
        models = set(self.model.values())
        if "quarter_car" in models:
            _stiffer(err, "quarter_car.axle_hop_hz", q.axle_mass_kg, q.axle_hop_hz, q.mass_kg, q.body_hz, 1.0,
                     "the axle hop needs m_a (2π f_hop)² > k = m (2π f_body)²")
        if "two_axle" in models and True in t.tyres.values():
            _stiffer(err, "two_axle.axle_hop_hz", t.axle_mass_kg, t.axle_hop_hz, t.mass_kg, t.body_hz, 0.5,
                     "the axle hop needs m_a (2π f_hop)² > k = (m/2) (2π f_body)²")
        if "railcar_10dof" in models:
            _stiffer(err, "railcar_10dof.bogie_hz", r.bogie_mass_kg, r.bogie_hz, r.mass_kg, r.body_hz, 0.5,
                     "the bogie bounce needs m_b (2π f_bogie)² > k2 = (m/2) (2π f_body)²")


def _stiffer(err: Err, key: str, m_low: Dist, f_low: Dist, m_high: Dist, f_high: Dist, share: float,
             reason: str) -> None:
    supports = [d.support() for d in (m_low, f_low, m_high, f_high)]
    s = [x for x in supports if x is not None]
    if len(s) < len(supports):  # a distribution of strings or booleans
        return
    lhs = s[0][0] * s[1][0] ** 2
    rhs = share * s[2][1] * s[3][1] ** 2
    if not lhs > _KT_MARGIN * rhs:
        err(key, f"{reason} for every draw; the ranges allow {lhs:.4g} <= {rhs:.4g} (×(2π)²): raise the lower "
            "axle/bogie mass or frequency, or lower the upper body mass or frequency")


@dataclass(frozen=True)
class MotionSpec:
    speed_mps: Dist = param(_u(10.0, 30.0), doc="speed, m/s")

    def _validate(self, err: Err) -> None:
        _check(err, "speed_mps", self.speed_mps, lo=0.0, lo_open=True)


@dataclass(frozen=True)
class TrackSpec:
    profile: Dist = param(const("iso8608"), doc="smooth | iso8608")
    track_class: Dist = param(Dist(choice=("A", "B", "C")), doc="ISO 8608 class A–H")
    approach_m: Dist = param(const(50.0))
    exit_m: Dist = param(const(20.0))

    def _validate(self, err: Err) -> None:
        _check(err, "profile", self.profile, allowed=("smooth", "iso8608"))
        _check(err, "class", self.track_class, allowed=tuple("ABCDEFGH"))
        _check(err, "approach_m", self.approach_m, lo=0.0)
        _check(err, "exit_m", self.exit_m, lo=0.0)


@dataclass(frozen=True)
class PassesSpec:
    count: Dist = param(const(10), doc="passes per scenario")
    speed_spread_mps: Dist = param(_u(0.1, 0.5))
    mass_spread: Dist = param(_u(0.0, 0.05))
    temperature_c: Dist = param(_u(0.0, 25.0))
    temperature_spread_c: Dist = param(_u(2.0, 6.0))
    free_vibration_s: Dist = param(const(1.0), doc="solver.free_vibration_s")

    def _validate(self, err: Err) -> None:
        _check(err, "count", self.count, lo=1, integer=True)
        _check(err, "speed_spread_mps", self.speed_spread_mps, lo=0.0)
        _check(err, "mass_spread", self.mass_spread, lo=0.0, hi=1.0, hi_open=True)
        _check(err, "temperature_c", self.temperature_c)
        _check(err, "temperature_spread_c", self.temperature_spread_c, lo=0.0)
        _check(err, "free_vibration_s", self.free_vibration_s, lo=0.0)


@dataclass(frozen=True)
class SensorsSpec:
    """Train-mounted body/axle accelerometers on every vehicle; bridge accelerometers at each mid-span and
    rotation sensors at fractions of each span."""

    fs_hz: Dist = param(const(500.0))
    vehicle_snr_db: Dist | None = param(None, doc="noise of the vehicle sensors, dB; omit for none")
    bridge_snr_db: Dist | None = param(None, doc="noise of the bridge sensors, dB; omit for none")
    body: bool = param(True, doc="a body accelerometer on every vehicle")
    axles: bool = param(True, doc="an accelerometer on every axle of every vehicle")
    midspan_acceleration: bool = param(True, doc="a bridge accelerometer at each mid-span")
    midspan_displacement: bool = param(False, doc="a bridge displacement sensor at each mid-span")
    rotation_at: tuple[float, ...] = param((0.0, 0.25, 0.5, 0.75, 1.0), ge=0.0, le=1.0,
                                           doc="rotation sensors at these fractions of each span")

    def _validate(self, err: Err) -> None:
        _check(err, "fs_hz", self.fs_hz, lo=0.0, lo_open=True)
        _check(err, "vehicle_snr_db", self.vehicle_snr_db)
        _check(err, "bridge_snr_db", self.bridge_snr_db)


@dataclass(frozen=True)
class DamageSpec:
    """One stiffness-loss zone in one span, drawn with ``probability``; its centre at ``position`` × span from
    the span start (the zone is shifted to stay inside the span)."""

    probability: float = param(1.0, ge=0.0, le=1.0, doc="share of damaged scenarios")
    position: Dist = param(_u(0.2, 0.8), doc="zone centre as a fraction of the span")
    length_ratio: Dist = param(const(0.08), doc="zone length as a fraction of the span")
    severity: Dist = param(const(0.2), doc="D = ΔE/E")
    onset_pass: Dist | None = param(None, doc="bridge.damage[].onset_pass (omit: damaged from the first pass)")
    growth_per_pass: Dist | None = param(None, doc="bridge.damage[].growth_per_pass (omit: none)")

    def _validate(self, err: Err) -> None:
        _check(err, "position", self.position, lo=0.0, hi=1.0)
        _check(err, "length_ratio", self.length_ratio, lo=0.0, hi=1.0, lo_open=True)
        _check(err, "severity", self.severity, lo=0.0, hi=1.0, hi_open=True)
        _check(err, "onset_pass", self.onset_pass, lo=0, integer=True)
        _check(err, "growth_per_pass", self.growth_per_pass, lo=0.0, hi=1.0, hi_open=True)


@dataclass(frozen=True)
class PopulationSpec:
    """A whole population spec file."""

    bridge: BridgeSpec
    name: str = param("population", doc="scenario names start with it")
    prefix: str = param("scenario", doc="file names, site and bridge ids start with it (letters, digits, _ -)")
    vehicles: VehiclesSpec = param(default_factory=VehiclesSpec)
    motion: MotionSpec = param(default_factory=MotionSpec)
    track: TrackSpec = param(default_factory=TrackSpec)
    passes: PassesSpec = param(default_factory=PassesSpec)
    sensors: SensorsSpec = param(default_factory=SensorsSpec)
    damage: DamageSpec = param(default_factory=DamageSpec)
    template: dict[str, Any] = field(default_factory=dict, metadata={
        "doc": "scenario tables copied into every scenario unchanged (e.g. [template.measurement])"})
    vary: dict[str, Dist] = field(default_factory=dict, metadata={
        "doc": "dotted scenario keys set from a distribution (e.g. \"measurement.x\" = {uniform = [0, 1]})"})

    def _validate(self, err: Err) -> None:
        if not _TOPIC_SAFE.fullmatch(self.prefix):
            err("prefix", f"only letters, digits, '_' and '-' (it goes into topics), got {self.prefix!r}")
        for key in self.vary:
            if not all(_TOPIC_SAFE.fullmatch(p) for p in key.split(".")):
                err(f"vary.{key}", "expected a dotted key of scenario table names, e.g. measurement.gnss_sigma_m")


def load_population_spec(path: str | Path) -> PopulationSpec:
    """Load and validate a population spec.

    Raises
    ------
    shm.config.ConfigError
        Naming the file, the key (``bridge.span_m.uniform`` …) and the problem.
    """
    data = load_toml(path)
    track = data.get("track")
    if isinstance(track, dict) and "class" in track:  # `class` is a Python keyword, as in scenario files
        track = {("track_class" if k == "class" else k): v for k, v in track.items()}
        data = {**data, "track": track}
    try:
        return bind(PopulationSpec, wrap_constants(PopulationSpec, data), file=str(path))
    except ConfigError as exc:
        key = exc.key.replace("track.track_class", "track.class", 1).replace(".value", "")
        raise ConfigError(exc.file, key, exc.reason) from None
