"""``shm detectability`` argument errors: exit 2 with one line naming the option and the problem.

Oracle: the documented contract of the command (docs/methods.md, "Detectability"); the checks run before
any simulation, so the command is called in-process.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from shm.cli.main import main

SCENARIO = """
[bridge]
spans_m = [16.0]
E_pa = 3.5e10
I_m4 = 0.6
mass_per_m_kg = 9000.0
elements_per_span = 8
[[vehicles]]
model = "sprung_mass"
mass_kg = 10000.0
stiffness_n_per_m = 1.6e6
[motion]
speed_mps = 20.0
[[sensors]]
name = "body_acc"
on = "vehicle"
dof = "body"
quantity = "acceleration"
fs_hz = 100.0
snr_db = 20.0
[[sensors]]
name = "clean_acc"
on = "bridge"
x_m = 8.0
quantity = "acceleration"
fs_hz = 100.0
"""


@pytest.mark.parametrize(("extra", "message"), [
    (["--damage", "6:10"], "--damage '6:10': expected X0:X1:SEVERITY"),
    (["--damage", "6:x:0.1"], "X1 'x' is not a number"),
    (["--damage", "10:6:0.1"], "X1 (6 m) must be greater than X0 (10 m)"),
    (["--damage", "6:20:0.1"], "the zone [6, 20] m is off the bridge [0, 16] m"),
    (["--damage", "6:10:1"], "SEVERITY must lie in (0, 1), got 1"),
    (["--damage", "6:10:0.1", "--sensors", "nope"], "--sensors: unknown sensor 'nope'; the scenario has body_acc, "
                                                    "clean_acc"),
    (["--damage", "6:10:0.1", "--sensors", "clean_acc"], "sensor 'clean_acc' has no noise model"),
    (["--damage", "6:10:0.1", "--passes-pooled", "1,0"], "--passes-pooled '1,0': 0 must lie in [1, 10000]"),
    (["--damage", "6:10:0.1", "--nuisances", "wind"], "--nuisances 'wind': 'wind' is not one of"),
])
def test_bad_arguments_exit_2_with_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: list[str],
                                            message: str) -> None:
    path = tmp_path / "s.toml"
    path.write_text(SCENARIO)
    assert main(["detectability", str(path), *extra]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("shm detectability: error: ")
    assert message in err
