"""Scenario populations: scenario files drawn from the distributions of a population spec.

Each scenario ``i`` of a population with seed ``S`` draws from its own generators,
``default_rng(SeedSequence(S, spawn_key=(i, k)))`` with one ``k`` per spec table (bridge, vehicles, motion,
track, passes, sensors, damage, vary), so scenario ``i`` does not depend on the count, and changing one
table's distributions does not change what the other tables draw.

Bridge: the spans are drawn, then ``f1`` inside the EN 1991-2 Figure 6.10 band of the longest span ``L``
(intersected with ``f1_range_hz``; ``band_position`` places it on a log scale from the lower to the upper
limit), then the mass per metre; ``EI`` follows from the simply supported span's first frequency, and ``I``
from ``E``. For a continuous beam of several spans ``EI`` is then rescaled by one eigen-solution of the
finite-element model, so that its first frequency is ``f1`` too. ``f1`` is that of the healthy bridge at the
reference temperature.

Glossary
--------
``f1 = (π / (2 L²)) sqrt(EI / m)``   first bending frequency of a simply supported span, Hz
``EI``                              bending stiffness, N·m²; ``m`` mass per metre, kg/m
``ω = 2π f``                        vehicle frequencies (body, axle hop, bogie) give the spring stiffnesses

References
----------
.. [1] EN 1991-2:2003, 6.4.4 (Figure 6.10, limits of the first natural frequency) and 6.4.6.3.1 (Table 6.6,
   damping).
.. [2] Clough, R. W., Penzien, J. (2003). *Dynamics of Structures*, 3rd ed., §18 (beam frequencies).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from simulator.population_spec import PopulationSpec

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["INDEX_FILE", "MAX_COUNT", "SPEC_COPY", "Draw", "PopulationError", "Written", "draw_population",
           "draw_scenario", "f1_band_hz", "file_name", "index_table", "sample_scenarios",
           "write_population"]

MAX_COUNT = 100_000
"""Largest population (a typo such as --count 1e9 is caught before any file is written)."""

_SIG = 6
"""Drawn values are rounded to this many significant digits (files stay readable; derived values use them)."""

_SECTIONS = ("bridge", "vehicles", "motion", "track", "passes", "sensors", "damage", "vary")


class PopulationError(ValueError):
    """A draw cannot be written, e.g. ``key`` of ``[template]`` or ``[vary]`` collides with a drawn key."""

    def __init__(self, key: str, reason: str) -> None:
        self.key = key
        self.reason = reason
        super().__init__(f"{key}: {reason}")


@dataclass(frozen=True)
class Draw:
    """One drawn scenario.

    Attributes
    ----------
    index
        Position in the population.
    scenario
        The scenario file's content (what :func:`simulator.toml_write.dumps` writes).
    summary
        Key drawn parameters for the index table (one row).
    """

    index: int
    scenario: dict[str, Any]
    summary: dict[str, Any]


def _sig(x: float) -> float:
    return float(f"{x:.{_SIG}g}")


def f1_band_hz(span_m: float, f1_range_hz: tuple[float, float], margin: float = 0.0) -> tuple[float, float]:
    """The EN 1991-2 Figure 6.10 band of ``span_m``, widened by ``margin`` and intersected with ``f1_range_hz``.

    Raises
    ------
    ValueError
        When the band and the range do not overlap, or the span lies outside [4, 100] m.
    """
    from simulator.eurocode import frequency_limits_hz

    lim = frequency_limits_hz(span_m)
    lo = max(lim.lower_hz * (1.0 - margin), f1_range_hz[0])
    hi = min(lim.upper_hz * (1.0 + margin), f1_range_hz[1])
    if not lo < hi:
        raise ValueError(f"for a {span_m:g} m span the Figure 6.10 band [{lim.lower_hz:.3g}, {lim.upper_hz:.3g}] Hz "
                         f"does not meet f1_range_hz {list(f1_range_hz)}")
    return lo, hi


def _rng(seed: int, index: int, section: str) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index, _SECTIONS.index(section))))


def _fe_f1_hz(bridge: dict[str, Any]) -> float:
    from shm.config import bind
    from simulator.bridge import build_bridge
    from simulator.scenario import BridgeConfig

    cfg = bind(BridgeConfig, {k: v for k, v in bridge.items() if k != "damage"}, file="<population>")
    return float(build_bridge(cfg).freqs_hz[0])


def _bridge(spec: PopulationSpec, rng: np.random.Generator, bridge_id: str) -> tuple[dict[str, Any], dict[str, Any]]:
    from simulator.eurocode import frequency_limits_hz, min_damping_ratio

    b = spec.bridge
    n = int(b.spans.draw(rng))
    equal = bool(b.equal_spans.draw(rng))
    first = _sig(b.span_m.draw(rng))
    others = [_sig(b.span_m.draw(rng)) for _ in range(n - 1)]
    spans = [first] * n if equal else [first, *others]
    continuous = bool(b.continuous.draw(rng)) and n > 1
    length = max(spans)
    lo, hi = f1_band_hz(length, b.f1_range_hz, b.band_margin)
    f1 = _sig(lo * (hi / lo) ** float(b.band_position.draw(rng)))
    mass = _sig(b.mass_per_m_kg.draw(rng))
    e_pa = _sig(b.E_pa.draw(rng))
    ei = mass * (2.0 * length**2 * f1 / math.pi) ** 2
    bridge_type = b.bridge_type.draw(rng)
    zeta = _sig(float(b.damping_factor.draw(rng)) * min_damping_ratio(length, bridge_type))
    kappa = _sig(b.temperature_coefficient_per_c.draw(rng))
    out: dict[str, Any] = {"bridge_id": bridge_id, "spans_m": spans, "continuous": continuous, "E_pa": e_pa,
                           "I_m4": _sig(ei / e_pa), "mass_per_m_kg": mass, "elements_per_span": b.elements_per_span,
                           "damping_ratio": zeta, "bridge_type": bridge_type, "temperature_coefficient_per_c": kappa}
    if b.modes is not None:
        out["modes"] = b.modes
    if continuous and len(set(spans)) > 1:
        # continuity stiffens unequal spans: f ∝ sqrt(EI) with rigid supports, so one solution rescales exactly
        out["I_m4"] = _sig(out["I_m4"] * (f1 / _fe_f1_hz(out)) ** 2)
    lim = frequency_limits_hz(length)
    summary = {"n_spans": n, "spans_m": ";".join(f"{s:g}" for s in spans), "continuous": continuous,
               "band_span_m": length, "f1_hz": f1, "band_lower_hz": _sig(lim.lower_hz),
               "band_upper_hz": _sig(lim.upper_hz), "mass_per_m_kg": mass,
               "EI_nm2": _sig(out["I_m4"] * e_pa), "damping_ratio": zeta, "bridge_type": bridge_type}
    return out, summary


def _vehicle(spec: PopulationSpec, rng: np.random.Generator) -> tuple[dict[str, Any], float, dict[str, Any]]:
    """One vehicle's keys (without ``x0_m``), its axle extent (first to last axle, m) and summary values."""
    model = spec.vehicles.model.draw(rng)
    p = getattr(spec.vehicles, model)
    d: dict[str, Any] = {}
    for name, dist in vars(p).items():
        value = dist.draw(rng)
        d[name] = value if isinstance(value, bool) else _sig(float(value))
    w_body = 2.0 * math.pi * d["body_hz"]
    m = d["mass_kg"]
    v: dict[str, Any] = {"model": model, "mass_kg": m}
    hop = math.nan
    extent = 0.0
    if model == "sprung_mass":
        k = m * w_body**2
        v.update(stiffness_n_per_m=_sig(k), damping_ns_per_m=_sig(2.0 * d["damping_ratio"] * math.sqrt(k * m)))
    elif model == "quarter_car":
        k, ma = m * w_body**2, d["axle_mass_kg"]
        hop = d["axle_hop_hz"]
        kt = ma * (2.0 * math.pi * hop) ** 2 - k
        v.update(stiffness_n_per_m=_sig(k), damping_ns_per_m=_sig(2.0 * d["damping_ratio"] * math.sqrt(k * m)),
                 axle_mass_kg=ma, tyre_stiffness_n_per_m=_sig(kt),
                 tyre_damping_ns_per_m=_sig(2.0 * d["tyre_damping_ratio"] * math.sqrt(kt * ma)))
    elif model == "two_axle":
        s, ma = d["axle_spacing_m"], d["axle_mass_kg"]
        k = 0.5 * m * w_body**2
        extent = s
        v.update(pitch_inertia_kgm2=_sig(m * (d["gyration_ratio"] * s) ** 2), axle_mass_kg=ma,
                 stiffness_n_per_m=_sig(k), damping_ns_per_m=_sig(2.0 * d["damping_ratio"] * math.sqrt(0.5 * k * m)),
                 axle_spacing_m=s)
        if d["tyres"]:
            hop = d["axle_hop_hz"]
            kt = ma * (2.0 * math.pi * hop) ** 2 - k
            v.update(tyre_stiffness_n_per_m=_sig(kt),
                     tyre_damping_ns_per_m=_sig(2.0 * d["tyre_damping_ratio"] * math.sqrt(kt * ma)))
    else:
        bs, wb, mb = d["bogie_spacing_m"], d["wheelbase_m"], d["bogie_mass_kg"]
        k2 = 0.5 * m * w_body**2
        hop = d["bogie_hz"]
        k1 = 0.5 * (mb * (2.0 * math.pi * hop) ** 2 - k2)
        extent = bs + wb
        v.update(pitch_inertia_kgm2=_sig(m * (d["body_gyration_ratio"] * bs) ** 2), bogie_mass_kg=mb,
                 bogie_pitch_inertia_kgm2=_sig(mb * (d["bogie_gyration_ratio"] * wb) ** 2),
                 wheelset_mass_kg=d["wheelset_mass_kg"], primary_stiffness_n_per_m=_sig(k1),
                 primary_damping_ns_per_m=_sig(2.0 * d["primary_damping_ratio"] * math.sqrt(0.5 * k1 * mb)),
                 secondary_stiffness_n_per_m=_sig(k2),
                 secondary_damping_ns_per_m=_sig(2.0 * d["secondary_damping_ratio"] * math.sqrt(0.5 * k2 * m)),
                 bogie_spacing_m=bs, wheelbase_m=wb)
    return v, extent, {"model": model, "vehicle_mass_kg": m, "body_hz": d["body_hz"], "axle_hz": hop}


_AXLES = {"sprung_mass": 1, "quarter_car": 1, "two_axle": 2, "railcar_10dof": 4}


def _sensors(spec: PopulationSpec, rng: np.random.Generator, spans: list[float], model: str,
             n_vehicles: int) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    s = spec.sensors
    fs = float(s.fs_hz.draw(rng))
    snr_v = None if s.vehicle_snr_db is None else _sig(s.vehicle_snr_db.draw(rng))
    snr_b = None if s.bridge_snr_db is None else _sig(s.bridge_snr_db.draw(rng))

    def sensor(name: str, **kw: Any) -> dict[str, Any]:
        out = {"name": name, **kw, "fs_hz": fs}
        snr = snr_v if kw["on"] == "vehicle" else snr_b
        if snr is not None:
            out["snr_db"] = snr
        return out

    out = []
    for k in range(n_vehicles):
        dofs = (["body"] if s.body else []) + ([f"axle{a + 1}" for a in range(_AXLES[model])] if s.axles else [])
        for dof in dofs:
            out.append(sensor(f"v{k + 1}_{dof}_acc", on="vehicle", vehicle=k, dof=dof, quantity="acceleration"))
    start, total = 0.0, float(sum(spans))
    seen: set[float] = set()
    for j, span in enumerate(spans):
        mid = _sig(start + 0.5 * span)
        if s.midspan_acceleration:
            out.append(sensor(f"acc_s{j + 1}_mid", on="bridge", quantity="acceleration", x_m=mid))
        if s.midspan_displacement:
            out.append(sensor(f"disp_s{j + 1}_mid", on="bridge", quantity="displacement", x_m=mid))
        for frac in s.rotation_at:
            x = min(_sig(start + frac * span), total)  # rounding must not push a sensor off the bridge
            if x not in seen:  # a pier shared by two spans gets one sensor
                seen.add(x)
                out.append(sensor(f"rot_s{j + 1}_{round(100 * frac):03d}", on="bridge", quantity="rotation",
                                  x_m=x))
        start += span
    return out, {"fs_hz": fs, "vehicle_snr_db": snr_v, "bridge_snr_db": snr_b}


def _damage(spec: PopulationSpec, rng: np.random.Generator, spans: list[float]) -> tuple[list[dict[str, Any]],
                                                                                           dict[str, Any]]:
    d = spec.damage
    damaged = bool(rng.uniform() < d.probability)
    j = int(rng.integers(len(spans)))
    centre, ratio, severity = (float(x.draw(rng)) for x in (d.position, d.length_ratio, d.severity))
    onset = None if d.onset_pass is None else int(d.onset_pass.draw(rng))
    growth = None if d.growth_per_pass is None else _sig(d.growth_per_pass.draw(rng))
    none = {"damaged": False, "damage_span": None, "damage_x0_m": None, "damage_x1_m": None, "severity": None,
            "onset_pass": None}
    if not damaged or severity == 0.0:
        return [], none
    span, start = spans[j], float(sum(spans[:j]))
    length = ratio * span
    x0 = min(max(centre * span - 0.5 * length, 0.0), span - length)  # shifted to stay inside the span
    zone: dict[str, Any] = {"x_start_m": _sig(start + x0), "x_end_m": min(_sig(start + x0 + length), start + span),
                            "severity": _sig(severity)}
    if onset is not None:
        zone["onset_pass"] = onset
    if growth is not None:
        zone["growth_per_pass"] = growth
    return [zone], {"damaged": True, "damage_span": j + 1, "damage_x0_m": zone["x_start_m"],
                    "damage_x1_m": zone["x_end_m"], "severity": zone["severity"], "onset_pass": onset}


def _merge(base: dict[str, Any], extra: dict[str, Any], path: str) -> None:
    for k, v in extra.items():
        key = f"{path}.{k}" if path else k
        if k in base and isinstance(base[k], dict) and isinstance(v, dict):
            _merge(base[k], v, key)
        elif k in base:
            raise PopulationError(f"template.{key}", "the sampler draws this key; give a distribution in the spec "
                                  "table instead")
        else:
            base[k] = v


def _set_dotted(target: dict[str, Any], drawn: dict[str, Any], key: str, value: Any) -> None:
    parts = key.split(".")
    node, mine = target, drawn
    for p in parts[:-1]:
        if not isinstance(node.setdefault(p, {}), dict):
            raise PopulationError(f"vary.{key}", f"{p!r} is not a table in the scenario")
        node = node[p]
        mine = mine.get(p, {}) if isinstance(mine, dict) else {}
    if isinstance(mine, dict) and parts[-1] in mine:
        raise PopulationError(f"vary.{key}", "the sampler draws this key; give a distribution in its spec table")
    node[parts[-1]] = value


def draw_scenario(spec: PopulationSpec, *, seed: int, index: int) -> Draw:
    """Scenario ``index`` of the population ``(spec, seed)``.

    Raises
    ------
    PopulationError
        When ``[template]`` or ``[vary]`` sets a key the sampler draws.
    """
    if not (isinstance(seed, int) and seed >= 0):
        raise ValueError(f"seed={seed!r} must be an integer >= 0")
    tag = f"{spec.prefix}_s{seed}_{index:05d}"
    bridge, summary = _bridge(spec, _rng(seed, index, "bridge"), tag)
    rv = _rng(seed, index, "vehicles")
    n_veh = int(spec.vehicles.count.draw(rv))
    vehicle, extent, vsum = _vehicle(spec, rv)
    spacing = _sig(spec.vehicles.spacing_m.draw(rv))
    rt = _rng(seed, index, "track")
    track = {"profile": spec.track.profile.draw(rt), "class": spec.track.track_class.draw(rt),
             "seed": int(rt.integers(2**31)), "approach_m": _sig(spec.track.approach_m.draw(rt)),
             "exit_m": _sig(spec.track.exit_m.draw(rt))}
    x0 = -track["approach_m"]
    vehicles = []
    for _ in range(n_veh):  # identical vehicles in line behind the first
        vehicles.append({**vehicle, "x0_m": _sig(x0)})
        x0 -= extent + spacing
    speed = _sig(spec.motion.speed_mps.draw(_rng(seed, index, "motion")))
    rp, ps = _rng(seed, index, "passes"), spec.passes
    passes = {"count": int(ps.count.draw(rp)), "speed_spread_mps": _sig(ps.speed_spread_mps.draw(rp)),
              "mass_spread": _sig(ps.mass_spread.draw(rp)), "temperature_c": _sig(ps.temperature_c.draw(rp)),
              "temperature_spread_c": _sig(ps.temperature_spread_c.draw(rp)), "seed": int(rp.integers(2**31))}
    free_s = _sig(ps.free_vibration_s.draw(rp))
    sensors, ssum = _sensors(spec, _rng(seed, index, "sensors"), bridge["spans_m"], vehicle["model"], n_veh)
    damage, dsum = _damage(spec, _rng(seed, index, "damage"), bridge["spans_m"])
    if damage:
        bridge["damage"] = damage
    scenario: dict[str, Any] = {"name": f"{spec.name} seed {seed} #{index}", "site": f"{spec.prefix}_s{seed}",
                                "bridge": bridge, "vehicles": vehicles, "motion": {"speed_mps": speed},
                                "track": track, "solver": {"free_vibration_s": free_s}, "passes": passes,
                                "sensors": sensors}
    drawn = {k: (dict(v) if isinstance(v, dict) else v) for k, v in scenario.items()}
    _merge(scenario, _deep_copy(spec.template), "")
    rvary = _rng(seed, index, "vary")
    varied = {}
    for key, dist in spec.vary.items():
        value = dist.draw(rvary)
        value = _sig(value) if isinstance(value, float) else value
        _set_dotted(scenario, drawn, key, value)
        varied[f"vary:{key}"] = value
    summary = {"name": scenario["name"], "bridge_id": tag, **summary, **vsum, "vehicles": n_veh,
               "spacing_m": spacing, "speed_mps": speed, "speed_spread_mps": passes["speed_spread_mps"],
               "mass_spread": passes["mass_spread"], "track_profile": track["profile"], "track_class": track["class"],
               "passes": passes["count"], **ssum, **dsum, **varied}
    return Draw(index=index, scenario=scenario, summary=summary)


def _deep_copy(d: Any) -> Any:
    if isinstance(d, dict):
        return {k: _deep_copy(v) for k, v in d.items()}
    if isinstance(d, list):
        return [_deep_copy(v) for v in d]
    return d


def sample_scenarios(spec: PopulationSpec, count: int, seed: int) -> list[dict[str, Any]]:
    """``count`` scenario dictionaries drawn from ``spec`` with ``seed`` (scenario ``i`` independent of ``count``).

    Raises
    ------
    ValueError
        For a count outside ``1 … MAX_COUNT`` or a negative seed; :class:`PopulationError` for key collisions.
    """
    return [d.scenario for d in draw_population(spec, count=count, seed=seed)]


def draw_population(spec: PopulationSpec, *, count: int, seed: int) -> list[Draw]:
    """The :class:`Draw` of every scenario (scenario and index row)."""
    if not (isinstance(count, int) and 1 <= count <= MAX_COUNT):
        raise ValueError(f"count={count!r} must be an integer in 1…{MAX_COUNT}")
    return [draw_scenario(spec, seed=seed, index=i) for i in range(count)]


INDEX_FILE = "index.csv"
SPEC_COPY = "spec.toml"


@dataclass(frozen=True)
class Written:
    """What :func:`write_population` wrote: the scenario files, the index and the stale files it removed."""

    files: tuple[Path, ...]
    index: Path
    removed: tuple[Path, ...]


def file_name(spec: PopulationSpec, index: int) -> str:
    """``<prefix>_<index:05d>.toml``."""
    return f"{spec.prefix}_{index:05d}.toml"


def index_table(spec: PopulationSpec, draws: list[Draw]) -> pd.DataFrame:
    """One row per draw: ``file`` then the draw's summary (spans, f1_hz, model, speed, damage, …)."""
    import pandas as pd

    return pd.DataFrame([{"file": file_name(spec, d.index), **d.summary} for d in draws])


def _previous_files(out: Path) -> set[str]:
    import pandas as pd

    index = out / INDEX_FILE
    if not index.is_file():
        return set()
    try:
        return set(pd.read_csv(index, usecols=["file"])["file"].astype(str))
    except (ValueError, OSError, pd.errors.ParserError):
        return set()


def write_population(spec: PopulationSpec, draws: list[Draw], out: str | Path, *, header: str = "",
                     spec_text: str | None = None) -> Written:
    """Write one TOML per draw, ``index.csv`` and a copy of the spec (``spec.toml``) into the folder ``out``.

    Rerunning into the same folder overwrites the population's files; scenario files listed in a previous
    ``index.csv`` that the new population does not have are removed (so a smaller ``count`` leaves no stale
    scenarios). Other files are left alone.

    Raises
    ------
    FileExistsError
        Before writing anything, when a scenario file would overwrite a TOML file that no previous
        ``index.csv`` in ``out`` lists (a file this function did not write).
    """
    from simulator.toml_write import dumps

    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    previous = _previous_files(folder)
    names = [file_name(spec, d.index) for d in draws]
    foreign = [n for n in names if (folder / n).exists() and n not in previous]
    if foreign:
        raise FileExistsError(f"{folder / foreign[0]} exists and is not listed in {folder / INDEX_FILE} (not a "
                              "file of a previous population): refusing to overwrite it")
    files = []
    for name, d in zip(names, draws, strict=True):
        path = folder / name
        path.write_text(dumps(d.scenario, header=header), encoding="utf-8")
        files.append(path)
    removed = []
    for stale in sorted(previous - set(names)):
        p = folder / stale
        if p.suffix == ".toml" and p.parent == folder and p.is_file():
            p.unlink()
            removed.append(p)
    if spec_text is not None:
        lines = "".join(f"# {h}\n" for h in header.splitlines())
        (folder / SPEC_COPY).write_text(lines + spec_text, encoding="utf-8")
    index = folder / INDEX_FILE
    index_table(spec, draws).to_csv(index, index=False)
    return Written(files=tuple(files), index=index, removed=tuple(removed))
