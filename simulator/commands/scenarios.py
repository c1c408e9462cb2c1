"""``shm scenarios sample SPEC.toml --count N --seed S --out DIR``: draw a scenario population.

Draws ``N`` scenarios from the distributions of a population spec (:mod:`simulator.population_spec`,
:mod:`simulator.population`), writes one scenario TOML per draw (each runs with ``shm simulate`` unchanged),
``index.csv`` (one row of drawn parameters per file) and ``spec.toml`` (the spec, with the command in a
header comment), checks every written file with :func:`simulator.scenario.load_scenario` and prints a
summary of the population.
"""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path
from typing import TYPE_CHECKING

from shm.cli import CommandError, Subparsers

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["register", "summary_text"]


def register(sub: Subparsers) -> None:
    p = sub.add_parser("scenarios", help="scenario populations: draw scenario files from distributions",
                       description="Scenario populations for monitoring studies.")
    inner = p.add_subparsers(dest="scenarios_command", metavar="COMMAND", required=True)
    s = inner.add_parser(
        "sample", help="draw N scenario files from a population spec",
        description="Draw N scenarios from the distributions of a population spec (docs/simulator.md, "
        "'Scenario populations') and write one scenario TOML per draw, index.csv and spec.toml into --out. "
        "The same spec, count and seed give identical files; scenario i does not change with --count. "
        "Rerunning into the same folder overwrites the population: scenario files listed in a previous "
        "index.csv that the new population does not have (a smaller --count) are removed; other files are "
        "left alone, and a TOML file not listed in a previous index.csv is never overwritten (exit 2).")
    s.add_argument("spec", help="population spec TOML (e.g. configs/populations/development.toml)")
    s.add_argument("--count", type=int, required=True, help="number of scenarios (1 … 100000)")
    s.add_argument("--seed", type=int, required=True, help="population seed (integer >= 0)")
    s.add_argument("--out", required=True, help="output folder")
    s.add_argument("--no-check", action="store_true",
                   help="do not load every written file with the simulator's scenario loader")
    s.add_argument("--quiet", action="store_true", help="print only the output summary line")
    s.set_defaults(func=_run)


def summary_text(table: pd.DataFrame) -> str:
    """A short description of a population's index table: numeric ranges and category counts."""
    lines = []
    numeric = [c for c in ("n_spans", "band_span_m", "f1_hz", "mass_per_m_kg", "damping_ratio", "body_hz",
                           "axle_hz", "speed_mps", "passes", "severity") if c in table and table[c].notna().any()]
    desc = table[numeric].astype(float).describe().loc[["min", "50%", "max"]].rename(index={"50%": "median"})
    lines.append(desc.T.to_string(float_format=lambda x: f"{x:.4g}"))
    for column in ("model", "track_class", "bridge_type", "continuous", "damaged"):
        if column in table:
            counts = table[column].value_counts().sort_index()
            lines.append(f"{column}: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    return "\n".join(lines)


def _run(args: argparse.Namespace) -> int:
    from shm.config import ConfigError
    from simulator.population import MAX_COUNT, PopulationError, draw_population, index_table, write_population
    from simulator.population_spec import load_population_spec
    from simulator.scenario import load_scenario

    if not 1 <= args.count <= MAX_COUNT:
        raise CommandError(f"--count {args.count}: must lie in 1…{MAX_COUNT}")
    if args.seed < 0:
        raise CommandError(f"--seed {args.seed}: must be >= 0")
    spec = load_population_spec(args.spec)
    try:
        draws = draw_population(spec, count=args.count, seed=args.seed)
    except PopulationError as exc:
        raise ConfigError(str(args.spec), exc.key, exc.reason) from None
    command = f"shm scenarios sample {shlex.quote(str(args.spec))} --count {args.count} --seed {args.seed}"
    header = f"Drawn by: {command}\nScenario population {spec.name!r}; see index.csv in this folder."
    try:
        written = write_population(spec, draws, args.out, header=header,
                                   spec_text=Path(args.spec).read_text(encoding="utf-8"))
    except FileExistsError as exc:
        raise CommandError(f"--out {args.out}: {exc}") from None
    except OSError as exc:
        raise CommandError(f"--out {args.out}: cannot write: {exc.strerror or exc}") from None
    if not args.no_check:
        for path in written.files:
            try:
                load_scenario(path)
            except ConfigError as exc:  # a spec that draws an invalid scenario: name both files
                raise ConfigError(str(args.spec), exc.key, f"drawn scenario {path} is invalid: {exc.reason}") from None
    if not args.quiet:
        print(summary_text(index_table(spec, draws)))
    removed = f"; removed {len(written.removed)} stale scenario files" if written.removed else ""
    print(f"wrote {len(written.files)} scenarios, {written.index} and {Path(args.out) / 'spec.toml'}{removed}")
    return 0
