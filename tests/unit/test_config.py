"""Config binding: unknown keys, wrong types and out-of-range values name file, key and reason."""

from __future__ import annotations

from pathlib import Path

import pytest

from shm.config import ConfigError
from simulator.scenario import load_scenario

BASE = """
[bridge]
spans_m = [25.0]
E_pa = 3.5e10
I_m4 = 1.39
mass_per_m_kg = 18358.0

[[vehicles]]
model = "sprung_mass"
mass_kg = 5750.0
stiffness_n_per_m = 1.595e6

[motion]
speed_mps = 25.0

[track]
profile = "iso8608"
class = "A"

[[sensors]]
name = "mid"
on = "bridge"
quantity = "displacement"
x_m = 12.5
fs_hz = 1000.0
"""


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "scenario.toml"
    p.write_text(text)
    return p


def test_valid_scenario_binds_to_frozen_dataclasses(tmp_path: Path) -> None:
    s = load_scenario(write(tmp_path, BASE))
    assert s.bridge.spans_m == (25.0,)
    assert s.track.track_class == "A"
    assert s.sensors[0].x_m == 12.5
    with pytest.raises(AttributeError):
        s.bridge.E_pa = 1.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("old", "new", "key", "reason"),
    [
        ("E_pa = 3.5e10", "E_pa = 3.5e10\nE_mpa = 1.0", "bridge.E_mpa", "unknown key"),
        ("E_pa = 3.5e10", 'E_pa = "stiff"', "bridge.E_pa", "expected a number"),
        ("spans_m = [25.0]", "spans_m = [-25.0]", "bridge.spans_m[0]", "must be >= 0.5"),
        ("fs_hz = 1000.0", "fs_hz = 0.0", "sensors[0].fs_hz", "must be >= 0.001"),
        ("x_m = 12.5", "x_m = 30.0", "sensors[0].x_m", "off the bridge"),
        ('class = "A"', 'class = "Z"', "track.class", "A–H"),
        ('class = "A"', "class = true", "track.class", "expected a string"),
        ("speed_mps = 25.0", "speed = 25.0", "motion.speed", "unknown key"),
        ('model = "sprung_mass"', 'model = "bicycle"', "vehicles[0].model", "must be one of"),
    ],
)
def test_bad_values_name_the_key(tmp_path: Path, old: str, new: str, key: str, reason: str) -> None:
    assert old in BASE
    path = write(tmp_path, BASE.replace(old, new, 1))
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    assert info.value.key == key
    assert reason in info.value.reason
    assert str(path) in str(info.value)


def test_damage_severity_outside_unit_interval(tmp_path: Path) -> None:
    text = BASE + "\n[[bridge.damage]]\nx_start_m = 12.0\nx_end_m = 13.0\nseverity = 1.0\n"
    with pytest.raises(ConfigError) as info:
        load_scenario(write(tmp_path, text))
    assert info.value.key == "bridge.damage[0].severity"


def test_missing_required_key(tmp_path: Path) -> None:
    with pytest.raises(ConfigError) as info:
        load_scenario(write(tmp_path, BASE.replace("I_m4 = 1.39\n", "")))
    assert info.value.key == "bridge.I_m4"
    assert "missing" in info.value.reason


def test_model_specific_keys_required(tmp_path: Path) -> None:
    with pytest.raises(ConfigError) as info:
        load_scenario(write(tmp_path, BASE.replace("stiffness_n_per_m = 1.595e6\n", "")))
    assert info.value.key == "vehicles[0].stiffness_n_per_m"


def test_invalid_toml_and_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="invalid TOML"):
        load_scenario(write(tmp_path, "[bridge\n"))
    with pytest.raises(ConfigError, match="file not found"):
        load_scenario(tmp_path / "nope.toml")


def test_every_shipped_scenario_loads(repo_root: Path) -> None:
    files = sorted((repo_root / "configs" / "scenarios").glob("*.toml"))
    assert files, "no scenario presets shipped"
    for f in files:
        load_scenario(f)
