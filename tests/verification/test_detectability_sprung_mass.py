"""``shm detectability`` on a sprung mass over a simply supported 16 m beam, against Monte Carlo.

Scenario: 16 m span, 16 elements, one sprung mass (10 t on 1.6 MN/m, f_v ≈ 2 Hz) at 20 m/s, a body
accelerometer with SNR 20 dB and a mid-span accelerometer with σ = 0.02 m/s², both at 200 Hz; small
spreads of speed, load and temperature so that the response is linear over them. Damage: D = 0.01 over
6–10 m.

Oracles:

1. Known signal (no nuisance): the test simulates the noise-free healthy and damaged nominal passes
   itself, computes ``d′₀ = ‖s/σ‖`` with σ from its own reading of the noise model, and runs a brute-force
   Monte Carlo of the matched filter on passes noised by the simulator's own
   :func:`simulator.sensors.add_noise` (each state with the σ of its own record, as the simulator does):
   the empirical AUC ``P(T_d > T_h)`` over independent pairs (a binomial proportion), for one pass and
   for 5-pass averages, agrees with the command's ``Φ(d′₀·√N/√2)`` within 4 binomial σ.
2. Nuisances: the command's invariant detector, applied to passes simulated at the simulator's own random
   operating points (not the finite-difference points), ignores the nuisances (spread of the noise-free
   statistic ≪ its noise σ), separates the states by d′, and its AUC with noise agrees with ``Φ(d′/√2)``;
   the random-nuisance detector's AUC agrees with ``Φ(d′_r/√2)``. The sampling error is cluster-robust
   (several noise draws per simulated pair).
"""

from __future__ import annotations

import dataclasses
import math
import subprocess
import time
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from shm.damage.detectability import invariant_detector, random_nuisance_detector
from simulator.detectability import group_problem, sensitivities
from simulator.run import simulate_pass
from simulator.scenario import DamageZone, Scenario, load_scenario
from simulator.sensors import add_noise

SPAN_M = 16.0
ZONE = DamageZone(x_start_m=6.0, x_end_m=10.0, severity=0.01)
SCENARIO = f"""
name = "sprung mass over a simply supported 16 m beam"
[bridge]
spans_m = [{SPAN_M}]
E_pa = 3.5e10
I_m4 = 0.6
mass_per_m_kg = 9000.0
elements_per_span = 16
damping_ratio = 0.02
temperature_coefficient_per_c = -0.003
[[vehicles]]
model = "sprung_mass"
mass_kg = 10000.0
stiffness_n_per_m = 1.6e6
damping_ns_per_m = 8.0e3
[motion]
speed_mps = 20.0
[track]
approach_m = 0.0
exit_m = 0.0
[solver]
free_vibration_s = 0.5
[passes]
speed_spread_mps = 0.05
mass_spread = 0.01
temperature_spread_c = 1.0
seed = 4
[[sensors]]
name = "body_acc"
on = "vehicle"
dof = "body"
quantity = "acceleration"
fs_hz = 200.0
snr_db = 20.0
[[sensors]]
name = "mid_acc"
on = "bridge"
x_m = {SPAN_M / 2}
quantity = "acceleration"
fs_hz = 200.0
noise_std = 0.02
"""
GROUPS = {"vehicle": ("body_acc",), "bridge": ("mid_acc",), "all": ("body_acc", "mid_acc")}
POOLED = 5
N_PAIRS = 3000  # independent (healthy, damaged) pairs of the known-signal Monte Carlo
BINOMIAL_SIGMAS = 4.0  # an empirical AUC is a binomial proportion; 4 σ: ~6e-5 two-sided false failure
CLOSED_FORM_RTOL = 1e-9  # the command and the test simulate the same nominal passes on the same grid
N_SIMULATED = 60  # random-operating-point passes per state (nuisance part)
N_NOISE = 60  # noise draws per simulated pair
INVARIANCE_TOL = 0.3  # nuisance spread of the noise-free invariant statistic, in its noise σ: adds <= 9 % to its
# variance (<= 4.5 % to d′); second-order cross terms of speed and temperature give ~0.2 with both sensors
SEPARATION_ATOL = 0.05  # mean separation against d′, in noise σ (cross terms of damage and nuisances)


@pytest.fixture(scope="module")
def scenario_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("detectability") / "sprung_mass_16m.toml"
    path.write_text(SCENARIO)
    return path


@pytest.fixture(scope="module")
def table(scenario_file: Path) -> pd.DataFrame:
    """The command's CSV table, indexed by sensor group."""
    import sys

    exe = Path(sys.executable).parent / "shm"
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "shm.cli.main"]
    out = scenario_file.with_suffix(".csv")
    t0 = time.perf_counter()
    proc = subprocess.run([*cmd, "detectability", str(scenario_file), "--damage",
                           f"{ZONE.x_start_m}:{ZONE.x_end_m}:{ZONE.severity}", "--passes-pooled", f"1,{POOLED}",
                           "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    print(proc.stdout, f"(command: {time.perf_counter() - t0:.2f} s)")
    assert "warning" not in proc.stdout  # the spreads are small enough for the linear model
    return pd.read_csv(out).set_index("group")


def quiet(scenario: Scenario) -> Scenario:
    """No sensor noise (the test adds it), no operational spread (the nominal pass)."""
    sensors = tuple(dataclasses.replace(s, snr_db=None, noise_std=None) for s in scenario.sensors)
    return dataclasses.replace(scenario, sensors=sensors, passes=dataclasses.replace(
        scenario.passes, speed_spread_mps=0.0, mass_spread=0.0, temperature_spread_c=0.0))


def clean(scenario: Scenario, damage: tuple[DamageZone, ...], *, pass_index: int = 0) -> dict[str, np.ndarray]:
    s = dataclasses.replace(scenario, bridge=dataclasses.replace(scenario.bridge, damage=damage))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        b = simulate_pass(s, pass_index=pass_index)
    return {n: r.samples for n, r in b.records.items()}


@pytest.fixture(scope="module")
def nominal(scenario_file: Path) -> tuple[Scenario, dict[str, np.ndarray], dict[str, np.ndarray]]:
    sc = load_scenario(scenario_file)
    q = quiet(sc)
    return sc, clean(q, ()), clean(q, (ZONE,))


def sigma_of(scenario: Scenario, name: str, y: np.ndarray) -> float:
    cfg = next(s for s in scenario.sensors if s.name == name)
    if cfg.snr_db is not None:
        return float(np.sqrt(np.mean(y**2))) * 10 ** (-cfg.snr_db / 20)
    assert cfg.noise_std is not None
    return float(cfg.noise_std)


def binomial_tolerance(p: float, n: int) -> float:
    return BINOMIAL_SIGMAS * math.sqrt(p * (1 - p) / n)


@pytest.mark.parametrize("group", list(GROUPS))
def test_known_signal_limit_matches_closed_form(group: str, table: pd.DataFrame, nominal) -> None:  # type: ignore[no-untyped-def]
    sc, y0, yd = nominal
    d0 = math.sqrt(sum(float(np.sum(((yd[n] - y0[n]) / sigma_of(sc, n, y0[n])) ** 2)) for n in GROUPS[group]))
    assert table.at[group, "d_prime_no_nuisance"] == pytest.approx(d0, rel=CLOSED_FORM_RTOL)
    assert 1.0 < d0 < 3.0  # a Monte Carlo with an AUC well inside (0.5, 1)


@pytest.mark.parametrize("group", list(GROUPS))
def test_known_signal_auc_matches_monte_carlo(group: str, table: pd.DataFrame, nominal) -> None:  # type: ignore[no-untyped-def]
    sc, y0, yd = nominal
    cfg = {s.name: (i, s) for i, s in enumerate(sc.sensors)}
    for n_pooled in (1, POOLED):
        t_h = np.zeros(N_PAIRS)
        t_d = np.zeros(N_PAIRS)
        for name in GROUPS[group]:
            i, s = cfg[name]
            sig = sigma_of(sc, name, y0[name])
            w = (yd[name] - y0[name]) / sig**2  # matched filter of the known signal
            for state, y, acc in ((0, y0[name], t_h), (1, yd[name], t_d)):
                rng = np.random.default_rng([7, n_pooled, i, state])
                # the simulator's own noise: σ from the rms of this state's clean record (tiling keeps it)
                x = add_noise(np.tile(y, (N_PAIRS * n_pooled, 1)), rng=rng, snr_db=s.snr_db, noise_std=s.noise_std)
                acc += ((x - y0[name]) @ w).reshape(N_PAIRS, n_pooled).mean(axis=1)
        auc = float(np.mean(t_d > t_h))
        limit = float(table.at[group, f"auc_no_nuisance_n{n_pooled}"])
        print(f"{group} N={n_pooled}: Monte Carlo AUC {auc:.4f}, limit {limit:.4f}, d′₀ from the Monte Carlo "
              f"{(t_d.mean() - t_h.mean()) / math.sqrt(0.5 * (t_d.var() + t_h.var())) * math.sqrt(1 / n_pooled):.4f}"
              f", tool {table.at[group, 'd_prime_no_nuisance']:.4f}")
        assert auc == pytest.approx(limit, abs=binomial_tolerance(limit, N_PAIRS))


@pytest.fixture(scope="module")
def simulated(scenario_file: Path):  # type: ignore[no-untyped-def]
    """Noise-free passes at the simulator's own random operating points, healthy and damaged (other draws)."""
    sc = load_scenario(scenario_file)
    sens = sensitivities(sc, ZONE)
    base = dataclasses.replace(sc, sensors=tuple(dataclasses.replace(s, snr_db=None, noise_std=None)
                                                 for s in sc.sensors),
                               solver=dataclasses.replace(sc.solver, dt_s=sens.dt_s, t_end_s=sens.t_end_s))
    damaged = dataclasses.replace(base, passes=dataclasses.replace(base.passes, seed=base.passes.seed + 1000))
    healthy = [clean(base, (), pass_index=k) for k in range(N_SIMULATED)]
    broken = [clean(damaged, (ZONE,), pass_index=k) for k in range(N_SIMULATED)]
    return sc, sens, healthy, broken


@pytest.mark.parametrize("group", list(GROUPS))
def test_invariant_detector_achieves_the_limit_on_simulated_passes(group: str, table: pd.DataFrame,  # type: ignore[no-untyped-def]
                                                                   simulated) -> None:
    sc, sens, healthy, broken = simulated
    names = GROUPS[group]
    pr = group_problem(sens, names)
    d = float(table.at[group, "d_prime"])
    d_r = float(table.at[group, "d_prime_random"])
    w = invariant_detector(pr.signal, noise_std=pr.noise_std, sensitivities=pr.sensitivities)
    w_r = random_nuisance_detector(pr.signal, noise_std=pr.noise_std, sensitivities=pr.sensitivities,
                                   spreads=pr.spreads)

    def stack(passes: list[dict[str, np.ndarray]]) -> np.ndarray:
        return np.array([np.concatenate([p[n] for n in names]) for p in passes])

    yh, yd = stack(healthy), stack(broken)
    th, td = yh @ w, yd @ w
    matched = invariant_detector(pr.signal, noise_std=pr.noise_std)  # ignores the nuisances: for contrast
    print(f"{group}: d′ {d:.4f}, separation {td.mean() - th.mean():.4f}, nuisance spread of T {th.std():.4f} "
          f"(of the matched filter's: {np.std(yh @ matched):.3g})")
    assert max(th.std(), td.std()) < INVARIANCE_TOL
    assert td.mean() - th.mean() == pytest.approx(d, abs=SEPARATION_ATOL)
    cfg = {s.name: (i, s) for i, s in enumerate(sc.sensors)}
    for weights, column in ((w, "auc_n1"), (w_r, "auc_random_n1")):
        stats = []
        for state, passes in ((0, healthy), (1, broken)):
            t = np.zeros((N_SIMULATED, N_NOISE))
            start = 0
            for name in names:
                i, s = cfg[name]
                seg = weights[start:start + passes[0][name].size]
                start += seg.size
                for k, p in enumerate(passes):
                    rng = np.random.default_rng([11, state, i, k])
                    x = add_noise(np.tile(p[name], (N_NOISE, 1)), rng=rng, snr_db=s.snr_db, noise_std=s.noise_std)
                    t[k] += x @ seg
            stats.append(t)
        wins = (stats[1] > stats[0]).astype(float)  # pair k: healthy pass k against damaged pass k
        auc = float(wins.mean())
        err = float(wins.mean(axis=1).std(ddof=1)) / math.sqrt(N_SIMULATED)  # cluster-robust: pairs are independent
        limit = float(table.at[group, column])
        print(f"{group} {column}: achieved AUC {auc:.4f} ± {err:.4f}, limit {limit:.4f} (d′_r {d_r:.4f})")
        assert auc == pytest.approx(limit, abs=BINOMIAL_SIGMAS * err)
