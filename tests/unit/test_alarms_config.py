"""Alarm configuration files and the built-in EN 1990 code limits.

Oracle for the limits: EN 1990:2002/A1:2005 Annex A2 — A2.4.4.2.1(4)P (deck acceleration 3.5 m/s²
ballasted, 5 m/s² direct fastening) and Table A2.9 (comfort 1.0 / 1.3 / 2.0 m/s²).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from shm.alarms import (
    AlarmConfig,
    AlarmPolicy,
    CodeLimits,
    Indication,
    comfort_rule,
    deck_acceleration_rule,
    load_alarm_config,
)
from shm.config import ConfigError


@pytest.mark.parametrize("name", ["default.toml", "strict.toml"])
def test_shipped_alarm_configs_load(repo_root: Path, name: str) -> None:
    cfg = load_alarm_config(repo_root / "configs" / "alarms" / name)
    assert cfg.all_rules()
    assert len({r.name for r in cfg.all_rules()}) == len(cfg.all_rules())


def test_code_limits_are_the_en1990_values() -> None:
    assert deck_acceleration_rule("ballasted").alarm == 3.5
    assert deck_acceleration_rule("direct_fastening").alarm == 5.0
    c = comfort_rule("very_good", "acceptable")
    assert (c.warning, c.alarm) == (1.0, 2.0)
    assert comfort_rule("good", "good").alarm == 1.3
    with pytest.raises(ValueError, match="track='slab'"):
        deck_acceleration_rule("slab")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="must not exceed"):
        comfort_rule("acceptable", "good")


def test_deck_limit_rule_raises_above_3_5_on_ballast() -> None:
    p = AlarmPolicy(AlarmConfig(code_limits=CodeLimits(deck_acceleration=True)))
    s = p.initial_state()
    s, ev = p.step(s, Indication("b", "peaks", "deck_acc_peak_mps2", 3.4, "p0", 0))
    assert [e.level for e in ev] == ["warning"]  # above 80 % of 3.5
    s, ev = p.step(s, Indication("b", "peaks", "deck_acc_peak_mps2", 3.6, "p1", 1))
    assert [(e.kind, e.threshold) for e in ev] == [("escalated", 3.5)]


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "alarms.toml"
    p.write_text(text)
    return p


@pytest.mark.parametrize(("text", "key", "reason"), [
    ('[[rules]]\nname="a"\nmethod="m"\nmetric="x"\nwarning=1\nalarm=2\nlevel=3\n', "rules[0].level", "unknown key"),
    ('[[rules]]\nname="a"\nmethod="m"\nmetric="x"\nwarning=3\nalarm=2\n', "rules[0].warning", "must be <= alarm"),
    ('[[rules]]\nname="a"\nmethod="m"\nmetric="x"\nwarning=1\nalarm=2\non_delay_passes=0\n',
     "rules[0].on_delay_passes", "must be >= 1"),
    ('[[rules]]\nname="a"\nmethod="m"\nmetric="x"\nwarning=1\nalarm=2\ndirection="up"\n', "rules[0].direction",
     "must be one of"),
    ('[[rules]]\nname="a"\nmethod="m"\nmetric="x"\nwarning=1\nalarm=2\n[[rules]]\nname="a"\nmethod="m"\n'
     'metric="y"\nwarning=1\nalarm=2\n', "rules[1].name", "duplicate"),
    ('[code_limits]\ntrack="slab"\n', "code_limits.track", "must be one of"),
    ('[code_limits]\ncomfort_warning="acceptable"\ncomfort_alarm="good"\n', "code_limits.comfort_warning",
     "higher level"),
])
def test_bad_alarm_config_names_file_and_key(tmp_path: Path, text: str, key: str, reason: str) -> None:
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as exc:
        load_alarm_config(path)
    assert exc.value.key == key and reason in exc.value.reason and str(path) in str(exc.value)


def test_shipped_alarm_files_name_only_what_the_default_pipeline_produces() -> None:
    """Oracle: the rule check of every command that loads rules (a rule naming no method or metric of the
    pipeline is refused), on the alarm files the project ships."""
    from pathlib import Path

    from pipelines.config import load_pipeline_config
    from pipelines.rulecheck import check_rules
    from shm.alarms import load_alarm_config

    root = Path(__file__).resolve().parents[2]
    cfg = load_pipeline_config(root / "configs" / "pipelines" / "default.toml")
    for name in ("default.toml", "drive_by.toml", "strict.toml"):
        path = root / "configs" / "alarms" / name
        check_rules(load_alarm_config(path), cfg, file=str(path))
    rules = {r.name for r in load_alarm_config(root / "configs" / "alarms" / "default.toml").rules}
    assert {"twin_damage", "twin_fleet", "if_damage", "cadr_damage"} <= rules
    drive_by = load_alarm_config(root / "configs" / "alarms" / "drive_by.toml").rules
    assert {r.method for r in drive_by} == {"twin"}  # train-mounted sensors only
