"""How well the rail profile estimated from an axle accelerometer matches the true one, per vehicle model.

One noise-free pass at 20 m/s over a 30 m span on an ISO 8608 class B profile (seed 1, given as a track
file), for a quarter car (axle on a tyre spring) and a two-axle vehicle (axles in rigid contact); the
profile is estimated as the twin method does (:func:`shm.damage.track_estimate.axle_curvature`,
:func:`~shm.damage.track_estimate.profile_from_curvature`, 40 m high-pass) and compared with the true
one over 1–40 m wavelengths: correlation and rms ratio, before and after dividing by the axle sensor's
transfer from the rail (:func:`simulator.twin.deconvolve_axles`). The estimator assumes a wheel in
contact with the rail; a tyre between rail and axle breaks that assumption near the axle's own frequency.

Run::

    .venv/bin/python benchmarks/track_estimate_check.py
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

VEHICLES = {
    "quarter_car": {"model": "quarter_car", "mass_kg": 6503.0, "stiffness_n_per_m": 177808.0,
                    "damping_ns_per_m": 8433.0, "axle_mass_kg": 962.4, "tyre_stiffness_n_per_m": 6256570.0,
                    "tyre_damping_ns_per_m": 15519.6, "x0_m": -30.0},
    "two_axle": {"model": "two_axle", "mass_kg": 5215.0, "pitch_inertia_kgm2": 6263.0, "axle_mass_kg": 456.0,
                 "stiffness_n_per_m": 793899.0, "damping_ns_per_m": 13118.0, "axle_spacing_m": 3.65, "x0_m": -30.0},
}


def main() -> int:
    from shm.damage.track_estimate import axle_curvature, profile_from_curvature
    from shm.dsp.filters import butter_sos, filtfilt
    from simulator.irregularity import random_profile
    from simulator.run import simulate_pass
    from simulator.scenario import load_scenario
    from simulator.toml_write import dumps
    from simulator.twin import axle_transfer, deconvolve_axles

    dx = 0.125
    prof = random_profile("iso8608", "B", x_start_m=-60, x_end_m=80, rng=np.random.default_rng(1), dx_m=0.05)
    x = prof.x_m
    z = prof.elevation_m(x)
    print("| vehicle | correlation with the true profile (1–40 m) | rms estimated / true | after deconvolving "
          "the axle's transfer: correlation | rms ratio |")
    print("|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        track = Path(tmp) / "profile.csv"
        np.savetxt(track, np.c_[x, z], delimiter=",", header="x_m,z_m", comments="")
        for name, veh in VEHICLES.items():
            data = {"name": "track estimate check",
                    "bridge": {"spans_m": [30.0], "E_pa": 3.5e10, "I_m4": 1.5, "mass_per_m_kg": 12000.0,
                               "elements_per_span": 24},
                    "motion": {"speed_mps": 20.0},
                    "track": {"profile": "file", "file": str(track), "approach_m": 30.0, "exit_m": 20.0},
                    "solver": {"free_vibration_s": 0.5}, "vehicles": [veh],
                    "sensors": [{"name": "ax", "on": "vehicle", "vehicle": 0, "dof": "axle1",
                                 "quantity": "acceleration", "fs_hz": 200.0}]}
            path = Path(tmp) / f"{name}.toml"
            path.write_text(dumps(data))
            sc = load_scenario(path)
            b = simulate_pass(sc)
            ac = axle_curvature(b, sensors=["ax"], x_start_m=-15.0, x_end_m=38.0, dx_m=dx)
            ex, ez = profile_from_curvature([ac], wavelength_max_m=40.0)
            sos_hp = butter_sos(fs_hz=1 / dx, f_low_hz=1 / 40.0, order=2)
            sos_lp = butter_sos(fs_hz=1 / dx, f_high_hz=1.0, order=4)
            true = filtfilt(filtfilt(np.interp(ex, x, z), sos=sos_hp), sos=sos_lp)
            est = filtfilt(ez, sos=sos_lp)
            keep = slice(40, -40)  # away from the filters' edges
            axle = [s for s in b.train.sensors if s.name == "ax"]
            inverse = deconvolve_axles(ex, ez, lambda k, sc=sc, axle=axle: axle_transfer(sc, axle, k, 20.0))
            dec = filtfilt(inverse, sos=sos_lp)
            cells = []
            for e in (est, dec):
                cells += [f"{float(np.corrcoef(e[keep], true[keep])[0, 1]):.3f}",
                          f"{np.std(e[keep]) / np.std(true[keep]):.2f}"]
            print(f"| {name} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
