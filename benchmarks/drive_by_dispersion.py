"""Where the twin's per-pass power goes on one scenario: the spread of its zone statistics on healthy passes
it was not fitted on, and how much the true damage signal changes from pass to pass.

Under the twin's noise model a healthy pass's zone statistic ``T_k`` is N(0, 1); its spread on the healthy
*test* passes (not the baseline's) measures how far the fitted covariance is from the passes' real
variability along the templates. The true damage signal of a pass is the noise-free difference of the
damaged and the healthy scenario at that pass's speed, load and temperature draw (as
``drive_by_validation.py --diagnostics``); its ``d′`` and its cosine with the true zone's template at each of
the bank's stiffness factors show how much the damage signature moves between passes. ``--signature``
adds what moves it: the noise-free change at the scenario's nominal pass (no spreads) against the change
with the speed, the bridge temperature or the vehicle load moved by a step (plain cosine of the feature
vectors).

Run (a scenario drawn with ``shm scenarios sample``; the pass cache of ``drive_by_validation.py --cache``
is reused)::

    .venv/bin/python -m shm.cli.main scenarios sample configs/populations/drive_by.toml --count 16 --seed 1 \\
        --out /tmp/pop1
    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/drive_by_dispersion.py /tmp/pop1/dbv_00007.toml \\
        --cache /tmp/dbv_cache [--params '{"covariance": "ledoit_wolf"}'] [--signature]
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as dt
import json
import platform
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import drive_by_validation as validation  # noqa: E402 - the sibling script's pass cache and true change


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scenario", help="a damaged scenario file (one damage zone)")
    ap.add_argument("--baseline", type=int, default=30, help="healthy passes the baseline is fitted on")
    ap.add_argument("--test", type=int, default=30, help="healthy and damaged test passes")
    ap.add_argument("--params", default="{}", help="JSON params of the twin method")
    ap.add_argument("--true-passes", default="0,5,10", help="damaged test passes whose noise-free change is shown")
    ap.add_argument("--cache", help="pass cache folder of drive_by_validation.py")
    ap.add_argument("--signature", action="store_true",
                    help="also the damage signature's change with speed, temperature and load (noise-free)")
    a = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    from pipelines.baseline import fit_method_baseline
    from pipelines.config import MethodConfig
    from pipelines.selection import select_sensors
    from pipelines.stages.methods import METHODS
    from shm.damage.subspace import _projected_templates
    from simulator.run import simulate_pass

    sc, healthy = validation.scenario_pair(a.scenario)
    zone = sc.bridge.damage[0]
    cfg = MethodConfig(name="twin", params=json.loads(a.params))
    cache = validation._pass_cache(a.scenario, a.cache)
    feats: dict[str, list[Any]] = {"base": [], "test": [], "dmg": []}
    groups = (("base", healthy, range(a.baseline)), ("test", healthy, range(a.baseline, a.baseline + a.test)),
              ("dmg", sc, range(10_000, 10_000 + a.test)))
    for group, scen, idx in groups:
        for k in idx:
            b = cache(group, k, lambda scen=scen, k=k: simulate_pass(scen, pass_index=k))
            feats[group].append(METHODS[cfg.adapter].features(b, cfg, select_sensors(cfg, b.bridge, b.train)))
    ref = fit_method_baseline(cfg, feats["base"], false_alarm_rate=0.01, min_passes=5).reference
    zc = np.asarray(ref.zone_edges_m).mean(axis=1)
    centre = 0.5 * (zone.x_start_m + zone.x_end_m)
    near = np.flatnonzero(np.abs(zc - centre) <= np.min(np.abs(zc - centre)) + 1e-9)  # one copy per factor

    def statistics(group: str) -> tuple[np.ndarray, np.ndarray]:
        idx, zs = [], []
        for f in feats[group]:
            ind, _, det = METHODS[cfg.adapter].index(f, ref, cfg)
            idx.append(ind["damage_index"])
            zs.append(det["zone_statistics"])
        return np.asarray(idx), np.asarray(zs)

    (ih, zh), (id_, zd) = statistics("test"), statistics("dmg")
    factors = ", ".join(f"{x:g}" for x in json.loads(a.params).get("stiffness_factors", (0.95, 1.0, 1.05)))
    print(f"Generated {dt.datetime.now(dt.UTC):%Y-%m-%d %H:%M} UTC on {platform.machine()}, Python "
          f"{platform.python_version()}: `benchmarks/drive_by_dispersion.py {Path(a.scenario).name} "
          f"--baseline {a.baseline} --test {a.test} --params '{a.params}'`\n")
    print(f"Zone {zone.x_start_m:.1f}-{zone.x_end_m:.1f} m; the bank's copies of the nearest zone at the "
          f"stiffness factors {factors}.\n")
    print("| passes | zone statistic at the true zone, mean | its sd | largest zone statistic, mean | "
          "damage_index mean | its sd |")
    print("|---|---|---|---|---|---|")
    for name, z, i in (("healthy test", zh, ih), ("damaged", zd, id_)):
        print(f"| {name} | {' / '.join(f'{x:.2f}' for x in z[:, near].mean(0))} | "
              f"{' / '.join(f'{x:.2f}' for x in z[:, near].std(0))} | {z.max(1).mean():.2f} | {i.mean():.2f} | "
              f"{i.std():.2f} |")
    print("\n| damaged pass | speed, m/s | true d′ | cos with the true zone's copies | best cos in the bank |")
    print("|---|---|---|---|---|")
    prec = np.asarray(ref.precision)
    for j in (int(x) for x in a.true_passes.split(",")):
        fd, fh = validation._true_change(sc, healthy, cfg, 10_000 + j)
        t, nuis = ref.bank.at(fd.speed_mps)
        w, _ = _projected_templates(t, nuis, prec)
        wt, d_true = _projected_templates(np.asarray(fd.profile.vector - fh.profile.vector)[None, :], nuis, prec)
        cos = w @ prec @ wt[0]
        print(f"| {j} | {fd.speed_mps:.2f} | {d_true[0]:.2f} | {' / '.join(f'{x:.3f}' for x in cos[near])} | "
              f"{cos.max():.3f} |")
    if a.signature:
        signature_table(sc, cfg)
    return 0


def signature_table(sc: Any, cfg: Any) -> None:
    """Cosine and norm ratio of the noise-free damage change with one operating variable moved against the
    nominal pass's (no speed, load or temperature spread)."""
    from pipelines.selection import select_sensors
    from pipelines.stages.methods import METHODS
    from simulator.run import simulate_pass

    def nominal(x: Any) -> Any:
        quiet = tuple(dataclasses.replace(s, snr_db=None, noise_std=None) for s in x.sensors)
        return dataclasses.replace(x, sensors=quiet, passes=dataclasses.replace(
            x.passes, speed_spread_mps=0.0, mass_spread=0.0, temperature_spread_c=0.0))

    def change(x: Any) -> np.ndarray:
        out = []
        for y in (x, dataclasses.replace(x, bridge=dataclasses.replace(x.bridge, damage=()))):
            b = simulate_pass(nominal(y), pass_index=0)
            out.append(np.asarray(METHODS[cfg.adapter].features(b, cfg, select_sensors(cfg, b.bridge, b.train))
                                  .profile.vector))
        return out[0] - out[1]

    d0 = change(sc)
    def faster(f: float) -> Any:
        return dataclasses.replace(sc, motion=dataclasses.replace(sc.motion, speed_mps=sc.motion.speed_mps * f))

    heavier = tuple(dataclasses.replace(v, mass_kg=v.mass_kg * 1.03) for v in sc.vehicles)
    moved = {"speed +1 %": faster(1.01), "speed +2 %": faster(1.02),
             "temperature +3 °C": dataclasses.replace(sc, passes=dataclasses.replace(
                 sc.passes, temperature_c=sc.passes.temperature_c + 3.0)),
             "vehicle load +3 %": dataclasses.replace(sc, vehicles=heavier)}
    print(f"\n| moved (nominal pass: {sc.motion.speed_mps:.2f} m/s, {sc.passes.temperature_c:.1f} °C) | cosine with "
          "the nominal damage change | norm ratio |")
    print("|---|---|---|")
    for name, x in moved.items():
        d = change(x)
        print(f"| {name} | {float(d @ d0 / np.linalg.norm(d) / np.linalg.norm(d0)):.3f} | "
              f"{float(np.linalg.norm(d) / np.linalg.norm(d0)):.3f} |")


if __name__ == "__main__":
    sys.exit(main())
