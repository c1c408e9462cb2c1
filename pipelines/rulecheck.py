"""Alarm rules checked against what a pipeline produces, at load time.

A rule naming a method the pipeline does not run, or a metric that method never reports, can never
fire: it is a configuration error (exit 2, one line naming the rule and the allowed names), found
when the rules are loaded rather than discovered after a missed alarm.

The metric names per method adapter are listed here (:data:`ADAPTER_METRICS`) beside the adapters'
index functions in :mod:`pipelines.stages.methods`; a test runs every adapter and checks that the
list holds every key it reports.
"""

from __future__ import annotations

from pathlib import Path

from pipelines.config import PipelineConfig
from shm.alarms import AlarmConfig
from shm.config import ConfigError

__all__ = ["ADAPTER_METRICS", "SCORED", "check_rules", "method_metrics"]

# The index keys each adapter's index function reports (pipelines.stages.methods) ...
ADAPTER_METRICS: dict[str, tuple[str, ...]] = {
    "cwt": ("damage_index", "mean_indicator"),
    "cwt_band": ("damage_index", "mean_indicator"),
    "if": ("damage_index", "traverse_delta", "rho", "damage_like", "leaving_shift", "leaving_peak_hz",
           "leaving_frequency_hz"),
    "cadr": ("damage_index", "severity"),
    "tsm": ("damage_index", "frequency_hz", "blind_phase"),
    "peaks": ("deck_acc_peak_mps2", "body_acc_peak_mps2"),
    "twin": ("damage_index",),
}
# ... and what the scoring stage adds (pipelines.stages.scoring): ``score`` for every method with a
# baseline reference, the fleet statistics for pooled methods.
SCORED: tuple[str, ...] = ("score",)
POOLED: tuple[str, ...] = ("fleet_index", "fleet_score")


def method_metrics(adapter: str) -> tuple[str, ...]:
    """Every metric a method of this adapter can report."""
    from pipelines.stages.methods import METHODS

    ad = METHODS[adapter]
    out = ADAPTER_METRICS.get(adapter, ("damage_index",))
    if ad.reference is not None:
        out = (*out, *SCORED)
    if getattr(ad, "pooled", False):
        out = (*out, *POOLED)
    return out


def check_rules(alarms: AlarmConfig, config: PipelineConfig, *, file: str | Path = "") -> None:
    """Raise :class:`shm.config.ConfigError` for the first rule no method of ``config`` can fire.

    Parameters
    ----------
    alarms
        The alarm configuration (user rules and the enabled code-limit rules).
    config
        The pipeline whose methods produce the indices.
    file
        The alarm file, named in the error.
    """
    methods = {m.name: m.adapter for m in config.methods}
    where = str(file) or "<alarms>"
    pipeline = config.source or "the pipeline configuration"
    user = {id(r): i for i, r in enumerate(alarms.rules)}
    for r in alarms.all_rules():
        key = f"rules[{user[id(r)]}]" if id(r) in user else "code_limits"
        if r.method not in methods:
            raise ConfigError(where, f"{key}.method", f"rule {r.name!r} watches method {r.method!r}, which "
                              f"{pipeline} does not run; methods: {', '.join(methods) or '(none)'}")
        allowed = method_metrics(methods[r.method])
        if r.metric not in allowed:
            raise ConfigError(where, f"{key}.metric", f"rule {r.name!r} watches metric {r.metric!r}, which method "
                              f"{r.method!r} never reports; metrics: {', '.join(allowed)}")
