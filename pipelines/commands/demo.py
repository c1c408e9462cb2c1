"""``shm demo``: the whole system in one command, no external services."""

from __future__ import annotations

import argparse
from pathlib import Path

from shm.cli import CommandError, Subparsers

__all__ = ["register"]


def register(sub: Subparsers) -> None:
    p = sub.add_parser("demo", help="run the whole system once, embedded (no external services)")
    p.add_argument("--out", default="demo-output", help="folder for recordings, results and plots")
    p.add_argument("--scenario", default=None, help="scenario file (default: configs/pipelines/demo-scenario.toml)")
    p.add_argument("--rate", type=float, default=20.0, help="replay speed-up of the live part (default 20)")
    p.add_argument("--passes", type=int, nargs=3, metavar=("BASELINE", "HEALTHY", "DAMAGED"), default=(10, 3, 5),
                   help="healthy passes for the baseline, then healthy and damaged passes of the day (default 10 3 5)")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    import math

    from pipelines.demo import run_demo

    if not (args.rate > 0 and math.isfinite(args.rate)):
        raise CommandError(f"--rate={args.rate:g} must be a finite number > 0")
    base, healthy, damaged = args.passes
    if base < 5 or healthy < 0 or damaged < 1:
        raise CommandError(f"--passes {base} {healthy} {damaged}: needs at least 5 baseline passes, 0 healthy and "
                           "1 damaged pass")
    if args.scenario is not None and not Path(args.scenario).is_file():
        raise CommandError(f"--scenario {args.scenario}: " + ("is a folder, not a file" if Path(args.scenario).is_dir()
                                                              else "no such file"))
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise CommandError(f"--out {out}: is a file, not a folder")
    return run_demo(out_dir=out, scenario=args.scenario, rate=args.rate, baseline_passes=base,
                    healthy_passes=healthy, damaged_passes=damaged)
