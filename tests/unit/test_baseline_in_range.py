"""``shm baseline`` calibrates on the passes that decide: left-out passes outside the others' range drop out.

A live pass whose covariates leave the healthy range is withheld (``out_of_range``), so its index never
meets the threshold. In the leave-one-out the extreme passes are exactly such passes (the others' range
does not contain them); their extrapolated indices must not widen the thresholds of the interior ones.

Oracle: a method whose index is a known number per pass, and whose reference's range is the min–max of
its passes' speeds: the fitted spread and the fleet calibration's offsets and scale are recomputed by
hand from the interior passes only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest

from pipelines.baseline import fit_method_baseline
from pipelines.config import MethodConfig
from pipelines.stages import methods as stage_methods
from pipelines.stages.methods import MethodAdapter


@dataclass(frozen=True)
class _Pass:
    speed_mps: float
    value: float


@dataclass(frozen=True)
class _Range:
    low: float
    high: float


def _reference(fs: list[_Pass], cfg: Any = None) -> _Range:
    return _Range(min(f.speed_mps for f in fs), max(f.speed_mps for f in fs))


def _index(f: _Pass, ref: _Range, cfg: Any = None) -> tuple[dict[str, float], None, dict[str, Any]]:
    inside = ref.low <= f.speed_mps <= ref.high
    return ({"damage_index": f.value}, None,
            {"zone_statistics": [f.value, -f.value], "in_range": inside})


@pytest.fixture()
def adapter(monkeypatch: pytest.MonkeyPatch) -> MethodConfig:
    ad = MethodAdapter(features=lambda *a: None, reference=_reference, index=_index, fleet_passes=lambda cfg: 3)
    monkeypatch.setitem(stage_methods.METHODS, "_ranged", ad)
    return MethodConfig(name="ranged", kind="_ranged")


def test_left_out_extreme_passes_do_not_set_the_thresholds(adapter: MethodConfig) -> None:
    rng = np.random.default_rng(3)
    speeds = np.linspace(20.0, 30.0, 12)
    values = rng.standard_normal(12)
    values[0], values[-1] = 25.0, -30.0  # the slowest and the fastest pass: extrapolated, wild
    passes = [_Pass(float(v), float(x)) for v, x in zip(speeds, values, strict=True)]
    mb = fit_method_baseline(adapter, passes, false_alarm_rate=0.01, min_passes=5)
    interior = values[1:-1]
    # the index model: a linear speed trend over the interior passes, its residual spread
    x = np.c_[np.ones(10), speeds[1:-1]]
    res = interior - x @ np.linalg.lstsq(x, interior, rcond=None)[0]
    assert mb.model.n_passes == 10
    assert mb.std == pytest.approx(float(np.sqrt(res @ res / (10 - 2))), rel=1e-6)
    # the fleet calibration: zone offsets and the pooled spread of the interior passes' zone statistics
    z = np.c_[interior, -interior]
    assert mb.fleet.offsets == pytest.approx(tuple(z.mean(axis=0)))
    assert mb.fleet.scale == pytest.approx(math.sqrt(float(np.sum((z - z.mean(axis=0)) ** 2)) / (9 * 2)))
    # every pass's left-out index is still kept for plots
    assert mb.healthy_index == pytest.approx(tuple(values))


def test_too_few_interior_passes_keep_them_all(adapter: MethodConfig) -> None:
    # six passes at distinct speeds: the slowest and the fastest are extrapolated, four interior ones are
    # fewer than min_passes, so every pass calibrates
    passes = [_Pass(20.0 + k, x) for k, x in enumerate((0.3, -0.2, 0.5, 0.1, -0.4, 0.2))]
    mb = fit_method_baseline(adapter, passes, false_alarm_rate=0.01, min_passes=5)
    assert mb.model.n_passes == len(passes)
