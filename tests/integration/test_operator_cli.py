"""Operator-grade behaviour of the command line, each finding reproduced through the CLI.

Oracles: the recordings' construction (a known site, healthy passes, then damaged ones, all from
t = 0 so that two files overlap in time); the batch runner on one file as the reference for the
same file handed over twice; exit codes 0 / 1 / 2 as documented in README.md; message texts
naming the user's file, flag, rule, site or port; for the plots, the baseline's own score function
(the threshold line lies where a pass's score is 1.0) and its healthy indices (the band).

The recordings, the baseline (learned once by ``shm baseline``, whose output the site test checks) and one
batch analysis of the day are shared by the module (small counts: 5 healthy passes, a day of 1 healthy and
2 damaged ones), and independent commands run concurrently.
"""

from __future__ import annotations

import json
import math
import shutil
import socket
import subprocess
from pathlib import Path
from typing import Any

import pytest

from pipelines.baseline import load_baseline
from pipelines.config import load_pipeline_config
from pipelines.demo import DemoRecordings, default_pipeline_path, make_recordings
from pipelines.plots import (
    PLOT_NAMES,
    THRESHOLD_LABEL,
    cadr_figure,
    cwt_scalogram_figure,
    if_curves_figure,
    index_trend_figure,
)
from pipelines.runners.batch import run_batch
from pipelines.transport.testing import Proc, free_port, shm_command, tcp
from shm.alarms import load_alarm_config
from shm.io.mcap_write import McapWriter

pytestmark = pytest.mark.integration

SITE = "yard"  # not the old default "demo": the default pipeline must take the site from the data
ALARMS = Path(__file__).resolve().parents[2] / "configs" / "alarms" / "default.toml"


@pytest.fixture(scope="module")
def learned(tmp_path_factory: pytest.TempPathFactory) -> tuple[DemoRecordings, Path, subprocess.CompletedProcess[str]]:
    """The recordings and the baseline ``shm baseline`` learns from them with the default pipeline (the
    command's result is checked by the site test; the file serves every test of the module)."""
    d = tmp_path_factory.mktemp("op")
    r = make_recordings(d, site=SITE, baseline_passes=5, healthy_passes=1, damaged_passes=2)
    res = shm("baseline", str(r.baseline), "--out", str(d / "baseline.npz"), timeout=300)
    return r, d / "baseline.npz", res


@pytest.fixture(scope="module")
def recs(learned: tuple[DemoRecordings, Path, subprocess.CompletedProcess[str]]) -> tuple[DemoRecordings, Path]:
    r, baseline, res = learned
    assert res.returncode == 0, res.stdout + res.stderr
    return r, baseline


@pytest.fixture(scope="module")
def day_batch(recs: tuple[DemoRecordings, Path]) -> tuple[Any, Any, Any]:
    """``run_batch`` of the day alone: (file results, alarms, rows)."""
    r, baseline = recs
    cfg = load_pipeline_config(default_pipeline_path())
    return run_batch([str(r.day)], cfg, baseline=load_baseline(baseline), alarms=load_alarm_config(ALARMS))


def shm(*args: str, cwd: Path | None = None, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*shm_command(), *args], capture_output=True, text=True, timeout=timeout, cwd=cwd)


def shm_all(*runs: tuple[str, ...], cwd: Path | None = None,
            timeout: float = 60) -> list[subprocess.CompletedProcess[str]]:
    """Independent commands at once (each waits on its own start-up and sockets, not on the others)."""
    procs = [subprocess.Popen([*shm_command(), *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                              cwd=cwd) for args in runs]
    out = []
    for args, p in zip(runs, procs, strict=True):
        try:
            so, se = p.communicate(timeout=timeout)
        finally:
            if p.poll() is None:
                p.kill()
                p.wait()
        out.append(subprocess.CompletedProcess([*shm_command(), *args], p.returncode, so, se))
    return out


# -- 1 and 4: reruns are safe; the monitor speaks ----------------------------------------------------------
def _monitor_session(recs: DemoRecordings, baseline: Path, tmp: Path, name: str, *extra: str) -> Proc:
    port = free_port()
    mon = Proc([*shm_command(), "monitor", "--baseline", str(baseline), "--listen", tcp(port), "--idle-s", "0.3",
                "--record", str(tmp / "mon.mcap"), "--exit-after-idle-s", "1.5", *extra], tmp, name)
    mon.wait_for("monitor: ready", timeout_s=60)
    rep = Proc([*shm_command(), "replay", str(recs.day), "--rate", "max", "--connect", tcp(port),
                "--wait-subscribers-s", "10"], tmp, f"{name}-replay")
    assert rep.wait(60) == 0, rep.stderr
    return mon


def test_monitor_rerun_resumes_announces_refuses_and_starts_fresh(recs: tuple[DemoRecordings, Path],
                                                                  tmp_path: Path) -> None:
    r, baseline = recs
    # first session: a line per pass (bridge, train, speed, each method's score) and per alarm transition
    mon = _monitor_session(r, baseline, tmp_path, "m1")
    assert mon.wait(60) == 0, mon.stderr
    err = mon.stderr
    lines = [ln for ln in err.splitlines() if ln.startswith("monitor: pass ")]
    assert len(lines) == r.n_day_passes, err
    assert all("bridge B1" in ln and " m/s" in ln and ("score cwt " in ln or "INVALID" in ln) for ln in lines), err
    assert f"site {SITE}" in err and "monitor: ALARM raised" in err, err
    # second session on the same recording: the state is resumed and said so; every pass was already done
    mon = _monitor_session(r, baseline, tmp_path, "m2")
    assert mon.wait(60) == 1, mon.stderr
    err = mon.stderr
    assert f"resuming state from {tmp_path / 'mon.mcap.state.json'}: {r.n_day_passes} pass(es), last pass B1/" in err
    assert "already been processed" in err and "--fresh" in err, err
    # --fresh starts over; --quiet keeps only the alarm lines; --log-format json gives one object per line
    mon = _monitor_session(r, baseline, tmp_path, "m3", "--fresh", "--quiet", "--log-format", "json")
    assert mon.wait(60) == 0, mon.stderr
    events = [json.loads(ln) for ln in mon.stderr.splitlines() if ln.startswith("{")]
    assert {e["event"] for e in events} == {"site", "alarm"}, mon.stderr
    assert any(e["event"] == "alarm" and e["state"] == "raised" for e in events)
    # a state file whose session's recording is gone is refused, with the reason and the way out
    (tmp_path / "mon.mcap").unlink()
    res = shm("monitor", "--baseline", str(baseline), "--record", str(tmp_path / "mon.mcap"))
    assert res.returncode == 2 and "--fresh" in res.stderr and "is missing" in res.stderr, res.stderr


# -- 2: archives are analysed by their own time -------------------------------------------------------------
def test_analyze_drops_duplicates_and_reports_files_overlapping_in_time(recs: tuple[DemoRecordings, Path],
                                                                        day_batch: tuple[Any, Any, Any],
                                                                        tmp_path: Path) -> None:
    r, baseline = recs
    copy = tmp_path / "copy.mcap"
    shutil.copy(r.day, copy)
    res = shm("analyze", str(r.day), str(r.day), str(copy), str(r.baseline), "--baseline", str(baseline),
              "--no-progress", "--out", str(tmp_path / "t.csv"), "--plots", str(tmp_path / "plots"))
    assert res.returncode == 0, res.stderr
    assert f"{r.day}: given more than once" in res.stderr
    assert f"{copy}: same content as {r.day}: dropped" in res.stderr
    assert f"{r.day} and {r.baseline} overlap in time on bridge B1" in res.stderr
    # the day's alarms are those of the day alone: neither doubled nor diluted by the other file's passes
    _, ref_alarms, _ = day_batch
    assert ref_alarms and f"{len(ref_alarms)} alarm transition(s)" in res.stdout, res.stdout
    assert "analyze: 2 file(s)" in res.stdout
    for png in PLOT_NAMES:
        assert (tmp_path / "plots" / png).read_bytes()[:4] == b"\x89PNG", png
        assert f"plot {tmp_path / 'plots' / png}" in res.stdout


# -- plots compare with the baseline, on labelled axes ------------------------------------------------------
def test_plots_draw_each_index_against_its_baseline_threshold_and_healthy_band(
        recs: tuple[DemoRecordings, Path], day_batch: tuple[Any, Any, Any]) -> None:
    import matplotlib.pyplot as plt

    _, baseline_path = recs
    file_results, _, rows = day_batch
    baseline = load_baseline(baseline_path)
    fig = index_trend_figure(rows, baseline=baseline, alarms=load_alarm_config(ALARMS))
    assert fig is not None
    speed = {r["pass_id"]: r["speed_mps"] for r in rows}
    order = sorted({(r["t_ns"], r["pass_id"]) for r in rows if r["metric"]})
    checked = set()
    for ax in fig.axes:
        assert "(" in ax.get_ylabel() and ax.get_ylabel().rstrip().endswith(")"), ax.get_ylabel()  # a unit
        method = ax.get_ylabel().split()[0]
        mb = baseline.get(method)
        if mb is None:
            continue
        thr = [ln for ln in ax.get_lines() if ln.get_label().startswith(THRESHOLD_LABEL)]
        assert len(thr) == 1, [ln.get_label() for ln in ax.get_lines()]
        for x, y in zip(thr[0].get_xdata(), thr[0].get_ydata(), strict=True):
            s = mb.score(float(y), speed[order[int(x)][1]])
            assert math.isclose(s, 1.0, rel_tol=1e-9), (method, x, y, s)  # the threshold is where the score is 1
        band = [p for p in ax.patches if p.get_label().startswith("healthy band")]
        assert len(band) == 1, method
        # axhspan: a Rectangle in data units along y (matplotlib >= 3.9), a Polygon before
        p = band[0]
        ys = [p.get_y(), p.get_y() + p.get_height()] if hasattr(p, "get_height") else list(p.get_xy()[:, 1])
        y0, y1 = min(ys), max(ys)
        assert math.isclose(y0, min(mb.healthy_index)) and math.isclose(y1, max(mb.healthy_index))
        checked.add(method)
    assert {"cwt", "if", "cadr"} <= checked, checked
    assert fig.axes[-1].get_xlabel() == "pass number (in time order)"
    results = [x for fr in file_results for x in fr.results]
    scalogram = cwt_scalogram_figure(file_results, baseline=baseline)
    assert scalogram is not None
    assert any(ln.get_label().startswith(THRESHOLD_LABEL) for ax in scalogram.axes for ln in ax.get_lines())
    for other in (scalogram, if_curves_figure(results), cadr_figure(results)):
        assert other is not None
        for ax in other.axes:
            if ax.get_label() == "<colorbar>":
                continue
            for label in (ax.get_ylabel(), *([ax.get_xlabel()] if ax.get_xlabel() else [])):
                assert "(" in label and label.endswith(")"), label
        assert "(m)" in other.axes[0].get_xlabel() or "(m)" in other.axes[1].get_xlabel()
    plt.close("all")


# -- 5: the site comes from the data ------------------------------------------------------------------------
def test_baseline_takes_the_site_from_the_data_or_names_both_sites(
        learned: tuple[DemoRecordings, Path, subprocess.CompletedProcess[str]], tmp_path: Path) -> None:
    r, baseline, res = learned  # the default pipeline (site = "") on the recordings of site SITE
    assert res.returncode == 0 and "5 pass(es)" in res.stdout and baseline.is_file(), res.stdout + res.stderr
    cfg = tmp_path / "demo-site.toml"
    cfg.write_text(default_pipeline_path().read_text().replace('site = ""', 'site = "demo"', 1)
                   .replace('"../alarms/default.toml"', json.dumps(str(ALARMS))))
    res = shm("baseline", str(r.baseline), "--config", str(cfg), "--out", str(tmp_path / "c.npz"))
    assert res.returncode == 2 and "'demo'" in res.stderr and f"'{SITE}'" in res.stderr, res.stderr


# -- 3: alarm rules are checked against the pipeline at load -------------------------------------------------
@pytest.mark.parametrize(("field", "bad", "allowed"), [("method", "cwtt", "methods: cwt, if"),
                                                       ("metric", "scor", "metrics: damage_index")])
def test_alarm_rules_naming_nothing_the_pipeline_produces_are_refused(recs: tuple[DemoRecordings, Path],
                                                                      tmp_path: Path, field: str, bad: str,
                                                                      allowed: str) -> None:
    r, baseline = recs
    text = ALARMS.read_text().replace(f'{field} = "{"if" if field == "method" else "score"}"', f'{field} = "{bad}"', 1)
    alarms = tmp_path / "alarms.toml"
    alarms.write_text(text)
    cfg = tmp_path / "p.toml"
    cfg.write_text(default_pipeline_path().read_text().replace('"../alarms/default.toml"', json.dumps(str(alarms))))
    runs = [("analyze", str(r.day), "--config", str(cfg), "--baseline", str(baseline)),
            ("dashboards", "export", "--alarms", str(alarms), "--out", str(tmp_path / "d"))]
    if field == "metric":
        runs.append(("monitor", "--config", str(cfg), "--baseline", str(baseline)))
    for args, res in zip(runs, shm_all(*runs), strict=True):
        assert res.returncode == 2, (args, res.stderr)
        assert len(res.stderr.strip().splitlines()) == 1 and "if_damage" in res.stderr and allowed in res.stderr, \
            res.stderr


# -- 8 and 7: no silent success; progress and summaries ---------------------------------------------------
def test_replay_to_nobody_topics_matching_nothing_and_files_without_topics_fail(
        recs: tuple[DemoRecordings, Path], tmp_path: Path) -> None:
    r, _ = recs
    res = shm("replay", str(r.day), "--connect", "tcp/127.0.0.1:1", "--rate", "20", "--progress-s", "0.2")
    assert res.returncode == 1, res.stderr
    assert "no subscriber received any of the" in res.stderr and "tcp/127.0.0.1:1" in res.stderr
    assert "% of the file" in res.stderr and "message(s) of monitoring-day.mcap sent in" in res.stderr
    res = shm("replay", str(r.day), "--topics", "no_such_sensor")
    assert res.returncode == 2 and "matches no topic" in res.stderr and "deck_acc" in res.stderr, res.stderr
    other = tmp_path / "other.mcap"
    from shm.io.schemas import SCHEMAS

    w = McapWriter(other)
    w.add("/tf", next(iter(SCHEMAS.values())), b"", log_time_ns=1)
    w.close()
    res = shm("analyze", str(other), "--no-progress")
    assert res.returncode == 1 and "no shm/<site>/... sensor topics" in res.stderr, res.stdout + res.stderr


def test_record_prints_progress_and_a_readable_summary(tmp_path: Path) -> None:
    res = shm("record", "--out", str(tmp_path / "r.mcap"), "--listen", tcp(free_port()), "--duration-s", "1.5",
              "--progress-s", "0.3")
    assert res.returncode == 0, res.stderr
    assert "MB so far" in res.stderr and "nothing was recorded" in res.stderr
    assert "{" not in res.stderr, res.stderr  # no JSON dump: --stats-json writes that


# -- 9: errors name the user's thing -------------------------------------------------------------------------
def test_errors_name_the_users_thing_without_library_internals(recs: tuple[DemoRecordings, Path],
                                                               tmp_path: Path) -> None:
    r, _ = recs
    fake = tmp_path / "fake.npz"
    fake.write_text("not a baseline")
    root = Path(__file__).resolve().parents[2]
    with socket.socket() as s:
        s.bind(("0.0.0.0", 0))
        s.listen()
        port = s.getsockname()[1]
        bad_baseline, no_address, port_taken, demo_rate, folder, flag, new_folder = shm_all(
            ("analyze", str(r.day), "--baseline", str(fake)),
            ("replay", str(r.day), "--listen", "tcp/1.2.3.4:7447"),  # an address this host does not have
            ("monitor", "--metrics-port", str(port), "--exit-after-idle-s", "1"),
            ("demo", "--rate", "0", "--out", str(tmp_path / "d")),
            ("replay", str(tmp_path)),
            ("analyze", str(r.day), "--no-such-flag"),
            ("simulate", "configs/scenarios/two_axle_pair_iso_a.toml", "--passes", "1", "--no-progress",
             "--out", str(tmp_path / "new" / "folder" / "p.mcap")), cwd=root)
    res = bad_baseline
    assert res.returncode == 2 and str(fake) in res.stderr and "pickle" not in res.stderr, res.stderr
    res = no_address
    assert res.returncode == 1 and "tcp/1.2.3.4:7447" in res.stderr and ".rs:" not in res.stderr, res.stderr
    res = port_taken
    assert res.returncode == 2 and f"--metrics-port {port}" in res.stderr and "Errno" not in res.stderr, res.stderr
    res = demo_rate
    assert res.returncode == 2 and "--rate=0" in res.stderr and "Traceback" not in res.stderr, res.stderr
    res = folder
    assert res.returncode == 2 and "is a folder" in res.stderr, res.stderr
    res = flag
    assert res.returncode == 2 and res.stderr.startswith("usage: shm analyze"), res.stderr
    res = new_folder
    assert res.returncode == 0 and (tmp_path / "new" / "folder" / "p.mcap").is_file(), res.stderr
