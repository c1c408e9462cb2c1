"""The ``[[vehicles.seats]]`` table and the seat comfort figures.

Oracles: the scenario contract (docs/configs.md): a seat table binds to a frozen dataclass, unknown keys and
out-of-range values are rejected naming the file and the key (``vehicles[0].seats[1].body``), in a train preset
the preset file; a sensor on a seat the vehicle does not have names ``sensors[i].dof``. EN 1990 Table A2.9 for
the levels of :func:`simulator.comfort.seat_comfort` (limits 1.0, 1.3 and 2.0 m/s²).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from shm.config import ConfigError
from simulator.comfort import seat_comfort
from simulator.scenario import load_scenario

HEAD = """
[bridge]
spans_m = [20.0]
E_pa = 3.0e10
I_m4 = 1.0
mass_per_m_kg = 10000.0
elements_per_span = 6
damping_ratio = 0.01
[motion]
speed_mps = 20.0
"""

COACH = """
model = "railcar_10dof"
mass_kg = 30000.0
pitch_inertia_kgm2 = 1.3e6
bogie_mass_kg = 2800.0
bogie_pitch_inertia_kgm2 = 2500.0
wheelset_mass_kg = 1600.0
primary_stiffness_n_per_m = 2.0e6
secondary_stiffness_n_per_m = 6.0e5
bogie_spacing_m = 17.5
wheelbase_m = 2.5
"""

SEAT = """
[[vehicles.seats]]
mass_kg = 80.0
frequency_hz = 5.0
damping_ratio = 0.25
"""


def _write(tmp_path: Path, text: str, name: str = "s.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_seats_bind_to_frozen_dataclasses(tmp_path: Path) -> None:
    sc = load_scenario(_write(tmp_path, HEAD + "[[vehicles]]" + COACH + SEAT + SEAT + "offset_ahead_m = -4.0\n"))
    seats = sc.vehicles[0].seats
    assert [s.offset_ahead_m for s in seats] == [0.0, -4.0] and seats[0].body == 1
    with pytest.raises(AttributeError):
        seats[0].mass_kg = 1.0  # type: ignore[misc]


@pytest.mark.parametrize(("extra", "key", "words"), [
    ("stiffness_n_per_m = 1e5\n", "vehicles[0].seats[1].stiffness_n_per_m", "unknown key"),
    ("body = 2\n", "vehicles[0].seats[1].body", "1 car body"),
    ("offset_ahead_m = 30.0\n", "vehicles[0].seats[1].offset_ahead_m", "bogie_spacing_m"),
    ("frequency_hz = 0.0\n", "vehicles[0].seats[1].frequency_hz", ""),
])
def test_bad_seat_keys_name_file_and_key(tmp_path: Path, extra: str, key: str, words: str) -> None:
    second = SEAT.replace("frequency_hz = 5.0\n", "") if extra.startswith("frequency_hz") else SEAT
    text = HEAD + "[[vehicles]]" + COACH + SEAT + second + extra
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError) as exc:
        load_scenario(path)
    assert exc.value.file == str(path) and exc.value.key == key and words in exc.value.reason


def test_seats_refused_on_a_vehicle_without_car_body(tmp_path: Path) -> None:
    two_axle = ('model = "two_axle"\nmass_kg = 10000.0\nstiffness_n_per_m = 1e6\naxle_mass_kg = 500.0\n'
                'pitch_inertia_kgm2 = 1e4\naxle_spacing_m = 5.0\n')
    with pytest.raises(ConfigError) as exc:
        load_scenario(_write(tmp_path, HEAD + "[[vehicles]]\n" + two_axle + SEAT))
    assert exc.value.key == "vehicles[0].seats" and "railcar_10dof and articulated" in exc.value.reason


def test_seat_error_in_a_train_preset_names_the_preset(tmp_path: Path) -> None:
    preset = _write(tmp_path, 'name = "coach"\n[[vehicles]]' + COACH + SEAT + "body = 3\n", "train.toml")
    with pytest.raises(ConfigError) as exc:
        load_scenario(_write(tmp_path, 'train = "train.toml"\n' + HEAD))
    assert exc.value.file == str(preset) and exc.value.key == "vehicles[0].seats[0].body"


def test_sensor_on_a_missing_seat_names_sensors_dof(tmp_path: Path) -> None:
    sensor = ('[[sensors]]\nname = "p"\non = "vehicle"\nquantity = "acceleration"\nfs_hz = 100.0\n'
              'dof = "seat2_floor"\n')
    path = _write(tmp_path, HEAD + "[[vehicles]]" + COACH + SEAT + sensor)
    with pytest.raises(ConfigError) as exc:
        load_scenario(path)
    assert exc.value.key == "sensors[0].dof" and "seat1_floor" in exc.value.reason
    ok = load_scenario(_write(tmp_path, HEAD + "[[vehicles]]" + COACH + SEAT + sensor.replace("seat2", "seat1")))
    assert ok.sensors[0].dof == "seat1_floor"


def test_seat_comfort_levels_follow_table_a2_9() -> None:
    c = seat_comfort(np.array([0.2, -1.25, 0.3]), np.array([[0.1, 0.9], [-0.95, 0.0]]))
    assert (c.floor_peak_mps2, c.passenger_peak_mps2) == (1.25, 0.95)
    assert (c.level, c.passenger_level) == ("good", "very good")
    assert seat_comfort([2.0], [2.01]).level == "acceptable"
    assert seat_comfort([2.0], [2.01]).passenger_level == "not acceptable"
    with pytest.raises(ValueError, match="floor_mps2 is empty"):
        seat_comfort([], [1.0])
    with pytest.raises(ValueError, match="passenger_mps2 has 1 non-finite"):
        seat_comfort([1.0], [np.nan])
