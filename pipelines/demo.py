"""The embedded demo: the whole system in one command, with no external services.

1. Simulate healthy passes of the demo scenario and record them (MCAP); learn the baseline.
2. Simulate the monitoring day: healthy passes, then passes after a damage onset (a stiffness loss
   over part of the span), and record it.
3. Replay that recording over Zenoh on loopback (two peers in this process, time compressed) into a
   live monitor that segments passes, runs the methods, applies the alarm policy, publishes and
   records ``Result`` and ``Alarm`` messages.
4. Analyse the same recording in batch, check that batch and live agree, write the tidy table and
   the plots, export the dashboards, and print a summary: alarms raised after the damage and none
   before.

The damage onset is known to the demo because the demo makes it; the pipeline itself reads only
the sensor streams and the asset metadata (``BridgeInfo``/``TrainInfo``), never simulation truth.
"""

from __future__ import annotations

import dataclasses
import threading
import time
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path
from typing import Any

from shm.bundle import BundleWithTruth

__all__ = ["DemoRecordings", "default_pipeline_path", "default_scenario_path", "make_recordings", "run_demo"]


def _repo() -> Path:
    return Path(str(files("pipelines"))).parent


def default_scenario_path() -> Path:
    """The scenario the demo simulates."""
    return _repo() / "configs" / "pipelines" / "demo-scenario.toml"


def default_pipeline_path() -> Path:
    """The pipeline the demo runs."""
    return _repo() / "configs" / "pipelines" / "default.toml"


@dataclass(frozen=True)
class DemoRecordings:
    """The recordings the demo makes: healthy passes for the baseline, and a day with a damage onset."""

    baseline: Path
    day: Path
    zone: Any
    onset_ns: int
    n_day_passes: int


def make_recordings(rec_dir: Path, *, scenario: Any = None, site: str = "demo", baseline_passes: int = 10,
                    healthy_passes: int = 3, damaged_passes: int = 5, severity: float = 0.3) -> DemoRecordings:
    """Simulate and record ``healthy-baseline.mcap`` and ``monitoring-day.mcap`` into ``rec_dir``.

    The day has ``healthy_passes`` healthy passes, then ``damaged_passes`` passes with a stiffness
    loss ``severity`` over 36-48 % of the bridge length, starting at ``onset_ns``.
    """
    from shm.io.mcap_write import write_bundles
    from simulator.run import simulate_passes_with_truth
    from simulator.scenario import DamageZone, load_scenario

    scen = scenario if scenario is not None else load_scenario(default_scenario_path())
    rec_dir.mkdir(parents=True, exist_ok=True)
    base_rec = rec_dir / "healthy-baseline.mcap"
    # the recordings carry the truth on its own channel, as `shm simulate` writes them; the monitor never reads it
    write_bundles(base_rec, simulate_passes_with_truth(scen, count=baseline_passes), site=site)
    zone = DamageZone(x_start_m=0.36 * scen.bridge.length_m, x_end_m=0.48 * scen.bridge.length_m,
                      severity=severity)
    damaged = dataclasses.replace(scen, bridge=dataclasses.replace(scen.bridge, damage=(zone,)),
                                  passes=dataclasses.replace(scen.passes, seed=scen.passes.seed + 1000))
    healthy = dataclasses.replace(scen, passes=dataclasses.replace(scen.passes, seed=scen.passes.seed + 500))
    day: list[BundleWithTruth] = list(simulate_passes_with_truth(healthy, count=healthy_passes))
    onset_ns = max(r.end_ns for r in day[-1].bundle.records.values()) + 5_000_000_000 if day else 0
    day += list(simulate_passes_with_truth(damaged, count=damaged_passes, t_start_ns=onset_ns))
    day_rec = rec_dir / "monitoring-day.mcap"
    write_bundles(day_rec, day, site=site)
    return DemoRecordings(base_rec, day_rec, zone, onset_ns, len(day))


def _asset_info(path: Path) -> dict[str, Any]:
    """``bridge`` and ``train`` of the first ``BridgeInfo`` / ``TrainInfo`` in a recording (for the layout)."""
    from pipelines.runners.batch import inbound_from_mcap
    from shm.meta import BridgeInfo, TrainInfo

    out: dict[str, Any] = {}
    for item in inbound_from_mcap(path):
        if isinstance(item.payload, BridgeInfo):
            out.setdefault("bridge", item.payload)
        elif isinstance(item.payload, TrainInfo):
            out.setdefault("train", item.payload)
        if len(out) == 2:
            break
    return out


def run_demo(*, out_dir: Path, scenario: str | None = None, baseline_passes: int = 10, healthy_passes: int = 3,
             damaged_passes: int = 5, severity: float = 0.3, rate: float = 20.0) -> int:
    """Run the demo into ``out_dir``; returns 0 when alarms were raised after the damage and none before."""
    from pipelines.baseline import fit_baseline, save_baseline
    from pipelines.config import load_pipeline_config
    from pipelines.dashboards.export import export_dashboards
    from pipelines.dashboards.metrics import MonitorMetrics, start_metrics_server
    from pipelines.graph import build_graph
    from pipelines.plots import plot_all
    from pipelines.runners.batch import COLUMNS, file_features, run_batch
    from pipelines.runners.live import LiveMonitor
    from pipelines.runners.replay import replay_recording
    from pipelines.transport.config import ZenohConfig
    from pipelines.transport.session import open_session
    from pipelines.transport.testing import free_port, tcp
    from shm.alarms import load_alarm_config
    from shm.io.mcap_write import McapWriter
    from shm.io.messages import Alarm, Result
    from simulator.scenario import load_scenario

    t0 = time.monotonic()
    out = Path(out_dir)
    rec_dir, res_dir, plot_dir = out / "recordings", out / "results", out / "plots"
    for d in (rec_dir, res_dir, plot_dir):
        d.mkdir(parents=True, exist_ok=True)
    scen_path = Path(scenario) if scenario else default_scenario_path()
    scen = load_scenario(scen_path)
    cfg = load_pipeline_config(default_pipeline_path())
    alarms_path = cfg.resolve(cfg.alarms)
    alarms = load_alarm_config(alarms_path) if alarms_path else None
    if alarms is not None:
        from pipelines.rulecheck import check_rules

        check_rules(alarms, cfg, file=str(alarms_path))
    site = cfg.site or "demo"
    cfg = dataclasses.replace(cfg, site=site)
    # every run is a new monitoring session: a state file left by an earlier run would make the
    # monitor skip the passes that run had already seen (the same recording, the same times)
    state_path = res_dir / "monitor-state.json"
    if state_path.exists():
        state_path.unlink()
        print(f"demo: removed {state_path} of an earlier run (each demo run starts clean)")
    print(f"demo: output folder {out.resolve()}")
    print(f"demo: scenario {scen_path.name}: {len(scen.bridge.spans_m)} span(s), {scen.bridge.length_m:.1f} m, "
          f"{len(scen.vehicles)} vehicle(s), {len(scen.sensors)} sensor(s)")

    # 1-2. healthy recording, baseline, and the monitoring day with a damage onset
    rec = make_recordings(rec_dir, scenario=scen, site=cfg.site, baseline_passes=baseline_passes,
                          healthy_passes=healthy_passes, damaged_passes=damaged_passes, severity=severity)
    base_rec, day_rec, zone, onset_ns = rec.baseline, rec.day, rec.zone, rec.onset_ns
    feats, tally = file_features(str(base_rec), cfg)
    n_base = tally.passes
    baseline, skipped = fit_baseline(cfg.methods, feats, false_alarm_rate=cfg.baseline_fit.false_alarm_rate,
                                     min_passes=cfg.baseline_fit.min_passes, sensors=tally.sensors)
    save_baseline(res_dir / "baseline.npz", baseline)
    print(f"demo: [{time.monotonic() - t0:5.1f} s] baseline from {n_base} healthy passes -> "
          f"{res_dir / 'baseline.npz'} ({', '.join(baseline.methods)})")
    for k, why in skipped.items():
        print(f"demo:   {k}: no baseline ({why})")
    print(f"demo: [{time.monotonic() - t0:5.1f} s] monitoring day: {healthy_passes} healthy passes, then damage "
          f"D = {severity:g} over {zone.x_start_m:.1f}-{zone.x_end_m:.1f} m for {damaged_passes} passes -> {day_rec}")

    # 3. live: replay over Zenoh on loopback into the monitor
    port = free_port()
    graph = build_graph(cfg, baseline=baseline, alarms=alarms)
    metrics = MonitorMetrics(alarms)
    server = start_metrics_server(metrics, port=0)
    live_rec = rec_dir / "monitor-live.mcap"
    recorder = McapWriter(live_rec)
    stop = threading.Event()
    try:
        with open_session(ZenohConfig().with_endpoints(listen=(tcp(port),))) as mon_node, \
                open_session(ZenohConfig().with_endpoints(connect=(tcp(port),))) as pub_node:
            mon = LiveMonitor(graph, node=mon_node, site=cfg.site, recorder=recorder, metrics=metrics,
                              state_path=state_path, idle_s=0.3)
            time.sleep(0.5)  # let the subscriber declaration reach the publishing peer
            sent: list[int] = []
            th = threading.Thread(target=lambda: sent.append(replay_recording(day_rec, pub_node, rate=rate, stop=stop)),
                                  daemon=True)
            th.start()
            print(f"demo: [{time.monotonic() - t0:5.1f} s] live: replaying over Zenoh (tcp/127.0.0.1:{port}) at "
                  f"{rate:g}x into the monitor; metrics on http://127.0.0.1:{server.port}/metrics")
            while th.is_alive() or time.monotonic() - mon._last_rx < 1.0:
                mon.poll(0.05)
            mon.close()
        import urllib.request

        scrape = urllib.request.urlopen(f"http://127.0.0.1:{server.port}/metrics", timeout=5).read().decode()
    finally:
        stop.set()
        recorder.close()
        server.close()
    live_results = [m for m in mon.published if isinstance(m, Result)]
    live_alarms = [m for m in mon.published if isinstance(m, Alarm)]
    print(f"demo: [{time.monotonic() - t0:5.1f} s] live: {mon.counters.messages} messages, {mon.counters.passes} "
          f"passes, {len(live_results)} results, {len(live_alarms)} alarm transitions -> {live_rec}")

    # 4. batch on the same recording, table, plots, dashboards
    import pandas as pd

    file_results, batch_alarms, rows = run_batch([str(day_rec)], cfg, baseline=baseline, alarms=alarms)
    table = pd.DataFrame(rows, columns=list(COLUMNS))
    table.to_parquet(res_dir / "results.parquet", index=False)
    table.to_csv(res_dir / "results.csv", index=False)
    plots = plot_all(file_results, rows, plot_dir, alarms=alarms, baseline=baseline)
    dash = export_dashboards(alarms, out / "dashboards", **_asset_info(day_rec)) if alarms is not None else []
    same = [repr(a) for a in batch_alarms] == [repr(a) for a in live_alarms]
    (out / "metrics.txt").write_text(scrape)

    # summary
    raised = [a for a in live_alarms if a.state in ("raised", "escalated")]
    before = [a for a in raised if a.t_ns < onset_ns]
    after = [a for a in raised if a.t_ns >= onset_ns]
    pass_order = sorted({(r.t_ns, r.pass_id) for r in live_results})
    index_of = {p: i for i, (_, p) in enumerate(pass_order)}
    first_damaged = sum(1 for t, _ in pass_order if t < onset_ns)
    print()
    print("=" * 78)
    print(f"demo summary ({time.monotonic() - t0:.1f} s)")
    print(f"  passes monitored live: {len(pass_order)} (damage from pass {first_damaged}, "
          f"zone {zone.x_start_m:.1f}-{zone.x_end_m:.1f} m, D = {severity:g})")
    print(f"  alarms raised before the damage: {len(before)}   after: {len(after)}")
    for a in live_alarms:
        print(f"    pass {index_of.get(a.pass_id, -1):>2}  {a.state:<11} {a.level:<7} {a.rule:<36} "
              f"{a.index} = {a.value:.3g}")
    damaged_res = [r for r in live_results if r.location_m is not None and r.t_ns >= onset_ns]
    for m in sorted({r.method for r in damaged_res}):
        mine = [r for r in damaged_res if r.method == m]
        hot = [float(r.location_m) for r in mine if r.indices.get("score", 0.0) >= 1.0 and r.location_m is not None]
        xs = hot or [float(r.location_m) for r in mine if r.location_m is not None]
        what = (f"{len(hot)} damaged pass(es) above threshold" if hot
                else f"{len(xs)} damaged pass(es), all below threshold")
        print(f"  {m}: damage located at {sum(xs) / len(xs):.1f} m on average over {what} "
              f"(true zone {zone.x_start_m:.1f}-{zone.x_end_m:.1f} m)")
    print(f"  batch analysis of the same recording gives the same alarms as live: {'yes' if same else 'NO'}")
    print(f"  recordings: {base_rec.name}, {day_rec.name}, {live_rec.name} in {rec_dir}")
    print(f"  results:    {res_dir / 'results.parquet'} ({len(table)} rows), {res_dir / 'baseline.npz'}")
    print(f"  plots:      {', '.join(p.name for p in plots)} in {plot_dir}")
    print(f"  dashboards: {', '.join(p.name for p in dash)} in {out / 'dashboards'}")
    print("=" * 78)
    ok = bool(after) and not before and same
    if not ok:
        print("demo: FAILED: expected alarms after the damage, none before, and batch == live")
    return 0 if ok else 1
