"""``shm simulate --start`` and ``onset_pass``: recordings in absolute time that make one timeline, with damage
that appears (and grows) at a given pass.

Oracles: the scenario contract (docs/configs.md: pass 0 starts at ``--start``, pass k ``gap_s`` after pass
k − 1 ends; a zone is absent before ``onset_pass`` and has ``severity + growth_per_pass · (k − onset_pass)``
after) and the data contract (docs/data.md: the weighed load is ``measured_load_n`` in TrainInfo, bridge
temperature a ``temperature`` stream in degC), read back with ``shm.io``.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

from shm.io import McapReader, read_bundles, read_bundles_with_truth
from shm.timebase import NS_PER_S, iso8601_to_ns, ns_to_iso8601

pytestmark = [pytest.mark.integration, pytest.mark.timeout(120)]

SCENARIO = """\
name = "timeline"
[bridge]
spans_m = [10.0]
E_pa = 3.0e10
I_m4 = 0.5
mass_per_m_kg = 10000.0
elements_per_span = 8
modes = 3
damping_ratio = 0.02
[[bridge.damage]]
x_start_m = 4.0
x_end_m = 6.0
severity = 0.1
onset_pass = 4
growth_per_pass = 0.05
[[vehicles]]
model = "sprung_mass"
mass_kg = 5000.0
stiffness_n_per_m = 1.0e6
damping_ns_per_m = 5.0e3
[motion]
speed_mps = 25.0
[track]
approach_m = 0.0
exit_m = 0.0
[solver]
free_vibration_s = 0.2
[passes]
count = 7
temperature_spread_c = 4.0
gap_s = 30.0
[measurement.load]
relative_sigma = 0.02
[[sensors]]
name = "acc"
on = "bridge"
quantity = "acceleration"
x_m = 5.0
fs_hz = 100.0
[[sensors]]
name = "temp"
on = "bridge"
quantity = "temperature"
x_m = 5.0
fs_hz = 1.0
noise_std = 0.1
"""
ONSET, GAP_S, COUNT = 4, 30.0, 7


def _simulate(shm_exe: list[str], scenario: Path, out: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*shm_exe, "simulate", str(scenario), "--out", str(out), "--no-progress", *extra],
                          capture_output=True, text=True, timeout=100)


def test_start_and_onset_make_one_timeline_with_damage_from_the_onset(tmp_path: Path, shm_exe: list[str]) -> None:
    scen = tmp_path / "timeline.toml"
    scen.write_text(SCENARIO)
    start = "2026-12-18T06:00:00Z"
    first = tmp_path / "morning.mcap"
    p = _simulate(shm_exe, scen, first, "--start", start)
    assert p.returncode == 0, p.stderr
    day_with_truth = read_bundles_with_truth(first)
    day = [p.bundle for p in day_with_truth]
    assert len(day) == COUNT
    t0 = [b.records["acc"].t0_ns for b in day]
    assert t0[0] == iso8601_to_ns(start)  # absolute time, not t = 0
    for k in range(1, COUNT):
        prev_end = max(r.end_ns for r in day[k - 1].records.values() if r.quantity != "temperature")
        assert t0[k] - prev_end == round(GAP_S * NS_PER_S)
        assert t0[k] >= day[k - 1].records["temp"].end_ns
    for k, (b, truth) in enumerate((p.bundle, p.truth) for p in day_with_truth):
        assert truth is not None and truth.pass_index == k
        if k < ONSET:
            assert truth.damage == ()
        else:
            (zone,) = truth.damage
            assert zone["severity"] == pytest.approx(0.1 + 0.05 * (k - ONSET))
        assert all(e.t_ns >= t0[k] for e in b.axle_events)
        # operational variables on the stream: the weighed load and the bridge temperature
        assert b.train is not None and b.train.vehicles[0].parameters["measured_load_n"] > 0
        temp = b.records["temp"]
        assert (temp.quantity, temp.unit) == ("temperature", "degC")
        assert abs(float(temp.samples.mean()) - truth.operational["temperature_c"]) < 0.5
    # a second recording starting where the first one's pauses would put its next pass continues the timeline
    end = day[-1].records["acc"].end_ns + round(GAP_S * NS_PER_S)
    second = tmp_path / "afternoon.mcap"
    p = _simulate(shm_exe, scen, second, "--start", ns_to_iso8601(end), "--passes", "2")
    assert p.returncode == 0, p.stderr
    later = read_bundles(second)
    times = t0 + [b.records["acc"].t0_ns for b in later]
    assert times == sorted(times) and len(set(times)) == COUNT + 2
    assert later[0].records["acc"].t0_ns == end // 1000 * 1000  # ISO 8601 keeps microseconds


def test_the_train_info_schema_in_the_file_accepts_the_measured_load(tmp_path: Path, shm_exe: list[str]) -> None:
    scen = tmp_path / "timeline.toml"
    scen.write_text(SCENARIO)
    out = tmp_path / "one.mcap"
    assert _simulate(shm_exe, scen, out, "--passes", "2").returncode == 0
    infos = [m for m in McapReader(out).messages() if "/info/train/" in m.topic]
    assert len(infos) == 2  # the load changes per pass, so TrainInfo is sent at every pass
    (schema,) = {m.channel.schema_data for m in infos}
    params = json.loads(schema)["properties"]["vehicles"]["items"]["properties"]["parameters"]
    assert "number" in params["additionalProperties"]["type"]
    assert all("measured_load_n" in json.loads(bytes(m.data))["vehicles"][0]["parameters"] for m in infos)


@pytest.mark.parametrize(("flag", "reason"), [("2026-13-01T00:00:00Z", "not an ISO 8601"),
                                              ("2026-12-18T06:00:00", "no UTC offset")])
def test_bad_start_is_a_usage_error_naming_the_flag(tmp_path: Path, shm_exe: list[str], flag: str,
                                                     reason: str) -> None:
    scen = tmp_path / "timeline.toml"
    scen.write_text(SCENARIO)
    p = _simulate(shm_exe, scen, tmp_path / "x.mcap", "--start", flag)
    assert p.returncode == 2 and "--start" in p.stderr and reason in p.stderr
    scen.write_text(SCENARIO.replace("gap_s = 30.0", f'gap_s = 30.0\nstart = "{flag}"'))
    p = _simulate(shm_exe, scen, tmp_path / "x.mcap")
    assert p.returncode == 2 and "passes.start" in p.stderr and reason in p.stderr


def test_a_temperature_stream_changes_no_pipeline_result(tmp_path: Path, repo_root: Path) -> None:
    """Segmentation and sensor selection with a 1 Hz temperature stream beside the structural ones: the same
    passes, all valid, with the same indices as without it."""
    import dataclasses

    from pipelines.config import load_pipeline_config
    from pipelines.demo import default_pipeline_path
    from pipelines.runners.batch import run_batch
    from shm.io.mcap_write import write_bundles
    from simulator.run import simulate_passes_with_truth
    from simulator.scenario import SensorConfig, load_scenario

    plain = load_scenario(repo_root / "configs" / "scenarios" / "sprung_mass_mc.toml")
    temp = SensorConfig(name="deck_temp", on="bridge", quantity="temperature", x_m=12.5, fs_hz=1.0, noise_std=0.1)
    with_temp = dataclasses.replace(plain, sensors=(*plain.sensors, temp))
    cfg = load_pipeline_config(default_pipeline_path())
    results = []
    for name, scen in (("plain", plain), ("temp", with_temp)):
        path = tmp_path / f"{name}.mcap"
        write_bundles(path, simulate_passes_with_truth(scen, count=3), site=scen.site)
        frs, _, _ = run_batch([str(path)], cfg, baseline=None, alarms=None)
        assert frs[0].passes == 3 and frs[0].invalid == 0
        results.append(sorted((r.method, r.pass_id, tuple(sorted(r.indices.items()))) for r in frs[0].results))
    assert results[0] == results[1] and results[0]
