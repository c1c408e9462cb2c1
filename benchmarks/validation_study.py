"""Monte Carlo validation of the damage methods on simulated passes; writes the table of docs/validation.md.

Set-up (one "environment" = track × noise × nominal speed):

* bridge: 25 m simply supported beam, E = 2.87 GPa, I = 2.90 m^4, m = 2303 kg/m (Yang & Yau benchmark,
  f1 = 4.78 Hz), 2 % damping, 50 elements;
* train: two sprung masses (5750 kg, 1.595 MN/m, 10 kN·s/m) 6.5 m apart (f·d/v ≈ 1.4-1.9 over the speeds:
  away from the TSM blind speeds v = d·f_b/k);
* sensors: body accelerations of both vehicles (1 kHz; the CWT index of the first vehicle alone and of
  both combined, ``shm.damage.cwt_index.combine_indices``), bridge acceleration at 0.4 L (500 Hz), nine
  rotation sensors every L/8 (200 Hz); white noise at the environment's SNR on every sensor;
* passes: speed = nominal + N(0, 0.3) m/s per pass; the same track profile on every pass;
* per environment: ``--baseline`` healthy passes fit the references and baselines, ``--healthy`` further
  healthy passes and ``--damaged`` passes per (severity, position) are scored;
* damage: stiffness loss 10/20/30 % over a 2 m zone centred at 0.3 L, 0.5 L, 0.7 L.

The "band" index combines both vehicles' body CWTs over wavelengths 2.5-8 m (20 samples per shortest
wavelength, cubic speed reference, 2 m indicator window). Thresholds are the baseline's Student-t
prediction bounds at each pass's speed (leverage term); healthy test passes outside the baseline speed
range are counted ("out of range").

Reported per method: ROC AUC (scikit-learn) damaged vs healthy per severity (per pass; for the CWT body
index also on batches of 4 passes averaged, Bowe et al.'s batch form), detection rate at the
baseline threshold for a 1 % per-pass false-alarm rate with the realised false-alarm rate, mean and largest
localisation error (CWT, CADR), and for TSM the bridge-frequency error with and without subtraction
on healthy passes.

Run::

    .venv/bin/python benchmarks/validation_study.py --workers 2 --out docs/validation_table.md

``--quick`` shrinks the study for a smoke run. The script prints the markdown table and, with ``--out``,
writes it.
"""

from __future__ import annotations

import argparse
import datetime as dt
import itertools
import multiprocessing as mp
import platform
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from sklearn.metrics import roc_auc_score

from shm.config import bind
from shm.damage.baseline import fit_baseline, score_pass
from shm.damage.cadr import cadr_damage_index, cadr_features, cadr_reference
from shm.damage.cwt_index import combine_indices, cwt_damage_index, cwt_features, cwt_reference
from shm.damage.frequencies import simply_supported_frequency_hz
from shm.damage.if_index import if_damage_index, if_features, if_reference
from shm.damage.tsm import tsm_features
from shm.dsp.ssq import warm_up

L_M = 25.0
BRIDGE = dict(E_pa=2.87e9, I_m4=2.90, mass_per_m_kg=2303.0)
F1_HZ = simply_supported_frequency_hz(span_m=L_M, **BRIDGE)
SPACING_M = 6.5
ZONE_M = 2.0
POSITIONS = (0.3, 0.5, 0.7)
SEVERITIES = (0.1, 0.2, 0.3)
TRACKS = (("smooth", "A"), ("iso8608", "A"), ("fra", "6"), ("german_low", "A"), ("iso8608", "C"))
SNRS = (40.0, 20.0, 10.0)
SPEEDS = (16.0, 22.0)
FALSE_ALARM = 0.01
BATCH = 4  # passes averaged in the batch form of the CWT index
BATCH_DRAWS = 60  # random healthy batches drawn per environment

# Detection indices: name -> (method, larger-is-damage).
INDICES = ("cwt_contact", "cwt_body", "cwt_both", "cwt_band", "if_traverse", "if_leaving", "if_peak", "cadr", "tsm")
# Band-limited position-domain CWT of both vehicles (wavelengths spanning v/f_b and v/f_v at the study's
# speeds, 20 samples per shortest wavelength), a cubic speed reference, and the indicator averaged over a
# window of the zone length. Chosen on ISO A / SNR 20 dB draws with other seeds (docs/validation.md).
BAND = dict(contact=False, wavelength_min_m=2.5, wavelength_max_m=8.0, n_scales=12, samples_per_wavelength=20.0)
BAND_WINDOW_M = 2.0
BAND_DEGREE = 3  # speed-polynomial degree of the band index's reference
LABELS = {
    "cwt_contact": "CWT, contact point (train)",
    "cwt_body": "CWT, body (train)",
    "cwt_both": "CWT, body, both vehicles (train)",
    "cwt_band": "CWT, body, both, 2.5-8 m band, 2 m window (train)",
    "if_traverse": "SSQ IF δ, traverse (bridge)",
    "if_leaving": "SSQ IF, leaving f (bridge)",
    "if_peak": "leaving f, spectral peak (bridge)",
    "cadr": "CADR (bridge)",
    "tsm": "TSM frequency (train)",
}


def scenario(*, track: tuple[str, str], snr_db: float, speed_mps: float, seed: int,
             damage: tuple[float, float] | None) -> Any:
    """The study scenario (bound like a scenario file, so every key is validated)."""
    from simulator.scenario import Scenario, _rename_class

    sensors: list[dict[str, Any]] = [
        dict(name="body0", on="vehicle", vehicle=0, dof="body", quantity="acceleration", fs_hz=1000.0),
        dict(name="body1", on="vehicle", vehicle=1, dof="body", quantity="acceleration", fs_hz=1000.0),
        dict(name="acc", on="bridge", x_m=0.4 * L_M, quantity="acceleration", fs_hz=500.0),
    ]
    sensors += [dict(name=f"rot{k}", on="bridge", x_m=float(x), quantity="rotation", fs_hz=200.0)
                for k, x in enumerate(np.linspace(0.0, L_M, 9))]
    for s in sensors:
        s["snr_db"] = snr_db
    zones = []
    if damage is not None:
        centre, severity = damage
        zones.append(dict(x_start_m=centre * L_M - ZONE_M / 2, x_end_m=centre * L_M + ZONE_M / 2, severity=severity))
    vehicle = dict(model="sprung_mass", mass_kg=5750.0, stiffness_n_per_m=1.595e6, damping_ns_per_m=1.0e4)
    data = dict(
        name="validation",
        bridge=dict(spans_m=[L_M], damping_ratio=0.02, elements_per_span=50, damage=zones, **BRIDGE),
        vehicles=[dict(vehicle, x0_m=-20.0), dict(vehicle, x0_m=-20.0 - SPACING_M)],
        motion=dict(speed_mps=speed_mps),
        track=dict(profile=track[0], track_class=track[1], seed=7, approach_m=40.0, exit_m=30.0),
        solver=dict(free_vibration_s=2.5),
        sensors=sensors,
        passes=dict(count=1, speed_spread_mps=0.3, seed=seed),
    )
    return bind(Scenario, _rename_class(data), file="<validation>")


@dataclass(frozen=True)
class Env:
    track: tuple[str, str]
    snr_db: float
    speed_mps: float
    n_baseline: int
    n_healthy: int
    n_damaged: int
    seed_offset: int = 0


def _features(simulated: Any) -> dict[str, Any]:
    """The methods' features of one simulated pass (its bundle), and its true speed (from its truth)."""
    bundle = simulated.bundle
    out: dict[str, Any] = {"speed": float(simulated.truth.operational["speed_mps"])}
    for key, fn in (
        ("cwt_contact", lambda: cwt_features(bundle, sensor="body0")),
        ("cwt_body", lambda: cwt_features(bundle, sensor="body0", contact=False)),
        ("cwt_body1", lambda: cwt_features(bundle, sensor="body1", contact=False)),
        ("band0", lambda: cwt_features(bundle, sensor="body0", **BAND)),
        ("band1", lambda: cwt_features(bundle, sensor="body1", **BAND)),
        ("if", lambda: if_features(bundle, sensor="acc")),
        ("cadr", lambda: cadr_features(bundle)),
        ("tsm", lambda: tsm_features(bundle, front="body0", rear="body1")),
    ):
        try:
            out[key] = fn()
        except (ValueError, FloatingPointError) as exc:  # a method failing on a pass is counted, not fatal
            out[key] = exc
    return out


def _band_reference(features: Any) -> Any:
    return cwt_reference(features, speed_degree=BAND_DEGREE)


def _ok(x: Any) -> bool:
    return not isinstance(x, Exception)


def run_env(env: Env) -> dict[str, Any]:
    """Simulate, extract and score every pass of one environment; returns the per-pass indices."""
    from simulator.run import simulate_pass_with_truth

    warnings.simplefilter("ignore", RuntimeWarning)
    warm_up()
    t0 = time.perf_counter()
    seed_base = 1000 * int(env.speed_mps) + int(env.snr_db) + env.seed_offset

    def passes(damage: tuple[float, float] | None, n: int, seed: int) -> list[dict[str, Any]]:
        sc = scenario(track=env.track, snr_db=env.snr_db, speed_mps=env.speed_mps, seed=seed, damage=damage)
        return [_features(simulate_pass_with_truth(sc, pass_index=k)) for k in range(n)]

    base = passes(None, env.n_baseline, seed_base)
    test_h = passes(None, env.n_healthy, seed_base + 100)
    test_d = {(c, s): passes((c, s), env.n_damaged, seed_base + 200 + 10 * i)
              for i, (c, s) in enumerate(itertools.product(POSITIONS, SEVERITIES))}

    def make_refs(ps: list[dict[str, Any]]) -> dict[str, Any]:
        refs: dict[str, Any] = {}
        for key, fn in (("cwt_contact", cwt_reference), ("cwt_body", cwt_reference), ("cwt_body1", cwt_reference),
                        ("band0", _band_reference), ("band1", _band_reference),
                        ("if", if_reference), ("cadr", cadr_reference)):
            good = [p[key] for p in ps if _ok(p[key])]
            refs[key] = fn(good) if len(good) >= 4 else None
        f = [p["tsm"].frequency_hz for p in ps if _ok(p["tsm"])]
        refs["tsm"] = float(np.mean(f)) if f else float("nan")
        return refs

    def indices(p: dict[str, Any], refs: dict[str, Any]) -> dict[str, float]:
        v: dict[str, float] = {k: np.nan for k in INDICES}
        loc: dict[str, float] = {"cwt_contact": np.nan, "cwt_band": np.nan, "cadr": np.nan}
        cwt_ix: dict[str, Any] = {}
        for key in ("cwt_contact", "cwt_body", "cwt_body1"):
            if _ok(p[key]) and refs[key] is not None:
                cwt_ix[key] = ix = cwt_damage_index(p[key], refs[key])
                if key != "cwt_body1":
                    v[key] = ix.severity
                if key == "cwt_contact":
                    loc[key] = ix.location_m
        if "cwt_body" in cwt_ix and "cwt_body1" in cwt_ix:
            v["cwt_both"] = combine_indices([cwt_ix["cwt_body"], cwt_ix["cwt_body1"]]).severity
        band = [cwt_damage_index(p[k], refs[k], window_m=BAND_WINDOW_M) for k in ("band0", "band1")
                if _ok(p[k]) and refs[k] is not None]
        if len(band) == 2:
            cb = combine_indices(band)
            v["cwt_band"], loc["cwt_band"] = cb.severity, cb.location_m
        if _ok(p["if"]) and refs["if"] is not None:
            ix = if_damage_index(p["if"], refs["if"])
            v["if_traverse"], v["if_leaving"], v["if_peak"] = ix.delta, ix.leaving_shift, ix.leaving_peak_shift
        if _ok(p["cadr"]) and refs["cadr"] is not None:
            ix = cadr_damage_index(p["cadr"], refs["cadr"])
            v["cadr"], loc["cadr"] = ix.index, ix.location_m
        if _ok(p["tsm"]):
            v["tsm"] = (refs["tsm"] - p["tsm"].frequency_hz) / refs["tsm"]
        return {**v, **{f"loc_{k}": x for k, x in loc.items()}, "speed": p["speed"]}

    refs_all = make_refs(base)
    # Baseline passes are scored out-of-sample (leave-one-out), as shm.damage.baseline.leave_one_out does.
    rows_b = [indices(p, make_refs(base[:i] + base[i + 1:])) for i, p in enumerate(base)]
    rows_h = [indices(p, refs_all) for p in test_h]
    rows_d = {k: [indices(p, refs_all) for p in ps] for k, ps in test_d.items()}
    # Batch form (Bowe et al. average several runs): coefficients of BATCH passes averaged, then indexed.
    rng = np.random.default_rng(seed_base)
    batch_h: list[float] = []
    batch_d: dict[float, list[float]] = {s: [] for s in SEVERITIES}
    if refs_all["cwt_body"] is not None:
        good_h = [p["cwt_body"] for p in test_h if _ok(p["cwt_body"])]
        for _ in range(BATCH_DRAWS):
            pick = rng.choice(len(good_h), size=min(BATCH, len(good_h)), replace=False)
            batch_h.append(cwt_damage_index([good_h[i] for i in pick], refs_all["cwt_body"]).severity)
        for (_c, sev), ps in test_d.items():
            good = [p["cwt_body"] for p in ps if _ok(p["cwt_body"])]
            for combo in itertools.combinations(range(len(good)), min(BATCH, len(good))):
                batch_d[sev].append(cwt_damage_index([good[i] for i in combo], refs_all["cwt_body"]).severity)
    tsm_err = [(abs(p["tsm"].frequency_hz - F1_HZ), abs(p["tsm"].frequency_single_hz - F1_HZ))
               for p in base + test_h if _ok(p["tsm"])]
    failures = {k: sum(not _ok(p[k]) for p in base + test_h + [q for ps in test_d.values() for q in ps])
                for k in ("cwt_contact", "cwt_body", "cwt_body1", "band0", "band1", "if", "cadr", "tsm")}
    return dict(env=env, base=rows_b, healthy=rows_h, damaged=rows_d, tsm_err=tsm_err, failures=failures,
                batch_h=batch_h, batch_d=batch_d, seconds=time.perf_counter() - t0)


def _auc(h: list[float], d: list[float]) -> float:
    h_ = [x for x in h if np.isfinite(x)]
    d_ = [x for x in d if np.isfinite(x)]
    if len(h_) < 2 or len(d_) < 2:
        return float("nan")
    return float(roc_auc_score([0] * len(h_) + [1] * len(d_), h_ + d_))


def summarise(res: dict[str, Any]) -> dict[str, Any]:
    """AUC, detection at the 1 % threshold, localisation and TSM errors of one environment."""
    out: dict[str, Any] = {"env": res["env"], "failures": res["failures"], "seconds": res["seconds"]}
    base = res["base"]
    for key in INDICES:
        bv = np.array([r[key] for r in base])
        ok = np.isfinite(bv)
        bl = None
        if ok.sum() >= 5:
            bl = fit_baseline({key: bv[ok]}, {"speed_mps": np.array([r["speed"] for r in base])[ok]},
                              false_alarm_rate=FALSE_ALARM)

        def alarm(r: dict[str, float], bl: Any = bl, key: str = key) -> float:
            if bl is None or not np.isfinite(r[key]):
                return float("nan")
            return float(score_pass(bl, {key: r[key]}, {"speed_mps": r["speed"]}).alarm)

        fa = np.nanmean([alarm(r) for r in res["healthy"]]) if bl is not None else float("nan")
        out[f"{key}/fa"] = fa
        out[f"{key}/oor"] = (sum(bool(score_pass(bl, {key: r[key]}, {"speed_mps": r["speed"]}).extrapolated)
                                 for r in res["healthy"] if np.isfinite(r[key])) if bl is not None else 0)
        for sev in SEVERITIES:
            d_rows = [r for (c, s), rows in res["damaged"].items() if s == sev for r in rows]
            out[f"{key}/auc/{sev}"] = _auc([r[key] for r in res["healthy"]], [r[key] for r in d_rows])
            out[f"{key}/pod/{sev}"] = np.nanmean([alarm(r) for r in d_rows]) if bl is not None else float("nan")
    for sev in SEVERITIES:
        out[f"batch/auc/{sev}"] = _auc(res["batch_h"], res["batch_d"][sev])
    for key in ("cwt_contact", "cwt_band", "cadr"):
        for sev in SEVERITIES:
            err = [abs(r[f"loc_{key}"] - c * L_M) for (c, s), rows in res["damaged"].items() if s == sev
                   for r in rows if np.isfinite(r[f"loc_{key}"])]
            out[f"loc/{key}/{sev}"] = float(np.mean(err)) if err else float("nan")
            out[f"locmax/{key}/{sev}"] = float(np.max(err)) if err else float("nan")
    e = np.array(res["tsm_err"]) if res["tsm_err"] else np.full((1, 2), np.nan)
    out["tsm/err_sub"], out["tsm/err_single"] = float(np.mean(e[:, 0])), float(np.mean(e[:, 1]))
    return out


def _fmt(x: float, digits: int = 2) -> str:
    return "—" if not np.isfinite(x) else f"{x:.{digits}f}"


def _track_name(track: tuple[str, str]) -> str:
    return {"smooth": "smooth", "german_low": "German low"}.get(track[0], f"{track[0].upper()} {track[1]}"
                                                                 if track[0] == "fra" else f"ISO {track[1]}")


def table(summaries: list[dict[str, Any]], *, header: str) -> str:
    """The markdown tables of docs/validation.md."""
    lines = [header, ""]
    lines += ["### Detection: ROC AUC damaged vs healthy (10 / 20 / 30 % damage)", "",
              "| track | SNR dB | v m/s | " + " | ".join(LABELS[k] for k in INDICES) + " |",
              "|---|---|---|" + "---|" * len(INDICES)]
    for s in summaries:
        e = s["env"]
        cells = [" / ".join(_fmt(s[f"{k}/auc/{sev}"]) for sev in SEVERITIES) for k in INDICES]
        lines.append(f"| {_track_name(e.track)} | {e.snr_db:.0f} | {e.speed_mps:.0f} | " + " | ".join(cells) + " |")
    lines += ["", f"### Batch form: ROC AUC of the CWT body index on batches of {BATCH} passes (10 / 20 / 30 %)", "",
              "| track | SNR dB | v m/s | CWT, body, batch (train) |", "|---|---|---|---|"]
    for s in summaries:
        e = s["env"]
        cells = " / ".join(_fmt(s[f"batch/auc/{sev}"]) for sev in SEVERITIES)
        lines.append(f"| {_track_name(e.track)} | {e.snr_db:.0f} | {e.speed_mps:.0f} | {cells} |")
    lines += ["", f"### Detection rate at the baseline threshold (per-pass false-alarm rate {FALSE_ALARM:.0%}),"
              " 20 % damage; realised false-alarm rate in brackets; healthy test passes outside the baseline"
              " speed range (scored with the leverage-widened threshold, flagged out of range)", "",
              "| track | SNR dB | v m/s | out of range | " + " | ".join(LABELS[k] for k in INDICES) + " |",
              "|---|---|---|---|" + "---|" * len(INDICES)]
    for s in summaries:
        e = s["env"]
        cells = [f"{_fmt(s[f'{k}/pod/0.2'])} ({_fmt(s[f'{k}/fa'])})" for k in INDICES]
        lines.append(f"| {_track_name(e.track)} | {e.snr_db:.0f} | {e.speed_mps:.0f} | {s['cwt_body/oor']} | "
                     + " | ".join(cells) + " |")
    lines += ["", "### Localisation: mean error, m (% of span) [largest error, m], 10 / 20 / 30 % damage", "",
              "| track | SNR dB | v m/s | CWT, contact point | CWT, body, both, band | CADR |",
              "|---|---|---|---|---|---|"]
    for s in summaries:
        e = s["env"]
        cells = [" / ".join(f"{_fmt(s[f'loc/{k}/{sev}'], 1)} ({_fmt(100 * s[f'loc/{k}/{sev}'] / L_M, 0)}) "
                            f"[{_fmt(s[f'locmax/{k}/{sev}'], 1)}]" for sev in SEVERITIES)
                 for k in ("cwt_contact", "cwt_band", "cadr")]
        lines.append(f"| {_track_name(e.track)} | {e.snr_db:.0f} | {e.speed_mps:.0f} | " + " | ".join(cells) + " |")
    lines += ["", f"### TSM: mean |f − f1| on healthy passes, Hz (f1 = {F1_HZ:.3f} Hz)", "",
              "| track | SNR dB | v m/s | with subtraction | single vehicle | ratio |", "|---|---|---|---|---|---|"]
    for s in summaries:
        e = s["env"]
        ratio = s["tsm/err_sub"] / s["tsm/err_single"] if s["tsm/err_single"] > 0 else float("nan")
        lines.append(f"| {_track_name(e.track)} | {e.snr_db:.0f} | {e.speed_mps:.0f} | {_fmt(s['tsm/err_sub'])} | "
                     f"{_fmt(s['tsm/err_single'])} | {_fmt(ratio)} |")
    fails = {k: sum(s["failures"][k] for s in summaries) for k in summaries[0]["failures"]} if summaries else {}
    lines += ["", "Passes on which a method raised (counted, scored as missing): "
              + ", ".join(f"{k} {v}" for k, v in fails.items()), ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--baseline", type=int, default=15, help="healthy passes per environment for references")
    ap.add_argument("--healthy", type=int, default=20, help="healthy test passes per environment")
    ap.add_argument("--damaged", type=int, default=6, help="passes per (severity, position)")
    ap.add_argument("--quick", action="store_true", help="ISO A and ISO C at SNR 20 dB, one speed, few passes")
    ap.add_argument("--only", default=None, help="restrict to environments 'track:class:snr_db' (comma-separated),"
                    " e.g. iso8608:A:20")
    ap.add_argument("--seed-offset", type=int, default=0, help="added to every pass seed (an independent draw)")
    ap.add_argument("--out", type=Path, default=None, help="write the markdown table here")
    args = ap.parse_args(argv)
    tracks, snrs, speeds = TRACKS, SNRS, SPEEDS
    if args.quick:
        tracks, snrs, speeds = (("iso8608", "A"), ("iso8608", "C")), (20.0,), (22.0,)
        args.baseline, args.healthy, args.damaged = 10, 8, 4
    envs = [Env(track=t, snr_db=s, speed_mps=v, n_baseline=args.baseline, n_healthy=args.healthy,
                n_damaged=args.damaged, seed_offset=args.seed_offset) for t in tracks for s in snrs for v in speeds]
    if args.only:
        keep = {tuple(x.split(":")) for x in args.only.split(",")}
        envs = [e for e in envs if (e.track[0], e.track[1], f"{e.snr_db:.0f}") in keep]
    t0 = time.perf_counter()
    if args.workers > 1:
        with mp.get_context("spawn").Pool(args.workers) as pool:
            results = pool.map(run_env, envs, chunksize=1)
    else:
        results = [run_env(e) for e in envs]
    wall = time.perf_counter() - t0
    summaries = [summarise(r) for r in results]
    n_passes = sum(e.n_baseline + e.n_healthy + e.n_damaged * len(POSITIONS) * len(SEVERITIES) for e in envs)
    header = (f"Generated {dt.datetime.now(dt.UTC):%Y-%m-%d %H:%M} UTC on {platform.machine()} "
              f"({mp.cpu_count()} cores, Python {platform.python_version()}), {n_passes} passes in "
              f"{len(envs)} environments, {wall:.0f} s wall with {args.workers} workers. Command: "
              f"`python benchmarks/validation_study.py {' '.join(argv if argv is not None else sys.argv[1:])}`")
    text = table(summaries, header=header)
    print(text)
    if args.out is not None:
        args.out.write_text(text + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
