"""Scenario consistency errors are raised by ``load_scenario``, naming the file and key they come from.

Oracle: the scenario contract (docs/configs.md): relative paths resolve next to the scenario file; a bad key in a
train preset names the preset file; a sensor on a missing vehicle, axle or DOF of a train preset, a sensor rate
above 1/dt, a modal reduction beyond the mesh and a train that stops on the bridge without ``t_end_s`` name the
scenario file and the offending key.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from shm.config import ConfigError
from simulator.run import simulate_pass
from simulator.scenario import load_scenario

BRIDGE = """
[bridge]
spans_m = [20.0]
E_pa = 3.0e10
I_m4 = 1.0
mass_per_m_kg = 10000.0
elements_per_span = 10
damping_ratio = 0.01
[motion]
speed_mps = 20.0
[track]
approach_m = 5.0
exit_m = 0.0
[solver]
free_vibration_s = 0.1
"""

TWO_AXLE = """
name = "one two-axle vehicle"
[[vehicles]]
model = "two_axle"
mass_kg = 10000.0
stiffness_n_per_m = 1e6
axle_mass_kg = 500.0
pitch_inertia_kgm2 = 1e4
axle_spacing_m = 5.0
"""

SPRUNG = """
[[vehicles]]
model = "sprung_mass"
mass_kg = 1000.0
stiffness_n_per_m = 1e6
x0_m = -2.0
"""


def _sensor(**kw: object) -> str:
    lines = ["[[sensors]]", 'name = "s"', "fs_hz = 100.0"]
    lines += [f"{k} = {v!r}".replace("'", '"') for k, v in kw.items()]
    return "\n".join(lines) + "\n"


def _write(folder: Path, text: str, name: str = "scenario.toml") -> Path:
    p = folder / name
    p.write_text(text)
    return p


@pytest.fixture
def preset_dir(tmp_path: Path) -> Path:
    sub = tmp_path / "cases"
    sub.mkdir()
    (sub / "train.toml").write_text(TWO_AXLE)
    return sub


def test_bad_key_in_a_train_preset_names_the_preset(preset_dir: Path) -> None:
    (preset_dir / "bad.toml").write_text(TWO_AXLE + "bogus_key = 3\n")
    path = _write(preset_dir, 'train = "bad.toml"\n' + BRIDGE)
    with pytest.raises(ConfigError) as exc:
        load_scenario(path)
    assert exc.value.file.endswith("bad.toml") and exc.value.key == "vehicles[0].bogus_key"


@pytest.mark.parametrize(("sensor", "key", "words"), [
    ({"on": "vehicle", "vehicle": 3, "dof": "body", "quantity": "acceleration"}, "sensors[0].vehicle", "no vehicle 3"),
    ({"on": "vehicle", "vehicle": 0, "dof": "bogie1", "quantity": "acceleration"}, "sensors[0].dof", "bogie1"),
    ({"on": "vehicle", "vehicle": 0, "dof": "axle3", "quantity": "contact_force"}, "sensors[0].dof", "axle1…axle2"),
])
def test_vehicle_sensor_of_a_train_preset_fails_at_load(preset_dir: Path, sensor: dict, key: str, words: str) -> None:
    path = _write(preset_dir, 'train = "train.toml"\n' + BRIDGE + _sensor(**sensor))
    with pytest.raises(ConfigError) as exc:
        load_scenario(path)
    assert exc.value.file == str(path) and exc.value.key == key and words in exc.value.reason


def test_hslm_train_has_no_vehicle_dofs(tmp_path: Path, repo_root: Path) -> None:
    hslm = repo_root / "configs" / "trains" / "hslm_a1.toml"
    path = _write(tmp_path, f'train = "{hslm}"\n' + BRIDGE + _sensor(on="vehicle", dof="body",
                                                                      quantity="acceleration"))
    with pytest.raises(ConfigError, match="moving-force") as exc:
        load_scenario(path)
    assert exc.value.key == "sensors[0].dof"


def test_relative_paths_resolve_next_to_the_scenario(preset_dir: Path, tmp_path: Path,
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    x = np.linspace(-50.0, 50.0, 201)
    z = 1e-3 * np.sin(2 * np.pi * x / 10.0)
    (preset_dir / "rail.csv").write_text("x_m,z_m\n" + "".join(f"{a},{b}\n" for a, b in zip(x, z, strict=True)))
    text = ('train = "train.toml"\n' + BRIDGE.replace("[track]", '[track]\nprofile = "file"\nfile = "rail.csv"')
            + _sensor(on="vehicle", dof="axle1", quantity="displacement"))
    _write(preset_dir, text)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    s = load_scenario(Path("..") / "cases" / "scenario.toml")
    assert s.track.file == str((preset_dir / "rail.csv").resolve())
    assert s.train == str((preset_dir / "train.toml").resolve())
    # the rigid-contact axle on the approach (x < 0) follows the file's rail exactly
    b = simulate_pass(s)
    y = b.records["s"].samples
    t = np.arange(y.size) / 100.0
    x_axle = -5.0 + 20.0 * t
    on_approach = (x_axle < -0.5) & (t > 0.02)
    np.testing.assert_allclose(y[on_approach], 1e-3 * np.sin(2 * np.pi * x_axle[on_approach] / 10.0), atol=2e-5)


def test_missing_profile_file(tmp_path: Path) -> None:
    path = _write(tmp_path, BRIDGE.replace("[track]", '[track]\nprofile = "file"\nfile = "none.csv"') + SPRUNG)
    with pytest.raises(ConfigError, match="not found") as exc:
        load_scenario(path)
    assert exc.value.file == str(path) and exc.value.key == "track.file"


def test_sensor_rate_above_the_integration_rate(tmp_path: Path) -> None:
    text = BRIDGE.replace("free_vibration_s", "dt_s = 0.01\nfree_vibration_s") + SPRUNG + _sensor(
        on="bridge", x_m=10.0, quantity="displacement").replace("100.0", "500.0")
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError, match="integration rate") as exc:
        load_scenario(path)
    assert exc.value.key == "sensors[0].fs_hz"


def test_train_stopping_on_the_bridge_needs_t_end(tmp_path: Path) -> None:
    # kinematics: from x0 = -2 m at 10 m/s with -4 m/s² the axle stops at -2 + 100/8 = 10.5 m < 20 m
    path = _write(tmp_path, BRIDGE.replace("speed_mps = 20.0", "speed_mps = 10.0\nacceleration_mps2 = -4.0") + SPRUNG)
    with pytest.raises(ConfigError, match="10.500 m") as exc:
        load_scenario(path)
    assert exc.value.file == str(path) and exc.value.key == "motion.acceleration_mps2"


def test_modes_beyond_the_mesh(tmp_path: Path) -> None:
    # 10 elements, rigid supports: 11 nodes × 2 DOFs − 2 supports = 20 free DOFs
    path = _write(tmp_path, BRIDGE.replace("damping_ratio", "modes = 21\ndamping_ratio") + SPRUNG)
    with pytest.raises(ConfigError, match="20 free DOFs") as exc:
        load_scenario(path)
    assert exc.value.key == "bridge.modes"


@pytest.mark.parametrize(("table", "line"), [
    ("bridge", "E_pa = -1.0"), ("bridge", "elements_per_span = 0"), ("motion", "speed_mps = 0.0"),
    ("solver", "dt_s = 0.0"), ("bridge", "spans_m = [20.0, -1.0]"), ("track", "approach_m = -1.0"),
])
def test_non_positive_values_are_rejected(tmp_path: Path, table: str, line: str) -> None:
    key = line.split(" = ")[0]
    text = "\n".join(ln for ln in BRIDGE.splitlines() if not ln.startswith(key + " "))
    path = _write(tmp_path, text.replace(f"[{table}]", f"[{table}]\n{line}") + SPRUNG)
    with pytest.raises(ConfigError) as exc:
        load_scenario(path)
    assert exc.value.file == str(path) and exc.value.key.startswith(f"{table}.{key}")


def test_hslm_contact_force_on_any_axle(tmp_path: Path, repo_root: Path) -> None:
    """Oracle: EN 1991-2 Annex E, HSLM-A10 — the moving-force axle load of axle 20 (simulator.hslm table)."""
    from simulator.hslm import hslm_layout

    hslm = repo_root / "configs" / "trains" / "hslm_a10.toml"
    path = _write(tmp_path, f'train = "{hslm}"\n' + BRIDGE.replace("approach_m = 5.0", "approach_m = 0.0")
                  + _sensor(on="vehicle", dof="axle20", quantity="contact_force"))
    s = load_scenario(path)
    from dataclasses import replace

    b = simulate_pass(replace(s, solver=replace(s.solver, t_end_s=0.05)))
    np.testing.assert_allclose(b.records["s"].samples, hslm_layout("A10").loads_n[19], rtol=1e-12)
    bad = _write(tmp_path, f'train = "{hslm}"\n' + BRIDGE + _sensor(on="vehicle", dof="axle999",
                                                                   quantity="contact_force"), "bad.toml")
    with pytest.raises(ConfigError, match="axle1…axle") as exc:
        load_scenario(bad)
    assert exc.value.key == "sensors[0].dof"
    with pytest.raises(ConfigError, match="axle1, axle2"):
        load_scenario(_write(tmp_path, BRIDGE + SPRUNG + _sensor(on="vehicle", dof="wheel",
                                                                 quantity="acceleration"), "bad2.toml"))


def test_train_past_the_bridge(tmp_path: Path) -> None:
    path = _write(tmp_path, BRIDGE + SPRUNG.replace("x0_m = -2.0", "x0_m = 20.5"))
    with pytest.raises(ConfigError, match="past the bridge") as exc:
        load_scenario(path)
    assert exc.value.key == "vehicles[0].x0_m"


def test_negative_contact_force_warns(tmp_path: Path) -> None:
    """Oracle: a wheel in rigid contact pulled down by the rail (here a 1 cm, 1 m long bump at 30 m/s lifts the
    light axle) has a negative contact force; the model keeps contact and must say so."""
    x = np.linspace(-20.0, 40.0, 1201)
    z = np.where(np.abs(x - 10.0) < 0.5, 0.01 * np.cos(np.pi * (x - 10.0)) ** 2, 0.0)
    (tmp_path / "bump.csv").write_text("x_m,z_m\n" + "".join(f"{a},{b}\n" for a, b in zip(x, z, strict=True)))
    veh = ("[[vehicles]]\nmodel = \"quarter_car\"\nmass_kg = 1000.0\nstiffness_n_per_m = 1e5\naxle_mass_kg = 100.0\n"
           "tyre_stiffness_n_per_m = 1e8\nx0_m = -2.0\n")
    text = BRIDGE.replace("speed_mps = 20.0", "speed_mps = 30.0").replace(
        "[track]", '[track]\nprofile = "file"\nfile = "bump.csv"') + veh
    s = load_scenario(_write(tmp_path, text))
    with pytest.warns(RuntimeWarning, match="lift off"):
        simulate_pass(s)


def test_temperature_that_makes_e_negative(tmp_path: Path) -> None:
    # E(T) = E_pa (1 + κ (T − T_ref)) = E_pa (1 − 0.02 · 70) < 0
    text = BRIDGE.replace("damping_ratio", "temperature_coefficient_per_c = -0.02\ndamping_ratio") + SPRUNG + \
        "[passes]\ntemperature_c = 90.0\n"
    with pytest.raises(ConfigError, match="must be > 0") as exc:
        load_scenario(_write(tmp_path, text))
    assert exc.value.key == "bridge.temperature_coefficient_per_c"
