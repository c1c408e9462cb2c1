"""Speed of the ``twin`` method: features and statistic per pass, and the baseline fit with the digital twin.

A 30 m simply supported span (f1 ≈ 4 Hz) crossed at 20 m/s on ISO 8608 class B track by two two-axle
vehicles, each with a body and a first-axle accelerometer at 200 Hz (SNR 20 dB); ``--passes`` healthy passes
are simulated once, then timed (wall clock, best of ``--repeat`` where repeated):

* features of one pass (``pipelines.stages.twin_method.twin_features``: position profiles and axle curvature),
* ``shm baseline``'s fit of the method (``pipelines.baseline.fit_method_baseline``: rail profile, twin
  templates at 3 speeds × 3 stiffnesses × K zones, leave-one-out refits, fleet calibration),
* the statistic of one pass against the reference (``twin_index``) and the fleet pooling of a window.

Run::

    .venv/bin/python benchmarks/bench_twin.py
"""

from __future__ import annotations

import argparse
import datetime as dt
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

SCENARIO = """
[bridge]
spans_m = [30.0]
E_pa = 3.5e10
I_m4 = 1.6
mass_per_m_kg = 12000.0
damping_ratio = 0.015
elements_per_span = 24
[motion]
speed_mps = 20.0
[track]
profile = "iso8608"
class = "B"
seed = 4
approach_m = 30.0
exit_m = 20.0
[solver]
free_vibration_s = 1.5
[passes]
count = 30
speed_spread_mps = 0.3
mass_spread = 0.03
seed = 1
[[vehicles]]
model = "two_axle"
mass_kg = 4000.0
pitch_inertia_kgm2 = 3600.0
axle_mass_kg = 400.0
stiffness_n_per_m = 3.0e5
damping_ns_per_m = 7.0e3
axle_spacing_m = 3.0
x0_m = -30.0
[[vehicles]]
model = "two_axle"
mass_kg = 4000.0
pitch_inertia_kgm2 = 3600.0
axle_mass_kg = 400.0
stiffness_n_per_m = 3.0e5
damping_ns_per_m = 7.0e3
axle_spacing_m = 3.0
x0_m = -40.0
""" + "".join(f"""
[[sensors]]
name = "v{v + 1}_{dof}"
on = "vehicle"
vehicle = {v}
dof = "{dof}"
quantity = "acceleration"
fs_hz = 200.0
snr_db = 20.0
""" for v in (0, 1) for dof in ("body", "axle1"))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--passes", type=int, default=30)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args(argv)
    from pipelines.baseline import fit_method_baseline
    from pipelines.config import MethodConfig
    from pipelines.selection import select_sensors
    from pipelines.stages.methods import METHODS
    from simulator.run import simulate_pass
    from simulator.scenario import load_scenario

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "s.toml"
        path.write_text(SCENARIO)
        sc = load_scenario(path)
    bundles = [simulate_pass(sc, pass_index=k) for k in range(a.passes + 1)]
    cfg = MethodConfig(name="twin")
    ad = METHODS["twin"]
    sel = select_sensors(cfg, bundles[0].bridge, bundles[0].train)
    n_veh = sum(1 for s in sel.sensors if s.endswith("body"))
    ad.features(bundles[0], cfg, sel)  # warm-up (imports, JIT)
    t_feat = []
    feats = []
    for b in bundles:
        t0 = time.perf_counter()
        feats.append(ad.features(b, cfg, sel))
        t_feat.append(time.perf_counter() - t0)
    t0 = time.perf_counter()
    mb = fit_method_baseline(cfg, feats[:-1], false_alarm_rate=0.01, min_passes=5)
    t_fit = time.perf_counter() - t0
    t_idx = []
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        _, _, det = ad.index(feats[-1], mb.reference, cfg)
        t_idx.append(time.perf_counter() - t0)
    window = [det["zone_statistics"]] * mb.fleet.passes
    t0 = time.perf_counter()
    mb.fleet.pooled(window)
    t_pool = time.perf_counter() - t0
    per_pass = float(np.median(t_feat)) + min(t_idx) + t_pool
    print(f"bench_twin: {dt.datetime.now(dt.UTC):%Y-%m-%d %H:%M} UTC, {platform.machine()}, Python "
          f"{platform.python_version()}; {a.passes} healthy passes, {n_veh} vehicles, "
          f"{len(mb.reference.zone_edges_m)} templates, {mb.reference.position_m.size} positions per vehicle")
    print("| step | time |")
    print("|---|---|")
    print(f"| features of one pass (median) | {np.median(t_feat) * 1e3:.1f} ms |")
    print(f"| statistic of one pass (best of {a.repeat}) | {min(t_idx) * 1e3:.2f} ms |")
    print(f"| fleet pooling of a {mb.fleet.passes}-pass window | {t_pool * 1e3:.3f} ms |")
    print(f"| per pass per vehicle, live | {per_pass / n_veh * 1e3:.1f} ms |")
    print(f"| baseline fit (twin templates, leave-one-out, fleet) | {t_fit:.1f} s |")
    print(f"| baseline fit per healthy pass per vehicle | {t_fit / a.passes / n_veh:.2f} s |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
