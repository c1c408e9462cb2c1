"""Scenario populations: reproducible draws, valid scenario files, the f1 band and the distributions.

Oracles: the simulator's own finite-element modal analysis (``build_bridge(...).freqs_hz[0]``) against the
sampler's closed-form ``f1 = (π/(2L²)) sqrt(EI/m)``; EN 1991-2 Figure 6.10 limits restated here; vehicle
frequencies from the simulator's model matrices; sampling statistics (mean and binomial standard errors);
``tomllib`` for the TOML writer; the scenario loader for every written file.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from shm.config import ConfigError, bind
from simulator.bridge import build_bridge
from simulator.distributions import Dist
from simulator.population import (
    PopulationError,
    draw_population,
    draw_scenario,
    sample_scenarios,
    write_population,
)
from simulator.population_spec import load_population_spec
from simulator.scenario import BridgeConfig, VehicleConfig, load_scenario
from simulator.toml_write import dumps
from simulator.vehicles.models import build_vehicle

ROOT = Path(__file__).resolve().parents[2]
SMOKE = ROOT / "configs" / "populations" / "smoke.toml"
DEV = ROOT / "configs" / "populations" / "development.toml"

FE_F1_REL = 2e-4
"""FE first frequency vs the target: Hermitian elements converge as h⁴ (10 elements per span: < 1e-5) and the
file's values are rounded to 6 significant digits (1e-6); continuous unequal spans are rescaled by one
eigen-solution, exact up to the same rounding."""

POSITION_M = 1e-3
"""Positions are written with 6 significant digits: up to ±5e-4 m at each end on a 180 m bridge."""

SIGMAS = 4.5
"""Sampling-statistics tolerance in standard errors (a false failure about once in 10⁵ runs)."""


def _band(span_m: float) -> tuple[float, float]:
    """EN 1991-2 Figure 6.10, restated: upper 94.76 L^-0.748; lower 80/L (L <= 20 m), 23.58 L^-0.592."""
    lower = 80.0 / span_m if span_m <= 20.0 else 23.58 * span_m**-0.592
    return lower, 94.76 * span_m**-0.748


@pytest.fixture(scope="module")
def dev():  # type: ignore[no-untyped-def]
    return load_population_spec(DEV)


def test_same_seed_same_files_and_other_seed_other_files(dev, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    a = [dumps(s) for s in sample_scenarios(dev, 20, 5)]
    assert a == [dumps(s) for s in sample_scenarios(dev, 20, 5)]
    b = [dumps(s) for s in sample_scenarios(dev, 20, 6)]
    assert all(x != y for x, y in zip(a, b, strict=True))
    write_population(dev, draw_population(dev, count=4, seed=5), tmp_path / "one")
    write_population(dev, draw_population(dev, count=4, seed=5), tmp_path / "two")
    for f in sorted((tmp_path / "one").iterdir()):
        assert f.read_bytes() == (tmp_path / "two" / f.name).read_bytes(), f.name


def test_scenario_i_does_not_depend_on_the_count(dev) -> None:  # type: ignore[no-untyped-def]
    few = sample_scenarios(dev, 3, 11)
    many = sample_scenarios(dev, 40, 11)
    assert few == many[:3]
    assert draw_scenario(dev, seed=11, index=39).scenario == many[39]


def test_one_table_changed_leaves_the_other_tables_draws(dev) -> None:  # type: ignore[no-untyped-def]
    other = replace(dev, vehicles=replace(dev.vehicles, model=Dist(value="sprung_mass")))
    a, b = sample_scenarios(dev, 10, 3), sample_scenarios(other, 10, 3)
    for x, y in zip(a, b, strict=True):
        assert x["bridge"] == y["bridge"] and x["track"] == y["track"] and x["motion"] == y["motion"]
        assert {v["model"] for v in y["vehicles"]} == {"sprung_mass"}


@pytest.mark.parametrize("spec_file,count", [(SMOKE, 20), (DEV, 60)])
def test_every_draw_loads_and_its_fe_f1_lies_in_the_band(spec_file: Path, count: int, tmp_path: Path) -> None:
    spec = load_population_spec(spec_file)
    draws = draw_population(spec, count=count, seed=2)
    written = write_population(spec, draws, tmp_path)
    lo_range, hi_range = spec.bridge.f1_range_hz
    for d, path in zip(draws, written.files, strict=True):
        s = load_scenario(path)
        assert s.bridge.bridge_id == d.summary["bridge_id"] and s.name == d.summary["name"]
        healthy = bind(BridgeConfig, {k: v for k, v in d.scenario["bridge"].items() if k != "damage"})
        f1_fe = float(build_bridge(healthy).freqs_hz[0])
        target = d.summary["f1_hz"]
        assert f1_fe == pytest.approx(target, rel=FE_F1_REL), path.name
        lower, upper = _band(max(s.bridge.spans_m))
        assert max(lower, lo_range) * (1 - 1e-6) <= target <= min(upper, hi_range) * (1 + 1e-6), path.name
        assert 10.0 <= min(s.bridge.spans_m) and max(s.bridge.spans_m) <= 60.0
        assert 5000.0 <= s.bridge.mass_per_m_kg <= 25000.0


def test_spans_uniform_range_and_choice_frequencies(dev) -> None:  # type: ignore[no-untyped-def]
    n = 1500
    fast = replace(dev, bridge=replace(dev.bridge, continuous=Dist(value=False)))  # no eigen-solutions
    draws = draw_population(fast, count=n, seed=8)
    first = np.array([d.scenario["bridge"]["spans_m"][0] for d in draws])
    assert first.min() >= 10.0 and first.max() <= 60.0
    # U(10, 60): mean 35, sd 50/sqrt(12)
    assert abs(first.mean() - 35.0) < SIGMAS * (50.0 / math.sqrt(12.0)) / math.sqrt(n)
    counts = {k: sum(len(d.scenario["bridge"]["spans_m"]) == k for d in draws) for k in (1, 2, 3)}
    for k, p in zip((1, 2, 3), (0.6, 0.3, 0.1), strict=True):
        assert abs(counts[k] / n - p) < SIGMAS * math.sqrt(p * (1 - p) / n), (k, counts)
    damaged = sum(d.summary["damaged"] for d in draws) / n
    assert abs(damaged - 0.5) < SIGMAS * math.sqrt(0.25 / n)
    classes = [d.scenario["track"]["class"] for d in draws]
    assert abs(classes.count("A") / n - 0.5) < SIGMAS * math.sqrt(0.25 / n)


def test_distribution_kinds_statistics() -> None:
    rng = np.random.default_rng(0)
    n = 4000
    x = np.array([Dist(loguniform=(2.0, 8.0)).draw(rng) for _ in range(n)])
    assert x.min() >= 2.0 and x.max() <= 8.0
    assert abs(np.mean(np.log(x)) - math.log(4.0)) < SIGMAS * (math.log(4.0) / math.sqrt(3.0)) / math.sqrt(n)
    k = np.array([Dist(integers=(1, 3)).draw(rng) for _ in range(n)])
    assert set(k.tolist()) == {1, 2, 3}
    y = np.array([Dist(normal=(0.0, 1.0), clip=(-0.5, 2.0)).draw(rng) for _ in range(n)])
    assert y.min() >= -0.5 and y.max() <= 2.0
    c = [Dist(choice=("a", "b"), weights=(3.0, 1.0)).draw(rng) for _ in range(n)]
    assert abs(c.count("a") / n - 0.75) < SIGMAS * math.sqrt(0.75 * 0.25 / n)
    assert Dist(value=20).draw(rng) == 20


def test_damage_zone_inside_one_span_with_drawn_severity(dev) -> None:  # type: ignore[no-untyped-def]
    for d in draw_population(dev, count=200, seed=4):
        zones = d.scenario["bridge"].get("damage", [])
        assert d.summary["damaged"] == bool(zones)
        for z in zones:
            spans = d.scenario["bridge"]["spans_m"]
            j = d.summary["damage_span"] - 1
            start = sum(spans[:j])
            assert start - 1e-9 <= z["x_start_m"] < z["x_end_m"] <= start + spans[j] + 1e-9
            assert z["x_end_m"] - z["x_start_m"] == pytest.approx(0.08 * spans[j], abs=POSITION_M)
            assert 0.05 <= z["severity"] <= 0.3


def test_vehicle_frequencies_from_the_model_matrices(dev) -> None:  # type: ignore[no-untyped-def]
    seen = set()
    for d in draw_population(dev, count=80, seed=9):
        v = d.scenario["vehicles"][0]
        cfg = bind(VehicleConfig, v)
        f = build_vehicle(cfg).natural_frequencies_hz()
        model = v["model"]
        seen.add(model)
        assert 0.8 <= d.summary["body_hz"] <= 3.0
        if model in ("sprung_mass", "two_axle"):  # bounce uncoupled from the (rigid-contact) axles and pitch
            assert f[0 if model == "sprung_mass" else np.argmin(abs(f - d.summary["body_hz"]))] == pytest.approx(
                d.summary["body_hz"], rel=1e-4)
        if model == "quarter_car":  # the uncoupled definitions bracket the coupled pair
            assert f[0] < d.summary["body_hz"] * (1 + 1e-4) and f[1] > d.summary["axle_hz"] * (1 - 1e-4)
            assert 8.0 <= d.summary["axle_hz"] <= 20.0
        assert len(d.scenario["vehicles"]) == 2
        assert d.scenario["vehicles"][0]["x0_m"] > d.scenario["vehicles"][1]["x0_m"]
    assert seen == {"sprung_mass", "quarter_car", "two_axle", "railcar_10dof"}


def test_template_and_vary_reach_every_scenario(dev) -> None:  # type: ignore[no-untyped-def]
    for s in sample_scenarios(dev, 5, 1):
        assert s["measurement"]["odometry"]["gnss_sigma_m"] == 0.5
        assert 0.0 <= s["measurement"]["sensors"]["gain_sigma"] <= 0.02


def test_template_colliding_with_a_drawn_key_is_refused(dev) -> None:  # type: ignore[no-untyped-def]
    bad = replace(dev, template={"motion": {"speed_mps": 10.0}})
    with pytest.raises(PopulationError, match=r"template\.motion\.speed_mps"):
        sample_scenarios(bad, 1, 0)
    bad = replace(dev, vary={"track.class": Dist(value="A")})
    with pytest.raises(PopulationError, match=r"vary\.track\.class"):
        sample_scenarios(bad, 1, 0)


@pytest.mark.parametrize("text,key", [
    ("[bridge]\nspan_m = {uniformm = [10, 60]}\n", "bridge.span_m.uniformm"),
    ("[bridge]\nspan_m = {uniform = [60, 10]}\n", "bridge.span_m.uniform"),
    ("[bridge]\nspan_m = {uniform = [10, 60], choice = [1]}\n", "bridge.span_m.choice"),
    ("[bridge]\nspan_m = {uniform = [2, 60]}\n", "bridge.span_m"),
    ("[bridge]\nspan_m = 20\nspans = {uniform = [1, 3]}\n", "bridge.spans"),
    ("[bridge]\nspan_m = 20\nwrong = 1\n", "bridge.wrong"),
    ("[bridge]\nspan_m = 20\n[track]\nclass = \"Z\"\n", "track.class"),
    ("[bridge]\nspan_m = 20\n[vehicles]\nmodel = \"quarter_car\"\n[vehicles.quarter_car]\naxle_mass_kg = 100\n",
     "vehicles.quarter_car.axle_hop_hz"),
    ("prefix = \"a/b\"\n[bridge]\nspan_m = 20\n", "prefix"),
    ("[bridge]\nspan_m = 20\n[damage]\nseverity = {choice = [0.1, 1.5]}\n", "damage.severity"),
])
def test_bad_spec_names_file_and_key(tmp_path: Path, text: str, key: str) -> None:
    path = tmp_path / "spec.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_population_spec(path)
    assert info.value.file == str(path) and info.value.key == key, str(info.value)


def test_toml_writer_round_trips() -> None:
    data = {"a": 1, "b": 2.5e-7, "c": "x \"q\" é", "d": [1, 2], "e": True,
            "t": {"k": 1.0, "sub": {"z": "y"}, "arr": [{"p": 1, "deep": {"q": 2}}, {"p": 2}]},
            "odd key": {"n": [[1, 2], [3]]}, "list": [{"x": 0}]}
    assert tomllib.loads(dumps(data, header="line one\nline two")) == data
    with pytest.raises(ValueError, match="finite"):
        dumps({"x": math.nan})


def test_onset_and_growth_reach_the_damage_zone_and_load(tmp_path: Path) -> None:
    path = tmp_path / "spec.toml"
    path.write_text(SMOKE.read_text().replace("[damage]\nprobability = 0.5",
                                              "[damage]\nprobability = 1.0\nonset_pass = {integers = [2, 5]}\n"
                                              "growth_per_pass = 0.01"))
    spec = load_population_spec(path)
    draws = draw_population(spec, count=6, seed=3)
    written = write_population(spec, draws, tmp_path / "out")
    for d, f in zip(draws, written.files, strict=True):
        zone = load_scenario(f).bridge.damage[0]
        assert 2 <= zone.onset_pass <= 5 and zone.onset_pass == d.summary["onset_pass"]
        assert zone.growth_per_pass == 0.01
