"""`shm baseline`, `shm analyze` and `shm monitor` on a bridge and train the default pipeline has never seen.

The scenario is written here: a 30 m span (bridge "KW-30"), five rotation sensors at irregular
positions, two deck accelerometers and a pair of sprung-mass vehicles, all with names used nowhere
else. The default pipeline picks their sensors from the recordings' BridgeInfo / TrainInfo.

Oracles: the recordings' construction (healthy passes, then a known 30 % stiffness loss over
10.8-14.4 m): the CADR alarm rises after the onset and no rule leaves ``ok`` before it; the CADR
location falls in the sensor segment 10.0-16.5 m that contains the damage; the sensors each method
used are those the selection rules name for this layout (by position, by vehicle order); live ==
batch message for message; explicit names missing from the asset info exit 2 naming the file, the
key, the method, the missing and the available sensors.
"""

from __future__ import annotations

import subprocess
from pathlib import Path
from typing import Any

import pandas as pd
import pytest

from pipelines.baseline import load_baseline
from pipelines.config import load_pipeline_config
from pipelines.demo import DemoRecordings, default_pipeline_path, make_recordings
from pipelines.runners.batch import run_batch
from pipelines.transport.testing import Proc, free_port, shm_command, tcp
from shm.alarms import load_alarm_config
from shm.io import load_recording
from shm.io.messages import Alarm, Result

pytestmark = pytest.mark.integration

ROTATIONS = {"gyro_a": 1.5, "gyro_b": 7.0, "gyro_c": 10.0, "gyro_d": 16.5, "gyro_e": 27.0}

SCENARIO = """
name = "own-30m-irregular"
site = "demo"

[bridge]
spans_m = [30.0]
E_pa = 3.2e10
I_m4 = 4.1
mass_per_m_kg = 2900.0
elements_per_span = 20
damping_ratio = 0.015
bridge_id = "KW-30"
modes = 6

[[vehicles]]
model = "sprung_mass"
mass_kg = 4200.0
stiffness_n_per_m = 1.1e6
damping_ns_per_m = 1.5e3
x0_m = -8.0

[[vehicles]]
model = "sprung_mass"
mass_kg = 4200.0
stiffness_n_per_m = 1.1e6
damping_ns_per_m = 1.5e3
x0_m = -20.0

[motion]
speed_mps = 18.0

[track]
profile = "smooth"
approach_m = 8.0
exit_m = 8.0

[solver]
free_vibration_s = 1.5

[passes]
count = 3
speed_spread_mps = 0.5
mass_spread = 0.02
seed = 7

[[sensors]]
name = "girder_acc_q"
on = "bridge"
quantity = "acceleration"
x_m = 8.0
fs_hz = 200.0
snr_db = 40.0

[[sensors]]
name = "girder_acc_m"
on = "bridge"
quantity = "acceleration"
x_m = 14.0
fs_hz = 200.0
snr_db = 40.0

[[sensors]]
name = "trail_car_z"
on = "vehicle"
vehicle = 1
dof = "body"
quantity = "acceleration"
fs_hz = 200.0
snr_db = 40.0

[[sensors]]
name = "lead_car_z"
on = "vehicle"
vehicle = 0
dof = "body"
quantity = "acceleration"
fs_hz = 200.0
snr_db = 40.0
""" + "".join(f"""
[[sensors]]
name = "{name}"
on = "bridge"
quantity = "rotation"
x_m = {x}
fs_hz = 200.0
noise_std = 2.0e-7
""" for name, x in sorted(ROTATIONS.items(), key=lambda kv: -kv[1]))  # listed out of position order


@pytest.fixture(scope="module")
def own(tmp_path_factory: pytest.TempPathFactory) -> tuple[DemoRecordings, Path]:
    from simulator.scenario import load_scenario

    d = tmp_path_factory.mktemp("own")
    (d / "own.toml").write_text(SCENARIO)
    recs = make_recordings(d / "rec", scenario=load_scenario(d / "own.toml"), baseline_passes=8, healthy_passes=3,
                           damaged_passes=3, severity=0.3)
    out = d / "baseline.npz"
    res = subprocess.run([*shm_command(), "baseline", str(recs.baseline), "--out", str(out)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert "8 pass(es) (0 invalid)" in res.stdout and "skipped" not in res.stdout, res.stdout
    return recs, out


def test_baseline_learns_every_method_from_the_auto_selected_sensors(own: tuple[DemoRecordings, Path]) -> None:
    bl = load_baseline(own[1])
    assert set(bl.methods) == {"cwt", "cwt_band", "if", "cadr", "tsm", "twin"}
    assert all(mb.n_passes == 8 for mb in bl.methods.values())
    assert list(bl.methods["cadr"].reference.sensor_x_m) == sorted(ROTATIONS.values())
    assert bl.methods["cadr"].sensors == tuple(sorted(ROTATIONS, key=ROTATIONS.__getitem__))
    assert bl.methods["tsm"].sensors == ("lead_car_z", "trail_car_z")
    assert bl.methods["cwt_band"].sensors == ("lead_car_z", "trail_car_z")


@pytest.fixture(scope="module")
def day_batch(own: tuple[DemoRecordings, Path]) -> tuple[list[Any], list[Alarm]]:
    """``run_batch`` of the day with the baseline and the default alarm rules: (file results, alarms)."""
    recs, baseline = own
    cfg = load_pipeline_config(default_pipeline_path())
    frs, alarms, _ = run_batch([str(recs.day)], cfg, baseline=load_baseline(baseline),
                               alarms=load_alarm_config(cfg.resolve(cfg.alarms)))
    return frs, alarms


def test_a_baseline_of_another_layout_is_not_applied(own: tuple[DemoRecordings, Path], repo_root: Path) -> None:
    cfg = load_pipeline_config(default_pipeline_path())
    frs, _, rows = run_batch([str(repo_root / "recordings" / "sample.mcap")], cfg, baseline=load_baseline(own[1]),
                             alarms=None)
    assert frs[0].passes > 0 and frs[0].invalid == 0
    cadr = [r for r in rows if r["method"] == "cadr"]
    assert cadr and all(r["valid"] and r["metric"] == "" for r in cadr)
    assert all("learned from sensors gyro_a, gyro_b, gyro_c, gyro_d, gyro_e; this pass uses rot_0m" in r["reason"]
               for r in cadr)


def test_analyze_raises_cadr_after_the_damage_and_nothing_before(own: tuple[DemoRecordings, Path],
                                                                 tmp_path: Path) -> None:
    recs, baseline = own
    out = tmp_path / "r.csv"
    res = subprocess.run([*shm_command(), "analyze", str(recs.day), "--baseline", str(baseline), "--out", str(out),
                          "--no-progress"], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert "6 pass(es) (0 invalid)" in res.stdout
    assert "cadr     6/6 pass(es) with indices  [gyro_a, gyro_b, gyro_c, gyro_d, gyro_e]" in res.stdout
    t = pd.read_csv(out, keep_default_na=False, na_values=[""])
    assert set(t.bridge_id) == {"KW-30"} and t.valid.all()
    assert t.reason.isna().all(), t[t.reason.notna()]
    before, after = t[t.t_ns < recs.onset_ns], t[t.t_ns >= recs.onset_ns]
    assert before.pass_id.nunique() == 3 and after.pass_id.nunique() == 3
    assert set(before.alarm.dropna()) == {"ok"}
    cadr = after[(after.method == "cadr") & (after.metric == "score")]
    assert (cadr.alarm == "alarm").any()
    assert "raised      alarm   KW-30 cadr_damage" in res.stdout
    assert ((cadr.location_m >= 10.0) & (cadr.location_m <= 16.5)).all(), cadr.location_m


def test_results_name_the_sensors_each_method_used(day_batch: tuple[list[Any], list[Alarm]]) -> None:
    frs, _ = day_batch
    used = {r.method: tuple(r.details["sensors"]) for r in frs[0].results}
    by_x = tuple(sorted(ROTATIONS, key=ROTATIONS.__getitem__))
    assert used == {"cwt": ("lead_car_z",), "cwt_band": ("lead_car_z", "trail_car_z"), "if": ("girder_acc_m",),
                    "cadr": by_x,
                    "tsm": ("lead_car_z", "trail_car_z"), "twin": ("lead_car_z", "trail_car_z"),
                    "peaks": ("girder_acc_q", "girder_acc_m", "lead_car_z", "trail_car_z")}


def _outputs(path: Path) -> tuple[list[Result], list[Alarm]]:
    rec = load_recording(path, skip_corrupt=True, keep_samples=False)
    return rec.results, rec.alarms


def test_live_monitor_on_the_new_layout_equals_batch(own: tuple[DemoRecordings, Path],
                                                     day_batch: tuple[list[Any], list[Alarm]], tmp_path: Path) -> None:
    recs, baseline = own
    port = free_port()
    live = tmp_path / "live.mcap"
    with Proc([*shm_command(), "monitor", "--baseline", str(baseline), "--listen", tcp(port), "--idle-s", "0.5",
               "--record", str(live), "--exit-after-idle-s", "4"], tmp_path, "monitor") as mon:
        mon.wait_for("monitor: ready", timeout_s=60)
        with Proc([*shm_command(), "replay", str(recs.day), "--rate", "max", "--connect", tcp(port),
                   "--wait-subscribers-s", "10"], tmp_path, "replay") as rep:
            assert rep.wait(60) == 0, rep.stderr
        assert mon.wait(60) == 0, mon.stderr
        log = mon.stderr
    assert "monitor: method cadr on bridge KW-30, train T1 uses gyro_a, gyro_b, gyro_c, gyro_d, gyro_e" in log
    assert log.count("method tsm on bridge KW-30") == 1
    live_res, live_al = _outputs(live)
    cfg = load_pipeline_config(default_pipeline_path())
    frs, ref_al = day_batch
    ref_res = frs[0].results
    assert len(ref_res) == len(cfg.methods) * recs.n_day_passes
    assert [repr(r) for r in live_res] == [repr(r) for r in ref_res]
    assert [repr(a) for a in live_al] == [repr(a) for a in ref_al]
    assert any(a.rule == "cadr_damage" and a.state == "raised" for a in live_al)


def test_explicit_sensors_missing_from_the_asset_info_exit_2(own: tuple[DemoRecordings, Path],
                                                             tmp_path: Path) -> None:
    recs, baseline = own
    cfg = tmp_path / "explicit.toml"
    cfg.write_text('site = "demo"\n[[methods]]\nname = "if"\nsensors = ["girder_acc_m"]\n'
                   '[[methods]]\nname = "cadr"\nsensors = ["rot_0", "gyro_b", "rot_4"]\n')
    res = subprocess.run([*shm_command(), "analyze", str(recs.day), "--config", str(cfg), "--no-progress"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2, (res.stdout, res.stderr)
    line = res.stderr.strip()
    assert len(line.splitlines()) == 1
    assert f"{cfg}: methods[1].sensors:" in line and "'cadr'" in line
    assert "rot_0, rot_4 not in the asset info" in line
    assert line.endswith("available: girder_acc_m, girder_acc_q, gyro_a, gyro_b, gyro_c, gyro_d, gyro_e, lead_car_z, "
                         "trail_car_z")
