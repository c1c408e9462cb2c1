"""``shm sweep SCENARIO.toml --speeds-kmh 140:460:5``: EN 1991-2 speed sweep of a scenario.

Runs :func:`simulator.sweep.run_sweep` (see there for how the passes are made deterministic, how the
quasi-static reference and the dynamic factor are obtained and how deck accelerations are filtered) and
writes, in ``--out`` (a folder), ``sweep.csv`` (one row per speed, pandas) and ``sweep.png`` (three
panels against speed, with the EN 1990 A2.4.4.2.1 deck acceleration limits 3.5 m/s² ballasted and
5 m/s² direct fastening), and prints a summary table. ``--hslm`` sweeps the HSLM-A Universal Trains
instead of the scenario's train and reports their envelope.

References
----------
.. [1] EN 1991-2:2003, 6.4.6 (dynamic analysis), 6.4.6.1.1 (HSLM), 6.4.6.5 (verification).
.. [2] EN 1990:2002/A1:2005, A2.4.4.2.1 (deck acceleration limits).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from shm.cli import CommandError, Subparsers

if TYPE_CHECKING:
    import pandas as pd

    from simulator.eurocode import TrackKind
    from simulator.scenario import Scenario
    from simulator.sweep import SweepResult

__all__ = [
    "MAX_SPEEDS",
    "envelope_table",
    "parse_hslm",
    "parse_speeds_kmh",
    "plot_sweep",
    "register",
    "sweep_table",
]

MAX_SPEEDS = 2000
"""Upper bound on the number of speeds of one sweep (a typo such as 140:460:0.005 is caught early)."""

_KMH_PER_MPS = 3.6


def parse_speeds_kmh(text: str) -> tuple[float, ...]:
    """Parse ``START:STOP:STEP`` (inclusive of STOP), a comma list or a single speed, in km/h.

    Parameters
    ----------
    text : str
        e.g. ``"140:460:5"`` (140, 145, …, 460), ``"200,250,300"`` or ``"300"``.

    Returns
    -------
    tuple of float
        Speeds in km/h, increasing, each > 0.

    Raises
    ------
    shm.cli.CommandError
        With a message naming the option and the problem.
    """
    spec = text.strip()

    def fail(reason: str) -> CommandError:
        return CommandError(f"--speeds-kmh {text!r}: {reason}")

    def number(part: str) -> float:
        try:
            value = float(part)
        except ValueError:
            raise fail(f"{part.strip()!r} is not a number") from None
        if not math.isfinite(value):
            raise fail(f"{part.strip()!r} is not a finite number")
        return value

    if not spec:
        raise fail("empty; expected START:STOP:STEP in km/h, e.g. 140:460:5")
    if ":" in spec:
        parts = spec.split(":")
        if len(parts) != 3:
            raise fail("expected START:STOP:STEP in km/h, e.g. 140:460:5")
        start, stop, step = (number(p) for p in parts)
        if step <= 0:
            raise fail(f"STEP must be > 0, got {step:g}")
        if stop < start:
            raise fail(f"STOP ({stop:g}) must not be below START ({start:g})")
        count = int(math.floor((stop - start) / step + 1e-9)) + 1
        if count > MAX_SPEEDS:
            raise fail(f"{count} speeds; at most {MAX_SPEEDS} per sweep")
        speeds = [round(start + i * step, 9) for i in range(count)]
    else:
        speeds = sorted(number(p) for p in spec.split(","))
        if len(set(speeds)) != len(speeds):
            raise fail("speeds must not repeat")
        if len(speeds) > MAX_SPEEDS:
            raise fail(f"{len(speeds)} speeds; at most {MAX_SPEEDS} per sweep")
    if speeds[0] <= 0:
        raise fail(f"speeds must be > 0 km/h, got {speeds[0]:g}")
    return tuple(speeds)


def sweep_table(result: SweepResult, *, track: TrackKind = "ballasted") -> pd.DataFrame:
    """One row per speed.

    Columns: ``speed_kmh``, ``speed_mps``, ``peak_acc_mps2`` and ``peak_acc_sensor`` (largest over the
    acceleration sensors), ``peak_disp_m`` and ``peak_disp_sensor``, ``static_disp_m`` and
    ``dynamic_factor`` (at the displacement sensor with the largest static peak), ``acc_limit_mps2`` and
    ``acc_ok`` (EN 1990 A2.4.4.2.1 for ``track``); when the scenario has car-body acceleration sensors,
    ``peak_body_acc_mps2``, ``peak_body_acc_sensor`` and ``comfort`` (EN 1990 Table A2.9 level of b_v);
    then ``acc_<sensor>_mps2`` and ``disp_<sensor>_m`` for every bridge sensor.
    """
    import pandas as pd

    from simulator.eurocode import comfort_level, deck_acceleration_check

    static = result.static.displacement_m
    ref_sensor = max(static, key=lambda k: static[k]) if static else None
    rows: list[dict[str, Any]] = []
    for v, pk in zip(result.speeds_kmh, result.peaks, strict=True):
        row: dict[str, Any] = {"speed_kmh": v, "speed_mps": v / _KMH_PER_MPS}
        if pk.acceleration_mps2:
            name = max(pk.acceleration_mps2, key=lambda k: pk.acceleration_mps2[k])
            check = deck_acceleration_check(pk.acceleration_mps2[name], track=track)
            row.update(peak_acc_mps2=check.peak_mps2, peak_acc_sensor=name, acc_limit_mps2=check.limit_mps2,
                       acc_ok=check.ok)
        if pk.displacement_m:
            name = max(pk.displacement_m, key=lambda k: pk.displacement_m[k])
            row.update(peak_disp_m=pk.displacement_m[name], peak_disp_sensor=name)
        if ref_sensor is not None:
            w_stat = static[ref_sensor]
            row["static_disp_m"] = w_stat
            row["dynamic_factor"] = pk.displacement_m[ref_sensor] / w_stat if w_stat > 0 else math.nan
        if pk.body_acceleration_mps2:
            name = max(pk.body_acceleration_mps2, key=lambda k: pk.body_acceleration_mps2[k])
            row.update(peak_body_acc_mps2=pk.body_acceleration_mps2[name], peak_body_acc_sensor=name,
                       comfort=comfort_level(pk.body_acceleration_mps2[name]))
        for name, value in pk.acceleration_mps2.items():
            row[f"acc_{name}_mps2"] = value
        for name, value in pk.displacement_m.items():
            row[f"disp_{name}_m"] = value
        rows.append(row)
    return pd.DataFrame(rows)


def envelope_table(results: dict[str, SweepResult], *, track: TrackKind = "ballasted") -> pd.DataFrame:
    """The envelope over several trains' sweeps (same speeds), one row per speed.

    Columns: ``speed_kmh``, ``speed_mps``, ``peak_acc_mps2`` / ``peak_acc_train``, ``acc_limit_mps2``,
    ``acc_ok``, ``peak_disp_m`` / ``peak_disp_train``, ``dynamic_factor`` / ``dynamic_factor_train`` (the
    largest over the trains, each with its own quasi-static reference), then per train ``acc_<train>_mps2``,
    ``disp_<train>_m`` and ``df_<train>``.
    """
    import pandas as pd

    from simulator.eurocode import deck_acceleration_check

    if not results:
        raise ValueError("no sweep results")
    tables = {name: sweep_table(r, track=track) for name, r in results.items()}
    speeds = next(iter(tables.values()))["speed_kmh"]
    for name, t in tables.items():
        if not t["speed_kmh"].equals(speeds):
            raise ValueError(f"train {name} was swept at other speeds")
    env = pd.DataFrame({"speed_kmh": speeds, "speed_mps": speeds / _KMH_PER_MPS})
    for column, unit, out in (("peak_acc_mps2", "_mps2", "acc"), ("peak_disp_m", "_m", "disp"),
                              ("dynamic_factor", "", "df")):
        per = pd.DataFrame({name: t[column] for name, t in tables.items() if column in t})
        if per.empty:
            continue
        label = "peak_acc" if out == "acc" else ("peak_disp" if out == "disp" else "dynamic_factor")
        env[column] = per.max(axis=1)
        env[f"{label}_train"] = per.idxmax(axis=1)
        if out == "acc":
            checks = [deck_acceleration_check(a, track=track) for a in env[column]]
            env["acc_limit_mps2"] = [c.limit_mps2 for c in checks]
            env["acc_ok"] = [c.ok for c in checks]
        for name in per:
            env[f"{out}_{name}{unit}"] = per[name]
    return env


def plot_sweep(table: pd.DataFrame, path: str | Path, *, title: str = "",
               trains: tuple[str, ...] = ()) -> Path:
    """Write the three-panel sweep plot (PNG, matplotlib Agg) and return its path.

    With ``trains`` (an :func:`envelope_table`), each train's curve is drawn thin beside the envelope.
    """
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    from simulator.eurocode import ACCELERATION_LIMIT_MPS2

    fig = Figure(figsize=(8.0, 9.0), layout="constrained")
    ax_acc, ax_disp, ax_df = fig.subplots(3, 1, sharex=True)
    v = table["speed_kmh"].to_numpy()
    for name in trains:
        for ax, column, scale in ((ax_acc, f"acc_{name}_mps2", 1.0), (ax_disp, f"disp_{name}_m", 1e3),
                                  (ax_df, f"df_{name}", 1.0)):
            if column in table:
                ax.plot(v, scale * table[column], "-", lw=0.7, alpha=0.6, label=f"HSLM-{name}")
    envelope = " (envelope)" if trains else ""
    if "peak_acc_mps2" in table:
        ax_acc.plot(v, table["peak_acc_mps2"], "o-", ms=3, color="C0" if not trains else "k",
                    label="peak deck acceleration" + envelope)
        for kind, style in (("ballasted", "--"), ("direct_fastening", ":")):
            ax_acc.axhline(ACCELERATION_LIMIT_MPS2[kind], color="C3", ls=style,
                           label=f"EN 1990 limit, {kind.replace('_', ' ')} ({ACCELERATION_LIMIT_MPS2[kind]:g} m/s²)")
        ax_acc.legend(loc="upper left", fontsize="x-small", ncol=2 if trains else 1)
    ax_acc.set_ylabel("acceleration, m/s²")
    if "peak_disp_m" in table:
        ax_disp.plot(v, 1e3 * table["peak_disp_m"], "o-", ms=3, color="C1" if not trains else "k",
                     label="peak displacement" + envelope)
        if "static_disp_m" in table:
            ax_disp.axhline(1e3 * float(table["static_disp_m"].iloc[0]), color="0.4", ls="--",
                            label="quasi-static peak")
        ax_disp.legend(loc="upper left", fontsize="x-small", ncol=2 if trains else 1)
    ax_disp.set_ylabel("displacement, mm")
    if "dynamic_factor" in table:
        ax_df.plot(v, table["dynamic_factor"], "o-", ms=3, color="C2" if not trains else "k",
                   label="dynamic factor" + envelope)
        ax_df.axhline(1.0, color="0.4", ls="--")
        if trains:
            ax_df.legend(loc="upper left", fontsize="x-small", ncol=2)
    ax_df.set_ylabel("dynamic factor max|w_dyn| / max|w_stat|")
    ax_df.set_xlabel("speed, km/h")
    for ax in (ax_acc, ax_disp, ax_df):
        ax.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title)
    out = Path(path)
    fig.savefig(out, dpi=110)
    return out


def _summary(table: pd.DataFrame) -> str:
    cols = {"speed_kmh": "v km/h", "peak_acc_mps2": "a_max m/s²", "acc_ok": "a ok",
            "peak_disp_m": "w_max mm", "dynamic_factor": "φ_dyn", "peak_body_acc_mps2": "b_v m/s²",
            "comfort": "comfort"}
    shown = table[[c for c in cols if c in table]].copy()
    if "peak_disp_m" in shown:
        shown["peak_disp_m"] = 1e3 * shown["peak_disp_m"]
    lines = [shown.rename(columns=cols).to_string(index=False, float_format=lambda x: f"{x:.4g}")]
    def has(column: str) -> bool:
        return column in table and bool(table[column].notna().any())

    if has("peak_acc_mps2"):
        i = int(table["peak_acc_mps2"].idxmax())
        where = (table.at[i, "peak_acc_sensor"] if "peak_acc_sensor" in table
                 else f"HSLM-{table.at[i, 'peak_acc_train']}")
        lines.append(f"max deck acceleration {table.at[i, 'peak_acc_mps2']:.3g} m/s² at "
                     f"{table.at[i, 'speed_kmh']:g} km/h ({where}); limit "
                     f"{table.at[i, 'acc_limit_mps2']:g} m/s²: {'ok' if table.at[i, 'acc_ok'] else 'EXCEEDED'}")
    if has("peak_body_acc_mps2"):
        i = int(table["peak_body_acc_mps2"].idxmax())
        lines.append(f"max car-body acceleration {table.at[i, 'peak_body_acc_mps2']:.3g} m/s² at "
                     f"{table.at[i, 'speed_kmh']:g} km/h ({table.at[i, 'peak_body_acc_sensor']}): comfort "
                     f"{table.at[i, 'comfort']} (EN 1990 Table A2.9)")
    if has("dynamic_factor"):
        i = int(table["dynamic_factor"].idxmax())
        by = f" (HSLM-{table.at[i, 'dynamic_factor_train']})" if "dynamic_factor_train" in table else ""
        lines.append(f"max dynamic factor {table.at[i, 'dynamic_factor']:.3f} at {table.at[i, 'speed_kmh']:g} km/h"
                     + by)
    return "\n".join(lines)


def register(sub: Subparsers) -> None:
    p = sub.add_parser(
        "sweep", help="speed sweep: peak deck acceleration, displacement and dynamic factor",
        description="Run a scenario at a range of speeds and report peak deck acceleration, peak "
        "displacement and the dynamic factor max|w_dyn|/max|w_stat| (quasi-static reference from a slow "
        "pass) as a CSV table and a PNG plot with the EN 1990 A2.4.4.2.1 acceleration limits.")
    p.add_argument("scenario", help="scenario TOML file")
    p.add_argument("--speeds-kmh", default="140:460:5",
                   help="START:STOP:STEP (inclusive), a comma list or one speed, km/h (default 140:460:5)")
    p.add_argument("--out", default="sweep", help="output folder for sweep.csv and sweep.png (default ./sweep)")
    p.add_argument("--static-speed-kmh", type=float, default=5.0,
                   help="speed of the quasi-static reference pass, km/h (default 5)")
    p.add_argument("--acc-cutoff-hz", type=float, default=None,
                   help="highest frequency kept in deck accelerations, Hz (default: EN 1990 A2.4.4.2.1, "
                   "max(30 Hz, 1.5 f1, f3))")
    p.add_argument("--no-acc-filter", action="store_true", help="report unfiltered deck accelerations")
    p.add_argument("--track", choices=("ballasted", "direct_fastening"), default="ballasted",
                   help="track form for the deck acceleration limit (default ballasted: 3.5 m/s²)")
    p.add_argument("--hslm", metavar="TRAINS",
                   help="sweep the HSLM-A Universal Trains instead of the scenario's train and report their "
                   "envelope: 'all' or a comma list such as A1,A4,A10 (EN 1991-2 6.4.6.1.1)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_run)


def parse_hslm(text: str) -> tuple[str, ...]:
    """``all`` or a comma list of HSLM train names (A1 … A10, also HSLM-A1, a1) → canonical names."""
    from simulator.sweep import HSLM_TRAINS

    if text.strip().lower() == "all":
        return HSLM_TRAINS
    names = []
    for part in text.split(","):
        key = part.strip().upper().removeprefix("HSLM-")
        if key not in HSLM_TRAINS:
            raise CommandError(f"--hslm {text!r}: {part.strip()!r} is not one of all, {', '.join(HSLM_TRAINS)}")
        if key in names:
            raise CommandError(f"--hslm {text!r}: {key} is given twice")
        names.append(key)
    return tuple(names)


def _resolve_paths(scenario: Scenario, scenario_file: str) -> Scenario:
    """Train preset and profile file paths as found from the scenario's folder (when not from the cwd)."""
    import dataclasses

    from simulator.trains import resolve_train_path

    if scenario.train is not None:
        scenario = dataclasses.replace(scenario, train=str(resolve_train_path(scenario.train, scenario_file)))
    f = scenario.track.file
    if f and not Path(f).exists() and (Path(scenario_file).parent / f).exists():
        scenario = dataclasses.replace(scenario, track=dataclasses.replace(
            scenario.track, file=str(Path(scenario_file).parent / f)))
    return scenario


def _run(args: argparse.Namespace) -> int:
    from simulator.scenario import load_scenario
    from simulator.sweep import run_hslm_envelope, run_sweep

    speeds = parse_speeds_kmh(args.speeds_kmh)
    trains = parse_hslm(args.hslm) if args.hslm else ()
    if not (math.isfinite(args.static_speed_kmh) and args.static_speed_kmh > 0):
        raise CommandError(f"--static-speed-kmh must be > 0, got {args.static_speed_kmh}")
    if args.acc_cutoff_hz is not None and not (math.isfinite(args.acc_cutoff_hz) and args.acc_cutoff_hz > 0):
        raise CommandError(f"--acc-cutoff-hz must be > 0, got {args.acc_cutoff_hz}")
    if args.acc_cutoff_hz is not None and args.no_acc_filter:
        raise CommandError("give either --acc-cutoff-hz or --no-acc-filter, not both")
    cutoff: float | None | Literal["en"] = None if args.no_acc_filter else (args.acc_cutoff_hz or "en")
    scenario = _resolve_paths(load_scenario(args.scenario), args.scenario)
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CommandError(f"--out {args.out}: cannot create the folder: {exc.strerror or exc}") from None
    options: dict[str, Any] = {"static_speed_kmh": args.static_speed_kmh, "acc_cutoff_hz": cutoff,
                               "progress": not args.quiet}
    title = scenario.name or Path(args.scenario).stem
    if trains:
        results = run_hslm_envelope(scenario, speeds, trains=trains, **options)
        result = next(iter(results.values()))
        table = envelope_table(results, track=args.track)
        title += f" — HSLM {', '.join(trains)}" if len(trains) < 10 else " — HSLM-A1…A10 envelope"
    else:
        result = run_sweep(scenario, speeds, **options)
        table = sweep_table(result, track=args.track)
    csv_path = out / "sweep.csv"
    table.to_csv(csv_path, index=False)
    png_path = plot_sweep(table, out / "sweep.png", title=title, trains=trains)
    print(_summary(table))
    band = "unfiltered" if result.acc_cutoff_hz is None else f"up to {result.acc_cutoff_hz:.3g} Hz"
    print(f"f1 = {result.f1_hz:.3g} Hz; deck accelerations {band}; static reference at "
          f"{result.static_speed_kmh:g} km/h")
    print(f"wrote {csv_path} and {png_path}")
    return 0
