"""Speed sweep of a double TGV over the three-span viaduct (seed document 002, Jorge et al. 2014).

For every speed from ``--v-min-kmh`` to ``--v-max-kmh`` in steps of ``--step-kmh`` the double TGV
(``configs/trains/double_tgv.toml``: power cars as 10-DOF cars, the trailers as articulated rakes on shared
bogies) crosses ``configs/bridges/viaduct_16_5_21_21.toml`` once on smooth track, and the script records,
per span, the peak deck acceleration (EN 1990 A2.4.4.2.1(4) band: zero-phase low-pass at the
:func:`simulator.sweep.en_acceleration_cutoff_hz` frequency, as :func:`simulator.sweep.run_sweep` does; and
unfiltered), at ``--points-per-span`` points of each span, the peak car-body acceleration over every
trailer body (at the body's centre of gravity) and, with passenger seats on every trailer body (coupled
seat DOFs, :mod:`simulator.vehicles.seats`; ``--seat-offsets-m`` ahead of each body's centre, assumed seat
data ``--seat-mass-kg``, ``--seat-hz``, ``--seat-damping-ratio``), the peak acceleration of the floor under
the seats (EN 1990's b_v) and at the passengers, with their EN 1990 Table A2.9 levels. The preset series is
also swept on a rough track (``--track-profile``, seed 1; ``--no-rough-sweep`` skips it), and passes at
``--comfort-speed-kmh`` on both tracks give the comfort figures, again with the seat frequencies of
``--alt-seat-hz`` (the seat data are assumed, so their effect is shown). ``--no-seats`` runs the train as
the preset has it.

Jorge et al. (2014) report, for 140–460 km/h at 5 km/h, resonance peaks of the maximum deck acceleration
near 320 km/h on the 16.5 m span and near 430 km/h on the 21 m spans, and a passenger acceleration close to
0.7 m/s² at 430 km/h with track irregularities. The resonance speeds of a train of regularly spaced
axle groups at spacing D over a span of first frequency f1 are v_i = f1 D / i (i = 1, 2, …; Frýba 1996);
the table lists them for D = 18.7 m (the trailers' pivot spacing) beside the peaks found.

The seat data are assumed: Jorge et al. (2014) model the seat and passenger as a one-DOF mass–spring–damper on
the car bodies, at three positions, without giving its data.

Writes a markdown table (``--out-md``) and a figure (``--out-png``) stamped with the command line, the
machine and the date. Run with ``OPENBLAS_NUM_THREADS=1 nice``; the time per pass grows as the speed falls
(a longer time on the bridge), from about 2 s at 460 km/h on a 2-core machine.

References
----------
.. [1] Jorge, P., Neves, S., Calçada, R., Delgado, R. (2014). Dynamic behaviour of a railway viaduct with a
   precast deck under traffic loads. Bauhaus Summer School in Forecast Engineering, Weimar.
.. [2] Frýba, L. (1996). *Dynamics of Railway Bridges*. Thomas Telford.
.. [3] EN 1990:2002/A1:2005, A2.4.4.2.1 (deck accelerations) and A2.4.4.3 (passenger comfort).
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import math
import platform
import re
import shlex
import sys
import tempfile
import time
import tomllib
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _machine import cpu_model  # noqa: E402

from simulator.comfort import seat_comfort  # noqa: E402
from simulator.scenario import Scenario, SensorConfig, load_scenario  # noqa: E402
from simulator.toml_write import dumps  # noqa: E402

KMH_PER_MPS = 3.6
PIVOT_SPACING_M = 18.7
"""Pivot spacing of the TGV trailers (configs/trains/tgv.toml), the train's characteristic length, m."""
SENSOR_FS_HZ = 1000.0
PAPER = {"span1_kmh": 320.0, "span23_kmh": 430.0, "passenger_mps2": 0.7}
"""What Jorge et al. (2014) report (Figure 11 and Figure 15 text)."""
_FORCE = re.compile(r"contact force (\S+) N < 0")
SEAT_MASS_KG, SEAT_HZ, SEAT_DAMPING_RATIO = 80.0, 5.0, 0.25
"""ASSUMED seat data (passenger with the moving part of the seat; fixed-base frequency and damping ratio):
the middle of 75–80 kg, 4–6 Hz and 0.2–0.3; the seed document gives none."""
SEAT_OFFSETS_M = (7.0, 0.0, -7.0)
"""ASSUMED seat positions ahead of each trailer body's centre: front, middle and rear of the saloon (the seed
document has seats at three positions of each car without giving them)."""


@dataclass(frozen=True)
class PassPeaks:
    """Peaks of one pass."""

    speed_kmh: float
    deck_filtered_mps2: tuple[float, ...]
    deck_raw_mps2: tuple[float, ...]
    body_mps2: float
    min_contact_n: float | None
    seconds: float
    floor_mps2: float = math.nan
    passenger_mps2: float = math.nan
    floor_at: tuple[int, int] = (-1, -1)
    passenger_at: tuple[int, int] = (-1, -1)
    by_position: tuple[tuple[float, float], ...] = ()
    """(floor, passenger) peaks per seat position along the bodies (over every body)."""


def base_scenario(train: Path, bridge: Path, tmp: Path, *, track: str = "smooth",
                  damping_ratio: float | None = None) -> Scenario:
    """The sweep's scenario without sensors (speed set per pass); written to ``tmp`` and loaded, so that the
    presets resolve and every key is validated."""
    own_bridge = [] if damping_ratio is None else ["[bridge]", f"damping_ratio = {damping_ratio}"]
    lines = ['name = "double TGV over the viaduct (tgv_sweep.py)"', f'bridge_preset = "{bridge}"',
             f'train = "{train}"', *own_bridge, "[motion]", "speed_mps = 100.0", "[track]", f'profile = "{track}"',
             "seed = 1", "approach_m = 30.0", "exit_m = 10.0", "[solver]", "free_vibration_s = 0.5"]
    path = tmp / f"tgv_sweep_{track}_{damping_ratio}.toml"
    path.write_text("\n".join(lines) + "\n")
    return load_scenario(path)


def train_with_seats(train: Path, tmp: Path, *, offsets_m: tuple[float, ...], mass_kg: float, frequency_hz: float,
                     damping_ratio: float) -> Path:
    """A copy of the train preset in ``tmp`` with a seat at each of ``offsets_m`` on every body of every
    articulated rake (``[[vehicles.seats]]``); seat K of a rake is body ``(K − 1) // len(offsets_m) + 1``."""
    data = tomllib.loads(train.read_text())
    for v in data["vehicles"]:
        if v.get("model") == "articulated":
            v["seats"] = [{"mass_kg": mass_kg, "frequency_hz": frequency_hz, "damping_ratio": damping_ratio,
                           "offset_ahead_m": o, "body": b + 1} for b in range(int(v["cars"])) for o in offsets_m]
    path = tmp / f"{train.stem}_seats_{frequency_hz:g}hz.toml"
    path.write_text(dumps(data, header=f"{train.name} with seats (benchmarks/tgv_sweep.py)"))
    return path


def with_sensors(sc: Scenario, points_per_span: int, rakes: tuple[tuple[int, int], ...], seats_per_body: int = 0
                 ) -> Scenario:
    """Deck accelerometers at ``points_per_span`` equally spaced interior points of every span, a car-body
    accelerometer on every body of every articulated rake ``(vehicle index, bodies)`` and, with
    ``seats_per_body``, accelerometers on the floor under every seat and on its passenger."""
    sensors = []
    x0 = 0.0
    for i, span in enumerate(sc.bridge.spans_m):
        for p in range(points_per_span):
            x = x0 + span * (p + 1) / (points_per_span + 1)
            sensors.append(SensorConfig(name=f"span{i + 1}_p{p + 1}", on="bridge", quantity="acceleration",
                                        x_m=x, fs_hz=SENSOR_FS_HZ))
        x0 += span
    for v, n in rakes:
        for b in range(n):
            sensors.append(SensorConfig(name=f"veh{v}_body{b + 1}", on="vehicle", vehicle=v, dof=f"body{b + 1}",
                                        quantity="acceleration", fs_hz=SENSOR_FS_HZ))
        for k in range(n * seats_per_body):
            for dof in (f"seat{k + 1}_floor", f"seat{k + 1}"):
                sensors.append(SensorConfig(name=f"veh{v}_{dof}", on="vehicle", vehicle=v, dof=dof,
                                            quantity="acceleration", fs_hz=SENSOR_FS_HZ))
    return dataclasses.replace(sc, sensors=tuple(sensors))


def run_pass(sc: Scenario, speed_kmh: float, *, cutoff_hz: float, seat_positions: int = 1) -> PassPeaks:
    """One pass at ``speed_kmh``: per-span peak deck accelerations (band-limited and raw), car-body peak, and the
    peaks under the seats and at the passengers (overall and per seat position, of ``seat_positions`` per body)."""
    from simulator.run import simulate_pass
    from simulator.sweep import ACC_FILTER_CORNER, ACC_FILTER_ORDER, edge_s, lowpass

    extra = edge_s(ACC_FILTER_CORNER * cutoff_hz)  # simulated beyond the window: the filter's end effects
    run = dataclasses.replace(sc, motion=dataclasses.replace(sc.motion, speed_mps=speed_kmh / KMH_PER_MPS),
                              solver=dataclasses.replace(sc.solver, free_vibration_s=sc.solver.free_vibration_s
                                                         + extra))
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        bundle = simulate_pass(run)
    seconds = time.perf_counter() - t0
    forces = [float(m.group(1)) for w in caught if (m := _FORCE.search(str(w.message)))]
    n_spans = len(sc.bridge.spans_m)
    filt, raw = [0.0] * n_spans, [0.0] * n_spans
    body = 0.0
    seat: dict[str, list[tuple[float, tuple[int, int]]]] = {"floor": [], "passenger": []}
    floors, passengers = [], []
    by_pos: dict[int, tuple[float, float]] = {}
    for s in sc.sensors:
        rec = bundle.record(s.name)
        keep = rec.samples.size - int(math.floor(extra * rec.fs_hz))
        if s.on == "bridge":
            i = int(s.name[4:s.name.index("_")]) - 1
            low = lowpass(rec.samples, rec.fs_hz, ACC_FILTER_CORNER * cutoff_hz, ACC_FILTER_ORDER)
            filt[i] = max(filt[i], float(np.max(np.abs(low[:keep]))))
            raw[i] = max(raw[i], float(np.max(np.abs(rec.samples[:keep]))))
        elif s.dof is not None and s.dof.startswith("seat"):
            kind = "floor" if s.dof.endswith("_floor") else "passenger"
            (floors if kind == "floor" else passengers).append(rec.samples[:keep])
            where = (s.vehicle, int(s.dof[4:].removesuffix("_floor")))
            peak = float(np.max(np.abs(rec.samples[:keep])))
            seat[kind].append((peak, where))
            pos = (where[1] - 1) % seat_positions
            f_p, p_p = by_pos.get(pos, (0.0, 0.0))
            by_pos[pos] = (max(f_p, peak), p_p) if kind == "floor" else (f_p, max(p_p, peak))
        else:
            body = max(body, float(np.max(np.abs(rec.samples[:keep]))))
    low = min(forces) if forces else None
    if not floors:
        return PassPeaks(speed_kmh, tuple(filt), tuple(raw), body, low, seconds)
    comfort = seat_comfort(np.stack(floors), np.stack(passengers))
    (_, f_where), (_, p_where) = max(seat["floor"]), max(seat["passenger"])
    return PassPeaks(speed_kmh, tuple(filt), tuple(raw), body, low, seconds, comfort.floor_peak_mps2,
                     comfort.passenger_peak_mps2, f_where, p_where, tuple(by_pos[k] for k in sorted(by_pos)))


def span_frequencies_hz(sc: Scenario) -> tuple[float, ...]:
    """First frequency of each simply supported span, (π / 2L²) √(EI / m), Hz."""
    b = sc.bridge
    return tuple(math.pi / (2 * L * L) * math.sqrt(b.E_pa * b.I_m4 / b.mass_per_m_kg) for L in b.spans_m)


def _peak_near(rows: list[PassPeaks], span: int, lo: float, hi: float) -> tuple[float, float]:
    inside = [r for r in rows if lo <= r.speed_kmh <= hi]
    if not inside:
        return math.nan, math.nan
    best = max(inside, key=lambda r: r.deck_filtered_mps2[span])
    return best.speed_kmh, best.deck_filtered_mps2[span]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--train", type=Path, default=ROOT / "configs" / "trains" / "double_tgv.toml")
    ap.add_argument("--bridge", type=Path, default=ROOT / "configs" / "bridges" / "viaduct_16_5_21_21.toml")
    ap.add_argument("--v-min-kmh", type=float, default=140.0)
    ap.add_argument("--v-max-kmh", type=float, default=460.0)
    ap.add_argument("--step-kmh", type=float, default=5.0, help="speed step (a coarser sweep runs faster)")
    ap.add_argument("--points-per-span", type=int, default=3, help="deck accelerometers per span (interior)")
    ap.add_argument("--damping-ratio", type=float, action="append", default=[],
                    help="also sweep with this bridge damping ratio (repeatable; the preset's is always swept)")
    ap.add_argument("--comfort-speed-kmh", type=float, default=430.0)
    ap.add_argument("--track-profile", default="german_low", help="track of the rough sweep and comfort passes")
    ap.add_argument("--no-rough-sweep", action="store_true", help="the rough track at the comfort speed only")
    ap.add_argument("--no-seats", action="store_true", help="the train as the preset has it (no passenger seats)")
    ap.add_argument("--seat-offsets-m", type=float, nargs="+", default=list(SEAT_OFFSETS_M),
                    help="seat positions ahead of each trailer body's centre, m")
    ap.add_argument("--seat-mass-kg", type=float, default=SEAT_MASS_KG)
    ap.add_argument("--seat-hz", type=float, default=SEAT_HZ)
    ap.add_argument("--seat-damping-ratio", type=float, default=SEAT_DAMPING_RATIO)
    ap.add_argument("--alt-seat-hz", type=float, nargs="*", default=[4.0, 6.0],
                    help="comfort passes with these seat frequencies too")
    ap.add_argument("--out-md", type=Path, default=ROOT / "docs" / "validation" / "tgv_sweep.md")
    ap.add_argument("--out-png", type=Path, default=ROOT / "docs" / "images" / "tgv_sweep.png")
    ap.add_argument("--no-progress", action="store_true")
    args = ap.parse_args(argv)
    if not args.step_kmh > 0 or args.v_max_kmh < args.v_min_kmh:
        ap.error("need --step-kmh > 0 and --v-max-kmh >= --v-min-kmh")
    from tqdm import tqdm

    from simulator.bridge import build_bridge
    from simulator.sweep import en_acceleration_cutoff_hz
    from simulator.trains import load_train

    n_speeds = int(math.floor((args.v_max_kmh - args.v_min_kmh) / args.step_kmh + 1e-9)) + 1
    speeds = [args.v_min_kmh + k * args.step_kmh for k in range(n_speeds)]
    preset = load_train(args.train)
    seq = list(preset.vehicles) * preset.repeat
    rakes = tuple((i, int(v.cars or 0)) for i, v in enumerate(seq) if v.model == "articulated")
    per_body = 0 if args.no_seats else len(args.seat_offsets_m)
    n_pos = max(per_body, 1)
    series: list[tuple[str, float | None]] = [("preset", None)] + [(f"ζ = {z:g}", z) for z in args.damping_ratio]
    alt_hz = [] if args.no_seats else [f for f in args.alt_seat_hz if f != args.seat_hz]
    n_passes = len(series) * len(speeds) + (0 if args.no_rough_sweep else len(speeds)) + 2 * (1 + len(alt_hz))
    started = datetime.datetime.now(datetime.UTC)
    t_start = time.perf_counter()
    results: dict[str, list[PassPeaks]] = {}
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)

        def train(seat_hz: float) -> Path:
            if args.no_seats:
                return args.train.resolve()
            return train_with_seats(args.train.resolve(), tmp, offsets_m=tuple(args.seat_offsets_m),
                                    mass_kg=args.seat_mass_kg, frequency_hz=seat_hz,
                                    damping_ratio=args.seat_damping_ratio)

        def scenario(seat_hz: float, *, track: str = "smooth", zeta: float | None = None) -> Scenario:
            return with_sensors(base_scenario(train(seat_hz), args.bridge.resolve(), tmp, track=track,
                                              damping_ratio=zeta), args.points_per_span, rakes, per_body)

        bar = tqdm(total=n_passes, desc="tgv sweep", unit="pass", file=sys.stderr, disable=args.no_progress)
        cutoff = 30.0
        zetas: dict[str, float] = {}
        for label, zeta in series:
            sc = scenario(args.seat_hz, zeta=zeta)
            bridge = build_bridge(sc.bridge)
            cutoff = en_acceleration_cutoff_hz(bridge.freqs_hz)
            zetas[label] = float(bridge.damping_ratio)
            rows = []
            for v in speeds:
                bar.set_postfix_str(f"{label}, {v:g} km/h")
                rows.append(run_pass(sc, v, cutoff_hz=cutoff, seat_positions=n_pos))
                bar.update()
            results[label] = rows
        rough_rows: list[PassPeaks] = []
        if not args.no_rough_sweep:
            rough_sc = scenario(args.seat_hz, track=args.track_profile)
            for v in speeds:
                bar.set_postfix_str(f"{args.track_profile}, {v:g} km/h")
                rough_rows.append(run_pass(rough_sc, v, cutoff_hz=cutoff, seat_positions=n_pos))
                bar.update()
        comfort: dict[tuple[str, float], PassPeaks] = {}
        for seat_hz in [args.seat_hz, *alt_hz]:
            for track in (args.track_profile, "smooth"):
                bar.set_postfix_str(f"comfort, {args.comfort_speed_kmh:g} km/h, {track}, seat {seat_hz:g} Hz")
                comfort[(track, seat_hz)] = run_pass(scenario(seat_hz, track=track), args.comfort_speed_kmh,
                                                     cutoff_hz=cutoff, seat_positions=n_pos)
                bar.update()
        bar.close()
        f1 = span_frequencies_hz(sc)
    wall = time.perf_counter() - t_start
    write_outputs(args, argv, speeds, results, rough_rows, zetas, f1, cutoff, comfort, started, wall, n_passes)
    return 0


def _seat_label(at: tuple[int, int], offsets_m: list[float]) -> str:
    """Seat K of vehicle v as the body and position that carry it."""
    v, k = at
    if k < 1:
        return "—"
    body, pos = divmod(k - 1, len(offsets_m))
    return f"vehicle {v} body {body + 1}, {offsets_m[pos]:+g} m"


def _level(a: float) -> str:
    from simulator.eurocode import comfort_level

    return comfort_level(a) if math.isfinite(a) else "—"


def write_outputs(args: argparse.Namespace, argv: list[str] | None, speeds: list[float],
                  results: dict[str, list[PassPeaks]], rough: list[PassPeaks], zetas: dict[str, float],
                  f1: tuple[float, ...], cutoff: float, comfort: dict[tuple[str, float], PassPeaks],
                  started: datetime.datetime, wall_s: float, n_passes: int) -> None:
    """The markdown table and the figure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cmd = "python benchmarks/tgv_sweep.py " + shlex.join(sys.argv[1:] if argv is None else argv)
    spans = len(f1)
    seats = not args.no_seats
    centre = args.seat_offsets_m.index(0.0) if seats and 0.0 in args.seat_offsets_m else None
    seat_text = (f"Passenger seats (coupled, `[[vehicles.seats]]`): {len(args.seat_offsets_m)} on every trailer body, "
                 f"{', '.join(f'{o:+g}' for o in args.seat_offsets_m)} m ahead of its centre; ASSUMED seat data "
                 f"{args.seat_mass_kg:g} kg, {args.seat_hz:g} Hz, ζ = {args.seat_damping_ratio:g} (the paper gives "
                 "none). Floor = the car body under a seat (EN 1990 A2.4.4.3's b_v, whose level is the code's); "
                 "passenger = the mass on the seat (the figure the paper reports); both unfiltered, maximum over "
                 "every seat.") if seats else "No passenger seats (`--no-seats`)."
    lines = ["# Double TGV over the three-span viaduct: deck acceleration against speed", "",
             f"Command: `OPENBLAS_NUM_THREADS=1 nice {cmd}`  ",
             f"Machine: {cpu_model()}, Python {platform.python_version()}, numpy {np.__version__}  ",
             f"Date: {started.strftime('%Y-%m-%d %H:%M UTC')}; {n_passes} passes in {wall_s:.0f} s", "",
             f"Train `{args.train.name}`, bridge `{args.bridge.name}` (spans in series), smooth track unless said, "
             f"direct coupling, FE bridge, default dt. Deck accelerations: maximum over {args.points_per_span} points "
             f"per span, band-limited to {cutoff:g} Hz (EN 1990 A2.4.4.2.1(4)); raw = unfiltered. Car body: "
             "maximum over every trailer body, at its centre of gravity, unfiltered. " + seat_text, "",
             "## Resonance peaks against Jorge et al. (2014)", "",
             "| series | bridge ζ | span | f1 (Hz) | v_i = f1·D/i, D = 18.7 m (km/h) | peak in 280–360 km/h | "
             "peak in 400–460 km/h | highest peak | paper |",
             "|---|---|---|---|---|---|---|---|---|"]
    for label, rows in results.items():
        for s in range(spans):
            vi = ", ".join(f"{f1[s] * PIVOT_SPACING_M / i * KMH_PER_MPS:.0f} (i={i})" for i in (1, 2, 3)
                           if args.v_min_kmh <= f1[s] * PIVOT_SPACING_M / i * KMH_PER_MPS <= args.v_max_kmh)
            a_v, a_a = _peak_near(rows, s, 280.0, 360.0)
            b_v, b_a = _peak_near(rows, s, 400.0, 460.0)
            top = max(rows, key=lambda r: r.deck_filtered_mps2[s])
            paper = f"peak near {PAPER['span1_kmh']:.0f} km/h" if s == 0 else \
                f"peak near {PAPER['span23_kmh']:.0f} km/h"
            lines.append(f"| {label} | {zetas[label]:.4g} | {s + 1} ({'16.5' if s == 0 else '21'} m) | {f1[s]:.2f} "
                         f"| {vi or '—'} | {a_a:.2f} m/s² at {a_v:g} | {b_a:.2f} m/s² at {b_v:g} | "
                         f"{top.deck_filtered_mps2[s]:.2f} m/s² at {top.speed_kmh:g} km/h | {paper} |")
    lines += ["", f"## Passenger comfort at {args.comfort_speed_kmh:g} km/h", "",
              "| track | seat f (Hz) | car body at CG (m/s²) | floor under the seats, b_v (m/s²) | EN 1990 level "
              "(floor) | passenger (m/s²) | level of the passenger figure | largest passenger at | paper |",
              "|---|---|---|---|---|---|---|---|---|"]
    for (track, hz), r in comfort.items():
        name = "smooth" if track == "smooth" else f"`{track}` (seed 1)"
        paper = f"≈ {PAPER['passenger_mps2']} (passenger, with irregularities)" if track != "smooth" else "—"
        lines.append(f"| {name} | {hz:g} | {r.body_mps2:.3f} | {r.floor_mps2:.3f} | {_level(r.floor_mps2)} | "
                     f"{r.passenger_mps2:.3f} | {_level(r.passenger_mps2)} | "
                     f"{_seat_label(r.passenger_at, args.seat_offsets_m)} | {paper} |")
    if seats:
        lines += ["", "Per seat position (maximum over every trailer body), floor / passenger (m/s²):", "",
                  "| track | seat f (Hz) | " + " | ".join(f"{o:+g} m" for o in args.seat_offsets_m) + " |",
                  "|---|---|" + "---|" * len(args.seat_offsets_m)]
        for (track, hz), r in comfort.items():
            name = "smooth" if track == "smooth" else f"`{track}` (seed 1)"
            lines.append(f"| {name} | {hz:g} | " + " | ".join(f"{f:.3f} / {p:.3f}" for f, p in r.by_position) + " |")
    lines += ["", "## Every speed", ""]
    head = "| speed (km/h) | " + " | ".join(f"{label}: span {s + 1} (m/s², ≤{cutoff:g} Hz / raw)"
                                             for label in results for s in range(spans))
    head += " | car body (m/s²) | floor / passenger (m/s²) |"
    if rough:
        head += f" `{args.track_profile}`: car body / floor / passenger" + (
            " / passenger at the centre seats" if centre is not None else "") + " (m/s²) |"
    head += " lowest contact force (kN) | s/pass |"
    lines += [head, "|" + "---|" * (2 + len(results) * spans + 3 + (1 if rough else 0))]
    first = next(iter(results.values()))
    for k, v in enumerate(speeds):
        cells = [f"{r[k].deck_filtered_mps2[s]:.3f} / {r[k].deck_raw_mps2[s]:.2f}" for r in results.values()
                 for s in range(spans)]
        low = first[k].min_contact_n
        mid = f" / {rough[k].by_position[centre][1]:.3f}" if rough and centre is not None else ""
        extra = f" | {rough[k].body_mps2:.3f} / {rough[k].floor_mps2:.3f} / {rough[k].passenger_mps2:.3f}{mid}" \
            if rough else ""
        lines.append(f"| {v:g} | " + " | ".join(cells) + f" | {first[k].body_mps2:.3f} | "
                     f"{first[k].floor_mps2:.3f} / {first[k].passenger_mps2:.3f}{extra} | "
                     f"{'—' if low is None else f'{low / 1e3:.0f}'} | {first[k].seconds:.1f} |")
    lines += ["", "Lowest contact force: the most negative wheel–rail force of the pass, where one turned negative "
              "(the model keeps every wheel on the rail and warns); '—' = positive throughout. These are one-step "
              "spikes as a wheelset in rigid contact crosses a pier of the spans in series: the two spans' end "
              "rotations differ, so the rail has a kink there and the wheelset's vertical velocity jumps by "
              "v·Δθ within one step. The impulse acts at a bearing, where the deck modes of the band have a node, "
              "and the contact force is back to its static value at the next step.", "",
              f"![deck acceleration against speed](../images/{args.out_png.name})", ""]
    args.out_md.parent.mkdir(parents=True, exist_ok=True)
    args.out_md.write_text("\n".join(lines))

    fig, axes = plt.subplots(spans + 1, 1, figsize=(8, 2.4 * (spans + 1)), sharex=True)
    for s in range(spans):
        ax = axes[s]
        for label, rows in results.items():
            ax.plot(speeds, [r.deck_filtered_mps2[s] for r in rows], marker=".", label=f"{label} (≤{cutoff:g} Hz)")
        ax.axvline(PAPER["span1_kmh"] if s == 0 else PAPER["span23_kmh"], color="k", ls="--", lw=0.8,
                   label="peak in Jorge et al. (2014)")
        label: str | None = "v_i = f1·D/i, D = 18.7 m"
        for i in (1, 2, 3):
            v_i = f1[s] * PIVOT_SPACING_M / i * KMH_PER_MPS
            if args.v_min_kmh <= v_i <= args.v_max_kmh:
                ax.axvline(v_i, color="0.5", ls=":", lw=0.8, label=label)
                label = None
        ax.set_ylabel("max |a| (m/s²)")
        ax.set_title(f"span {s + 1} ({'16.5' if s == 0 else '21'} m), f1 = {f1[s]:.2f} Hz", fontsize=9)
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    ax = axes[-1]
    ax.plot(speeds, [r.body_mps2 for r in first], marker=".", color="C3", label="car body at CG, smooth")
    if seats:
        ax.plot(speeds, [r.passenger_mps2 for r in first], marker=".", color="C0", label="passenger, smooth")
    if rough and seats:
        ax.plot(speeds, [r.floor_mps2 for r in rough], marker=".", color="C1",
                label=f"floor under the seats, {args.track_profile}")
        ax.plot(speeds, [r.passenger_mps2 for r in rough], marker=".", color="C2",
                label=f"passenger, {args.track_profile}")
        if centre is not None:
            ax.plot(speeds, [r.by_position[centre][1] for r in rough], marker=".", color="C4",
                    label=f"passenger at the centre seats, {args.track_profile}")
    ax.plot([args.comfort_speed_kmh], [PAPER["passenger_mps2"]], "k*", ms=9,
            label="passenger in Jorge et al. (2014), with irregularities")
    ax.set_ylabel("in the train (m/s²)")
    ax.set_xlabel("speed (km/h)")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.suptitle(f"double TGV over the viaduct ({started.strftime('%Y-%m-%d')})", fontsize=10)
    fig.tight_layout()
    args.out_png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out_png, dpi=110)


if __name__ == "__main__":
    sys.exit(main())
