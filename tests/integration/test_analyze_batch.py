"""`shm baseline` and `shm analyze` on real MCAP recordings of simulated passes.

Oracles: the recordings' construction (healthy passes, then a known damage onset): no alarm on the
healthy passes, alarms after the onset, a CADR location inside the damaged segment; serial ==
process pool == Dask LocalCluster (the same function on the same files); the CSV and Parquet
tables read back by pandas have the documented columns.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import pandas as pd
import pytest

from pipelines.baseline import load_baseline
from pipelines.config import load_pipeline_config
from pipelines.demo import DemoRecordings, default_pipeline_path
from pipelines.runners.batch import run_batch
from shm.alarms import load_alarm_config

pytestmark = pytest.mark.integration

REQUIRED = ["file", "pass_id", "bridge_id", "train_id", "speed_mps", "method", "metric", "value", "location_m",
            "threshold", "alarm"]


@pytest.fixture(scope="module")
def recs(demo_day: tuple[DemoRecordings, Path, subprocess.CompletedProcess[str]]) -> DemoRecordings:
    """8 healthy baseline passes; a day of 2 healthy then 5 damaged passes (shared with test_monitor_live)."""
    return demo_day[0]


@pytest.fixture(scope="module")
def baseline_file(demo_day: tuple[DemoRecordings, Path, subprocess.CompletedProcess[str]]) -> Path:
    """The baseline ``shm baseline --config <default pipeline>`` learned from ``recs.baseline``."""
    _, out, res = demo_day
    assert res.returncode == 0, res.stderr
    assert "threshold" in res.stdout
    return out


def test_baseline_file_has_every_method_with_a_reference(baseline_file: Path) -> None:
    bl = load_baseline(baseline_file)
    assert set(bl.methods) == {"cwt", "cwt_band", "if", "cadr", "tsm", "twin"}
    for mb in bl.methods.values():
        assert mb.n_passes == 8 and mb.threshold > mb.mean


def test_analyze_cli_table_plots_and_alarms(shm_exe: list[str], recs: DemoRecordings, baseline_file: Path,
                                            tmp_path: Path) -> None:
    out_pq, plots = tmp_path / "results.parquet", tmp_path / "plots"
    res = subprocess.run([*shm_exe, "analyze", str(recs.day), "--config", str(default_pipeline_path()),
                          "--baseline", str(baseline_file), "--out", str(out_pq), "--plots", str(plots)],
                         capture_output=True, text=True, timeout=180)
    assert res.returncode == 0, res.stderr
    table = pd.read_parquet(out_pq)
    assert list(table.columns[:2]) == ["file", "pass_id"] and set(REQUIRED) <= set(table.columns)
    assert table["pass_id"].nunique() == recs.n_day_passes
    assert set(table["method"]) == {"cwt", "cwt_band", "if", "cadr", "tsm", "peaks", "twin"}
    healthy = table[table["t_ns"] < recs.onset_ns]
    damaged = table[table["t_ns"] >= recs.onset_ns]
    assert (healthy["alarm"] != "alarm").all()
    assert (damaged["alarm"] == "alarm").any()
    cadr = damaged[(damaged["method"] == "cadr") & (damaged["metric"] == "score")]
    # the damage zone (9-12 m) lies in the CADR segment 6.25-12.5 m, centre 9.375 m
    assert cadr["location_m"].tolist() == pytest.approx([9.375] * len(cadr))
    for name in ("index_trend.png", "cwt_scalogram.png", "if_curves.png", "cadr_segments.png"):
        assert (plots / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "alarm raised" in res.stdout
    out_csv = tmp_path / "r.csv"
    res = subprocess.run([*shm_exe, "analyze", str(recs.day), "--config", str(default_pipeline_path()),
                          "--out", str(out_csv), "--no-progress"], capture_output=True, text=True, timeout=180)
    assert res.returncode == 0, res.stderr
    assert set(REQUIRED) <= set(pd.read_csv(out_csv).columns)
    assert "no baseline given" in res.stdout


def test_serial_process_pool_and_dask_agree(recs: DemoRecordings, baseline_file: Path) -> None:
    from dask.distributed import LocalCluster

    cfg = load_pipeline_config(default_pipeline_path())
    alarms = load_alarm_config(cfg.resolve(cfg.alarms))
    bl = load_baseline(baseline_file)
    files = [str(recs.baseline), str(recs.day)]
    _, a_serial, rows_serial = run_batch(files, cfg, baseline=bl, alarms=alarms)
    _, a_pool, rows_pool = run_batch(files, cfg, baseline=bl, alarms=alarms, workers=2)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        _, a_dask, rows_dask = run_batch(files, cfg, baseline=bl, alarms=alarms, dask_address=cluster.scheduler_address)
    ref = pd.DataFrame(rows_serial)
    pd.testing.assert_frame_equal(pd.DataFrame(rows_pool), ref)
    pd.testing.assert_frame_equal(pd.DataFrame(rows_dask), ref)
    assert [repr(a) for a in a_pool] == [repr(a) for a in a_serial] == [repr(a) for a in a_dask]


def test_bad_inputs_exit_2_with_one_line(shm_exe: list[str], tmp_path: Path, recs: DemoRecordings) -> None:
    cases = [
        ["analyze", str(tmp_path / "missing.mcap")],
        ["analyze", str(recs.day), "--out", str(tmp_path / "x.xlsx")],
        ["baseline", str(recs.baseline), "--out", str(tmp_path / "b.pkl")],
        ["analyze", str(recs.day), "--baseline", str(tmp_path / "nope.npz")],
    ]
    garbage = tmp_path / "garbage.mcap"
    garbage.write_bytes(b"not an mcap file")
    cases.append(["analyze", str(garbage)])
    cases.append(["baseline", str(garbage), "--out", str(tmp_path / "b.npz")])
    bad_cfg = tmp_path / "p.toml"
    bad_cfg.write_text('[[methods]]\nname = "wavelet"\nsensors = ["x"]\n')
    cases.append(["analyze", str(recs.day), "--config", str(bad_cfg)])
    for args in cases:
        res = subprocess.run([*shm_exe, *args], capture_output=True, text=True, timeout=60)
        assert res.returncode == 2, (args, res.stderr)
        assert len(res.stderr.strip().splitlines()) == 1, res.stderr
    assert "methods[0].name" in res.stderr and "unknown method 'wavelet'" in res.stderr
