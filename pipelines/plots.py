"""PNG plots of a batch analysis against the healthy baseline: each method's damage index over the passes
with the baseline's healthy band and threshold, the CWT scalogram with the detected location, IF curves
against the baseline curve, CADR per segment.

The ``*_figure`` functions build a :class:`matplotlib.figure.Figure` from the tidy rows / results of
:mod:`pipelines.runners.batch` (``None`` when the data hold nothing to draw), so tests can inspect
lines and labels; :func:`plot_all` writes them as PNG (matplotlib's Agg backend, no display needed)
and returns the paths written.

The index panel of a method draws, in the index's own unit:

- the healthy band: the range of the baseline's healthy indices (each pass scored against the
  reference learned without it, :func:`shm.damage.baseline.leave_one_out`), and their fitted trend at
  each pass's speed;
- the baseline threshold: the index at which the pass's score reaches 1.0, at the pass's speed and
  leverage (:meth:`pipelines.baseline.MethodBaseline.score` is linear in the index, so two evaluations
  give it exactly);
- the warning and alarm levels of the alarm rules on the method's ``score``, mapped into index units the
  same way (CUSUM rules act on an accumulated statistic, not on one pass's index, and are left out);
- the passes, red where the method's alarm rule was active after the pass.

Methods without a baseline (the peak accelerations) draw their metrics that a rule watches, with the
rule's levels (EN 1990 limits in m/s²).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from pipelines.baseline import Baseline, MethodBaseline
from pipelines.runners.batch import FileResult
from shm.alarms import AlarmConfig
from shm.io.messages import Result

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["INDEX_UNITS", "PLOT_NAMES", "THRESHOLD_LABEL", "cadr_figure", "cwt_scalogram_figure",
           "if_curves_figure", "index_trend_figure", "plot_all"]

INDEX_UNITS: dict[str, str] = {
    "cwt": "peak of d(x), healthy σ",
    "cwt_band": "peak of d(x), healthy σ",
    "if": "leaving-peak frequency drop (f₀ − f)/f₀, –",
    "cadr": "largest segment change (r − r̄)/s, healthy σ",
    "tsm": "frequency drop (f₀ − f)/f₀, –",
    "twin": "matched-subspace statistic, –",
}
"""Adapter → what ``damage_index`` measures and its unit (``–``: dimensionless), for axis labels."""

THRESHOLD_LABEL = "baseline threshold"
"""Label prefix of the threshold line in every index panel (tests look for it)."""

PLOT_NAMES = ("index_trend.png", "cwt_scalogram.png", "if_curves.png", "cadr_segments.png")
"""The files :func:`plot_all` writes, when the data allow."""

PASS_AXIS_LABEL = "pass number (in time order)"


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _index_at_score(mb: MethodBaseline, score: float, speed_mps: float) -> float:
    """The index value at which ``mb.score`` equals ``score`` for a pass at ``speed_mps``."""
    s0, s1 = mb.score(0.0, speed_mps), mb.score(1.0, speed_mps)
    if not (math.isfinite(s0) and math.isfinite(s1)) or s1 == s0:
        return math.nan
    return (score - s0) / (s1 - s0)


def _unit(unit: str) -> str:
    return unit.replace("^2", "²")


def _finite(values: Sequence[float]) -> list[float]:
    return [v for v in values if math.isfinite(v)]


def _maybe_symlog(ax: Any, values: Sequence[float], ref: float) -> None:
    """Symmetric log scale when the values reach far beyond the threshold, so both stay readable."""
    vals = _finite(values)
    if ref > 0 and vals and max(abs(v) for v in vals) > 20 * ref:
        ax.set_yscale("symlog", linthresh=ref)


def _baseline_panel(ax: Any, m: str, mb: MethodBaseline, pts: list[tuple[int, float, float, bool]],
                    alarms: AlarmConfig | None, bridge: str) -> None:
    """``pts``: (pass number, speed, index, alarm active) of method ``m``."""
    x = [p[0] for p in pts]
    healthy = _finite(mb.healthy_index)
    if healthy:
        ax.axhspan(min(healthy), max(healthy), color="tab:green", alpha=0.15,
                   label=f"healthy band ({len(healthy)} baseline passes)")
    trend = [_index_at_score(mb, 0.0, p[1]) for p in pts]
    thr = [_index_at_score(mb, 1.0, p[1]) for p in pts]
    ax.plot(x, trend, color="tab:green", lw=1, ls=":", label="healthy trend at the pass speed")
    ax.plot(x, thr, color="red", lw=1.2, ls="--", drawstyle="steps-mid",
            label=f"{THRESHOLD_LABEL} (false-alarm rate {mb.false_alarm_rate:g})")
    if alarms is not None:
        for rule in alarms.rules_for(bridge, m, "score"):
            if rule.detector != "level":
                continue
            for level, colour in ((rule.warning, "orange"), (rule.alarm, "darkred")):
                if level == 1.0:
                    continue  # the baseline threshold itself
                ax.plot(x, [_index_at_score(mb, level, p[1]) for p in pts], color=colour, lw=0.8, ls="-.",
                        drawstyle="steps-mid", label=f"{rule.name} level score {level:g}")
    y = [p[2] for p in pts]
    ax.plot(x, y, "o-", ms=4, color="tab:blue", lw=1, label=m)
    hot = [(p[0], p[2]) for p in pts if p[3]]
    if hot:
        ax.plot(*zip(*hot, strict=True), "o", color="red", ms=6, label="alarm active")
    _maybe_symlog(ax, y, max(abs(v) for v in _finite([*thr, 1e-300])))
    ax.set_ylabel(f"{m} damage index\n({INDEX_UNITS.get(mb.adapter, '–')})", fontsize=8)


def index_trend_figure(rows: Sequence[dict[str, Any]], *, baseline: Baseline | None,
                       alarms: AlarmConfig | None) -> Figure | None:
    """Each method's damage index over the passes against its baseline (see the module docstring).

    Methods without a baseline show their metrics that an alarm rule watches, with the rule's levels.
    """
    valid = [r for r in rows if r["metric"] and math.isfinite(r["value"])]
    passes = sorted({(r["t_ns"], r["pass_id"]) for r in valid})
    if not passes:
        return None
    order = {p: i for i, (_, p) in enumerate(passes)}
    active: set[tuple[str, str]] = {(r["method"], r["pass_id"]) for r in valid if r["alarm"] == "alarm"}
    panels: list[tuple[str, list[dict[str, Any]]]] = []
    for m in sorted({r["method"] for r in valid}):
        mine = [r for r in valid if r["method"] == m]
        if baseline is not None and baseline.get(m) is not None:
            sel = [r for r in mine if r["metric"] == "damage_index"]
        else:
            sel = [r for r in mine if r["metric"] not in ("score", "damage_index")
                   and math.isfinite(r.get("threshold", math.nan))]
        if sel:
            panels.append((m, sel))
    if not panels:
        return None
    plt = _plt()
    fig, axes = plt.subplots(len(panels), 1, figsize=(11, 2.3 * len(panels) + 0.8), sharex=True, squeeze=False)
    for ax, (m, sel) in zip(axes[:, 0], panels, strict=True):
        mb = baseline.get(m) if baseline is not None else None
        bridge = sel[0]["bridge_id"]
        if mb is not None:
            pts = sorted((order[r["pass_id"]], float(r["speed_mps"]), float(r["value"]), (m, r["pass_id"]) in active)
                         for r in sel)
            _baseline_panel(ax, m, mb, pts, alarms, bridge)
        else:
            units = set()
            for metric in sorted({r["metric"] for r in sel}):
                pts2 = sorted((order[r["pass_id"]], float(r["value"])) for r in sel if r["metric"] == metric)
                line, = ax.plot([p[0] for p in pts2], [p[1] for p in pts2], "o-", ms=4, lw=1, label=metric)
                for rule in (alarms.rules_for(bridge, m, metric) if alarms is not None else []):
                    units.add(rule.unit)
                    ax.axhline(rule.alarm, color=line.get_color(), ls="--", lw=1,
                               label=f"alarm level of {rule.name}: {rule.alarm:g} {_unit(rule.unit)}")
            unit = ", ".join(sorted(_unit(u) for u in units if u)) or "–"
            ax.set_ylabel(f"{m}\n({unit})", fontsize=8)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, borderaxespad=0.0)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel(PASS_AXIS_LABEL)
    n_base = next((mb.n_passes for mb in (baseline.methods.values() if baseline else [])), 0)
    fig.suptitle("Damage index of every pass against the healthy baseline"
                 + (f" ({n_base} healthy passes)" if n_base else ""), fontsize=9)
    fig.tight_layout()
    return fig


def _best(results: Sequence[Result], method: str) -> Result | None:
    cand = [r for r in results if r.method == method and r.indices and math.isfinite(r.indices.get("score", math.nan))]
    return max(cand, key=lambda r: r.indices["score"]) if cand else None


def cwt_scalogram_figure(file_results: Sequence[FileResult], *, method: str = "cwt",
                         baseline: Baseline | None = None) -> Figure | None:
    """The CWT coefficients against position of the most damage-like pass, with its detected location and,
    below, its indicator ``d(x)`` against the healthy reference (d = 0: the healthy expectation) and the
    baseline threshold of its peak (the CWT index) at the pass's speed."""
    results = [r for fr in file_results for r in fr.results]
    best = _best(results, method)
    cwt = next((fr.cwt[best.pass_id] for fr in file_results if best and best.pass_id in fr.cwt), None)
    if best is None or cwt is None:
        return None
    plt = _plt()
    x = np.asarray(cwt["position_m"])
    f = np.asarray(cwt["frequencies_hz"])
    c = np.asarray(cwt["coefficients"])
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True, gridspec_kw={"height_ratios": [3, 1.3]})
    m = ax.pcolormesh(x, f, np.abs(c), shading="auto", cmap="viridis")
    fig.colorbar(m, ax=[ax, ax2], label="|W| (m/s²)")
    if best.location_m is not None:
        ax.axvline(best.location_m, color="red", ls="--", label=f"detected {best.location_m:.1f} m")
        ax2.axvline(best.location_m, color="red", ls="--")
        ax.legend(loc="upper right", fontsize=8)
    spatial = cwt.get("domain") == "position"
    ax.set_ylabel("pseudo-frequency (cycles/m)" if spatial else "pseudo-frequency (Hz)")
    ax.set_title(f"CWT scalogram (Mexican hat) of pass {best.pass_id}, score {best.indices['score']:.2f}", fontsize=9)
    prof = best.details.get("indicator")
    if prof is not None:
        ax2.plot(best.details["position_m"], prof, color="k", lw=1, label="d(x) of this pass")
        mb = baseline.get(method) if baseline is not None else None
        if mb is not None:
            thr = _index_at_score(mb, 1.0, float(best.details.get("speed_mps", math.nan)))
            if math.isfinite(thr):
                ax2.axhline(thr, color="red", ls=":", lw=1, label=f"{THRESHOLD_LABEL} of the peak")
        ax2.legend(loc="upper right", fontsize=7)
    ax2.set_ylabel("d(x) (healthy σ)")
    ax2.set_xlabel("position on the bridge (m)")
    return fig


def if_curves_figure(results: Sequence[Result], *, method: str = "if") -> Figure | None:
    """Instantaneous-frequency curves of every pass against the healthy baseline curve."""
    sel = [r for r in results if r.method == method and "if_hz" in r.details]
    if not sel:
        return None
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 4))
    for r in sel:
        hot = r.indices.get("score", 0.0) >= 1.0
        ax.plot(r.details["position_m"], r.details["if_hz"], color="red" if hot else "tab:blue", lw=0.8,
                alpha=0.8 if hot else 0.35)
    ax.plot(sel[0].details["position_m"], sel[0].details["baseline_if_hz"], color="k", lw=2, label="baseline")
    ax.plot([], [], color="tab:blue", label="passes below threshold")
    ax.plot([], [], color="red", label="passes at or above threshold")
    ax.set_xlabel("first axle position on the bridge (m)")
    ax.set_ylabel("instantaneous frequency (Hz)")
    ax.set_title("SSQ instantaneous frequency over the traverse against the healthy baseline", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def cadr_figure(results: Sequence[Result], *, method: str = "cadr") -> Figure | None:
    """CADR per segment of the most damage-like pass, and the mean of the other passes (0: as healthy)."""
    sel = [r for r in results if r.method == method and "cadr" in r.details]
    if not sel:
        return None
    best = _best(sel, method) or sel[-1]
    plt = _plt()
    edges = np.asarray(best.details["segment_edges_m"])
    centres = 0.5 * (edges[:-1] + edges[1:])
    width = 0.8 * np.diff(edges)
    fig, ax = plt.subplots(figsize=(8, 3.8))
    others = np.array([r.details["cadr"] for r in sel if r is not best])
    if others.size:
        ax.bar(centres, others.mean(axis=0), width=width, color="lightgray", label="mean of the other passes")
    ax.bar(centres, best.details["cadr"], width=0.5 * width, color="tab:red", label=f"pass {best.pass_id}")
    ax.axhline(0, color="k", lw=0.8, label="healthy baseline (0)")
    ax.set_xlabel("segment centre on the bridge (m)")
    ax.set_ylabel("CADR (–, 0 = as the baseline)")
    ax.set_title("Curvature-area damage ratio per segment against the healthy baseline", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def plot_all(file_results: Sequence[FileResult], rows: Sequence[dict[str, Any]], out_dir: Path, *,
             alarms: AlarmConfig | None, baseline: Baseline | None = None) -> list[Path]:
    """Every plot that the data allow, as PNG files in ``out_dir`` (names from :data:`PLOT_NAMES`)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    results = [r for fr in file_results for r in fr.results]
    figures = [index_trend_figure(rows, baseline=baseline, alarms=alarms),
               cwt_scalogram_figure(file_results, baseline=baseline),
               if_curves_figure(results), cadr_figure(results)]
    paths = []
    for name, fig in zip(PLOT_NAMES, figures, strict=True):
        if fig is None:
            continue
        fig.savefig(out_dir / name, dpi=110)
        _plt().close(fig)
        paths.append(out_dir / name)
    return paths
