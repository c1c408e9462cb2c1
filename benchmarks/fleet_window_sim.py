"""Detection delay of pooling rules after a damage onset, in the fleet score's Gaussian model.

The fleet score pools the zone statistics of a bridge's last ``N`` passes (a fixed window). A change
detector that does not know when the damage began could test every window length ``m = 1 … M`` ending
at the current pass and take the largest (the window-limited generalised likelihood ratio of a mean
shift with unknown onset, Willsky & Jones 1976; Lai 1998). Which detects sooner at the same false-alarm
rate per pass? Model: ``K`` zone statistics per pass, standard normal with an AR(1) correlation ``ρ``
between neighbouring zones (the bank's overlapping zones), independent between passes; from the onset
on, one zone's mean is ``d′`` (the per-pass signal-to-noise ratio; per-pass AUC ``Φ(d′/√2)``).
Thresholds: the ``1 − α`` quantile of each rule's statistic on a long healthy stream.

Run::

    .venv/bin/python benchmarks/fleet_window_sim.py --out docs/validation/fleet_window_sim.md

References
----------
.. [1] A. S. Willsky, H. L. Jones, "A generalized likelihood ratio approach to the detection and
   estimation of jumps in linear systems", IEEE Trans. Automat. Control 21(1), 108-112 (1976).
.. [2] T. L. Lai, "Information bounds and quick detection of parameter changes in stochastic systems",
   IEEE Trans. Inf. Theory 44(7), 2917-2929 (1998).
"""

from __future__ import annotations

import argparse
import datetime as dt
import math
import platform
import time
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.stats import norm


def window_statistic(z: np.ndarray, lengths: tuple[int, ...]) -> np.ndarray:
    """For each pass ``t`` of ``z`` (shape ``(R, T, K)``): ``max`` over the window lengths ``m`` (those
    ``≤ t + 1``) and the zones of ``Σ`` of the last ``m`` passes ``/ √m``, shape ``(R, T)``."""
    r, t, k = z.shape
    c = np.concatenate([np.zeros((r, 1, k)), np.cumsum(z, axis=1)], axis=1)
    out = np.full((r, t), -np.inf)
    for m in lengths:
        if m > t:
            continue
        s = ((c[:, m:] - c[:, :-m]) / math.sqrt(m)).max(axis=2)  # windows ending at passes m-1 … T-1
        out[:, m - 1:] = np.maximum(out[:, m - 1:], s)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--zones", type=int, default=24)
    ap.add_argument("--rho", type=float, default=0.6)
    ap.add_argument("--far", type=float, default=0.001, help="false-alarm rate per pass")
    ap.add_argument("--window", type=int, default=10, help="the fixed window's passes")
    ap.add_argument("--runs", type=int, default=400)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    rng = np.random.default_rng(a.seed)
    k = a.zones
    corr = a.rho ** np.abs(np.subtract.outer(np.arange(k), np.arange(k)))
    root = np.linalg.cholesky(corr)
    rules = {f"fixed {a.window}": (a.window,), f"1…{a.window}": tuple(range(1, a.window + 1)),
             f"1…{2 * a.window}": tuple(range(1, 2 * a.window + 1)),
             f"1…{4 * a.window}": tuple(range(1, 4 * a.window + 1))}
    warm, after = 4 * a.window, 4 * a.window
    healthy = rng.standard_normal((60, 2000, k)) @ root.T
    rows = []
    for name, lengths in rules.items():
        thr = float(np.quantile(window_statistic(healthy, lengths)[:, warm:], 1 - a.far))
        for d in (1.0, 1.45, 1.9, 2.5):
            z = rng.standard_normal((a.runs, warm + after, k)) @ root.T
            z[:, warm:, k // 2] += d
            s = window_statistic(z, lengths)[:, warm:]
            hit = s > thr
            delay = np.where(hit.any(axis=1), hit.argmax(axis=1) + 1, after + 1)
            rows.append({"rule": name, "d_prime": d, "auc_per_pass": float(norm.cdf(d / math.sqrt(2))),
                         "threshold": thr, "median_delay": float(np.median(delay)),
                         "p_within_10": float(np.mean(delay <= 10))})
    df = pd.DataFrame(rows)
    print(df.to_string(index=False))
    if a.out:
        head = (f"Generated {dt.datetime.now(dt.UTC):%Y-%m-%d %H:%M} UTC on {platform.machine()}, Python "
                f"{platform.python_version()}, {time.perf_counter() - t0:.0f} s: `benchmarks/fleet_window_sim.py "
                f"--zones {a.zones} --rho {a.rho} --far {a.far} --window {a.window} --runs {a.runs} --seed {a.seed}`")
        lines = ["| " + " | ".join(df.columns) + " |", "|" + "---|" * len(df.columns)]
        lines += ["| " + " | ".join(f"{v:.3g}" if isinstance(v, float) else str(v) for v in r) + " |"
                  for r in df.itertuples(index=False)]
        Path(a.out).write_text(head + "\n\n" + "\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
