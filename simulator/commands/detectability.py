"""``shm detectability SCENARIO --damage x0:x1:severity``: the information limit of a damage zone.

Runs :func:`simulator.detectability.sensitivities` (the damage signal and the nuisance sensitivities by
finite differences through the simulator, σ from each sensor's noise model) and prints, per sensor group
(train-mounted ``vehicle``, bridge-mounted ``bridge``, and ``all`` when both exist), the limits d′₀
(known signal), d′ (nuisances unknown), d′_r (nuisances random with the scenario's spreads), the
nonlinearity of the damage signal, the largest nuisance leak and the AUC ``Φ(d′·√N/√2)`` of the
optimal detector for each ``N`` of ``--passes-pooled``. ``--out`` writes the full table as CSV. See
docs/methods.md, "Detectability".

References
----------
.. [1] S. M. Kay, *Fundamentals of Statistical Signal Processing, Vol. II: Detection Theory*,
   Prentice Hall (1998), §4.3, §7.7.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from shm.cli import CommandError, Subparsers

if TYPE_CHECKING:
    import pandas as pd

    from simulator.detectability import GroupLimit, Nuisance, Sensitivities
    from simulator.scenario import DamageZone

__all__ = ["limits_table", "parse_damage", "parse_nuisances", "parse_passes_pooled", "register"]

LEAK_WARNING = 0.3
"""A nuisance leak (in noise σ of the statistic) above which the linear model is reported as doubtful."""

MAX_POOLED = 10_000
"""Largest number of pooled passes accepted by ``--passes-pooled``."""


def parse_damage(text: str, *, length_m: float) -> DamageZone:
    """``X0:X1:SEVERITY`` (m from the bridge start, m, D = ΔE/E in (0, 1)) → a damage zone on the bridge.

    Raises
    ------
    shm.cli.CommandError
        Naming the option, the value and the problem (format, numbers, order, off the bridge, severity).
    """
    from simulator.scenario import DamageZone

    def fail(reason: str) -> CommandError:
        return CommandError(f"--damage {text!r}: {reason}")

    parts = text.split(":")
    if len(parts) != 3:
        raise fail("expected X0:X1:SEVERITY, e.g. 6:10:0.1 (zone from 6 m to 10 m, D = ΔE/E = 0.1)")
    values = []
    for part, what in zip(parts, ("X0", "X1", "SEVERITY"), strict=True):
        try:
            v = float(part)
        except ValueError:
            raise fail(f"{what} {part.strip()!r} is not a number") from None
        if not math.isfinite(v):
            raise fail(f"{what} {part.strip()!r} is not a finite number")
        values.append(v)
    x0, x1, severity = values
    if not x0 < x1:
        raise fail(f"X1 ({x1:g} m) must be greater than X0 ({x0:g} m)")
    if x0 < 0 or x1 > length_m + 1e-9:
        raise fail(f"the zone [{x0:g}, {x1:g}] m is off the bridge [0, {length_m:g}] m")
    if not 0 < severity < 1:
        raise fail(f"SEVERITY must lie in (0, 1), got {severity:g}")
    return DamageZone(x_start_m=x0, x_end_m=x1, severity=severity)


def parse_passes_pooled(text: str) -> tuple[int, ...]:
    """A comma list of pooled pass counts (integers >= 1), e.g. ``1,5,10``; sorted, without repeats."""
    out = []
    for part in text.split(","):
        try:
            n = int(part)
        except ValueError:
            raise CommandError(f"--passes-pooled {text!r}: {part.strip()!r} is not an integer") from None
        if not 1 <= n <= MAX_POOLED:
            raise CommandError(f"--passes-pooled {text!r}: {n} must lie in [1, {MAX_POOLED}]")
        out.append(n)
    return tuple(sorted(set(out)))


def parse_nuisances(text: str) -> tuple[Nuisance, ...]:
    """``all``, ``none`` or a comma list of speed, mass, temperature, gain."""
    from simulator.detectability import NUISANCES

    key = text.strip().lower()
    if key == "all":
        return NUISANCES
    if key == "none":
        return ()
    names = [p.strip().lower() for p in text.split(",")]
    for n in names:
        if n not in NUISANCES:
            raise CommandError(f"--nuisances {text!r}: {n!r} is not one of all, none, {', '.join(NUISANCES)}")
    return tuple(n for n in NUISANCES if n in names)


def limits_table(sens: Sensitivities, groups: tuple[GroupLimit, ...], *,
                 passes_pooled: tuple[int, ...] = (1, 5, 10)) -> pd.DataFrame:
    """One row per sensor group.

    Columns: ``group``, ``sensors`` (comma list), ``n_samples``, ``nuisances`` (columns projected out),
    ``nuisance_rank``, ``d_prime_no_nuisance`` (d′₀), ``d_prime`` (d′, nuisances unknown),
    ``d_prime_random`` (d′_r), ``d_prime_linearised`` (d′ of ``D·∂y/∂D``), ``nonlinearity``, ``order``,
    ``nuisance_leak`` (the largest ``|leak_<nuisance>|``) and ``leak_<nuisance>`` (see
    :class:`simulator.detectability.GroupLimit`), then for
    each N ``auc_n<N>`` (d′), ``auc_no_nuisance_n<N>`` (d′₀) and ``auc_random_n<N>`` (d′_r), then the zone.
    """
    import pandas as pd

    rows: list[dict[str, Any]] = []
    for g in groups:
        r = g.result
        row: dict[str, Any] = {
            "group": g.group, "sensors": ",".join(g.sensors), "n_samples": r.n_samples,
            "nuisances": ",".join(g.nuisances), "nuisance_rank": r.nuisance_rank,
            "d_prime_no_nuisance": r.d_prime_no_nuisance, "d_prime": r.d_prime, "d_prime_random": r.d_prime_random,
            "d_prime_linearised": g.result_linear.d_prime, "nonlinearity": g.nonlinearity, "order": g.order,
            "nuisance_leak": max((abs(v) for v in g.nuisance_leak), default=0.0),
        }
        row.update({f"leak_{n}": v for n, v in zip(sens.nuisances, g.nuisance_leak, strict=True)})
        for n in passes_pooled:
            row[f"auc_n{n}"] = r.auc_n_passes(n)
        for n in passes_pooled:
            row[f"auc_no_nuisance_n{n}"] = r.auc_n_passes(n, variant="no_nuisance")
        for n in passes_pooled:
            row[f"auc_random_n{n}"] = r.auc_n_passes(n, variant="random")
        row.update(x_start_m=sens.zone.x_start_m, x_end_m=sens.zone.x_end_m, severity=sens.zone.severity)
        rows.append(row)
    return pd.DataFrame(rows)


def _summary(table: pd.DataFrame, passes_pooled: tuple[int, ...]) -> str:
    cols = {"group": "group", "sensors": "sensors", "d_prime_no_nuisance": "d′₀", "d_prime": "d′",
            "d_prime_random": "d′_r", "nonlinearity": "nonlin", "nuisance_leak": "leak"}
    cols.update({f"auc_n{n}": f"AUC N={n}" for n in passes_pooled})
    shown = table[list(cols)].rename(columns=cols)
    return shown.to_string(index=False, float_format=lambda x: f"{x:.4g}")


def register(sub: Subparsers) -> None:
    p = sub.add_parser(
        "detectability", help="information limit d′ and AUC of a damage zone, per sensor group",
        description="Compute, from the simulator's sensitivities (finite differences of the noise-free "
        "response to the zone's stiffness and to speed, load, temperature and sensor gains) and the sensors' "
        "noise model, the information limit d′ of a damage zone and the AUC Φ(d′·√N/√2) of the optimal "
        "detector comparing N healthy with N damaged passes, per sensor group (train- and bridge-mounted).")
    p.add_argument("scenario", help="scenario TOML file")
    p.add_argument("--damage", required=True, metavar="X0:X1:SEVERITY",
                   help="damage zone: start and end, m from the bridge start, and D = ΔE/E in (0, 1)")
    p.add_argument("--sensors", metavar="A,B", help="comma list of sensor names (default: every sensor with a "
                   "noise model)")
    p.add_argument("--passes-pooled", default="1,5,10", metavar="N,…",
                   help="numbers of pooled passes for the AUC columns (default 1,5,10)")
    p.add_argument("--nuisances", default="all", help="nuisances projected out: all (default), none, or a comma "
                   "list of speed, mass, temperature, gain")
    p.add_argument("--order", type=int, choices=(1, 2), default=1,
                   help="nuisance model: 1 linear (default), 2 also projects out each nuisance's curvature")
    p.add_argument("--gain-spread", type=float, default=0.0,
                   help="relative standard deviation of each sensor's gain across passes, for d′_r (default 0)")
    p.add_argument("--out", metavar="TABLE.csv", help="write the full table as CSV")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from simulator.detectability import limits, select_sensors, sensitivities
    from simulator.scenario import load_scenario

    pooled = parse_passes_pooled(args.passes_pooled)
    nuisances = parse_nuisances(args.nuisances)
    if not (math.isfinite(args.gain_spread) and args.gain_spread >= 0):
        raise CommandError(f"--gain-spread must be finite and >= 0, got {args.gain_spread}")
    scenario = load_scenario(args.scenario)
    zone = parse_damage(args.damage, length_m=scenario.bridge.length_m)
    names = None
    if args.sensors is not None:
        names = [n.strip() for n in args.sensors.split(",") if n.strip()]
    try:
        select_sensors(scenario, names)
    except ValueError as exc:
        raise CommandError(f"--sensors: {exc}" if names is not None else str(exc)) from None
    out = Path(args.out) if args.out else None
    if out is not None and not out.parent.is_dir():
        raise CommandError(f"--out {args.out}: folder {out.parent} does not exist")
    sens = sensitivities(scenario, zone, sensors=names, nuisances=nuisances,
                         gain_spread=args.gain_spread)
    table = limits_table(sens, limits(sens, order=args.order), passes_pooled=pooled)
    op = sens.nominal
    print(f"damage zone {zone.x_start_m:g}–{zone.x_end_m:g} m, D = {zone.severity:g}; nominal pass "
          f"{op.speed_mps:.4g} m/s, mass factor 1, {op.temperature_c:.4g} °C")
    steps = ", ".join(f"{n} ±{h:.3g} (spread {s:.3g})" for n, h, s in
                      zip(sens.nuisances, sens.steps, sens.spreads, strict=True))
    if sens.gain:
        steps += (", " if steps else "") + f"gain per sensor (spread {sens.gain_spread:.3g})"
    print(f"nuisances: {steps or 'none'}")
    print("noise σ: " + ", ".join(f"{r.name} {r.noise_std:.3g}" for r in sens.sensors))
    if scenario.bridge.damage:
        print(f"note: the scenario's own {len(scenario.bridge.damage)} damage zone(s) are not part of the "
              "healthy reference")
    print(_summary(table, pooled))
    worst = float(table["nuisance_leak"].max())
    if worst > LEAK_WARNING and args.order == 1:
        print(f"warning: a nuisance leaks {worst:.3g} σ into the invariant statistic at one spread: the response "
              "is not linear over the spreads, so d′ is optimistic (try --order 2)")
    if out is not None:
        table.to_csv(out, index=False)
        print(f"wrote {out}")
    return 0
