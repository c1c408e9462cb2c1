"""Hostile configuration files: every failure to read, decode or parse is the one-line ConfigError,
and identifiers must be topic-safe.

Oracle: the contract of :func:`shm.config.load_toml` / :func:`shm.config.load_config`: they return
or raise :class:`shm.config.ConfigError`, nothing else, for any bytes and any path.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pipelines.config import PipelineConfig, load_pipeline_config
from shm.alarms import AlarmConfig
from shm.config import ConfigError, load_config, load_toml
from shm.config.binding import check_id

FUZZ_FILES = 2_000  # mutated alarm and pipeline files per run: about 8 s on one shared core
FUZZ_SEED = 7


@pytest.mark.parametrize("raw", [b"\xff\xfe\x00a = 1", b"a = " + b"[" * 5000 + b"]" * 5000,
                                 b"a = " + b"{b = " * 2000 + b"1" + b"}" * 2000, b"a = \"\x00\"", b"\x00" * 10])
def test_undecodable_or_too_deep_files_are_config_errors(tmp_path: Path, raw: bytes) -> None:
    # finding: UnicodeDecodeError and RecursionError escaped as "failed: ..." (exit 1)
    p = tmp_path / "c.toml"
    p.write_bytes(raw)
    with pytest.raises(ConfigError):
        load_toml(p)


def test_bad_paths_are_config_errors(tmp_path: Path) -> None:
    # finding: "embedded null byte" escaped as a ValueError
    for p in (str(tmp_path / "a\0b.toml"), tmp_path, tmp_path / "missing.toml"):
        with pytest.raises(ConfigError):
            load_toml(p)


@pytest.mark.parametrize("bad", ["", "a/b", "**", "../x", "x y", "a\nb", "x\"} or vector(1) #", "é", "🚆", "a..b",
                                 "-x", "x" * 65, "$x", "a*"])
def test_unsafe_identifiers_are_rejected(bad: str) -> None:
    assert check_id(bad) is not None


@pytest.mark.parametrize("good", ["B1", "north-3", "B.1", "demo_site", "T1"])
def test_safe_identifiers_are_accepted(good: str) -> None:
    assert check_id(good) is None


def test_rule_names_and_bridge_patterns_are_checked(tmp_path: Path) -> None:
    base = 'site = "demo"\n[[rules]]\nname = "{name}"\nmethod = "cwt"\nmetric = "damage_index"\n' \
           'warning = 1.0\nalarm = 2.0\nbridge_id = "{bridge}"\n'
    ok = tmp_path / "ok.toml"
    ok.write_text(base.format(name="r1", bridge="north-*"))
    assert load_config(AlarmConfig, ok).rules[0].bridge_id == "north-*"
    for name, bridge in (('x\\"} or vector(1) #', "*"), ("r1", "line 5/*"), ("r 1", "*"), ("r1", '\\"\\\\')):
        bad = tmp_path / "bad.toml"
        bad.write_text(base.format(name=name, bridge=bridge))
        with pytest.raises(ConfigError):
            load_config(AlarmConfig, bad)


def _mutate(rng: np.random.Generator, text: bytes) -> bytes:
    b = bytearray(text)
    how = rng.integers(5)
    if how == 0 and b:
        for _ in range(int(rng.integers(1, 6))):
            b[int(rng.integers(len(b)))] = int(rng.integers(256))
    elif how == 1:
        b = b[: int(rng.integers(len(b) + 1))]
    elif how == 2:
        tokens = [b"1e308", b"-1e308", b"nan", b"inf", b"\"\"", b"\"a/b\"", b"\"**\"", b"\"../x\"", b"[" * 300,
                  b"\x00", b"\xff\xfe", b"9" * 5000, b"{}", b"[[rules]]\n", b"\"\xf0\x9f\x9a\x86\"", b"-1", b"0"]
        t = tokens[int(rng.integers(len(tokens)))]
        i = int(rng.integers(len(b) + 1))
        b[i:i + int(rng.integers(0, 8))] = t
    elif how == 3:
        lines = bytes(b).split(b"\n")
        rng.shuffle(lines)
        b = bytearray(b"\n".join(lines))
    else:
        i = int(rng.integers(len(b) + 1))
        b = b[:i] + b[i:i + 40] * int(rng.integers(1, 5)) + b[i:]
    return bytes(b)


def test_seeded_config_fuzz_raises_only_config_errors(tmp_path: Path, request: pytest.FixtureRequest) -> None:
    root = Path(request.config.rootpath)
    seeds = [(AlarmConfig, (root / "configs/alarms/default.toml").read_bytes()),
             (AlarmConfig, (root / "configs/alarms/strict.toml").read_bytes()),
             (PipelineConfig, (root / "configs/pipelines/synthetic.toml").read_bytes())]
    rng = np.random.default_rng(FUZZ_SEED)
    p = tmp_path / "f.toml"
    errors = 0
    for _ in range(FUZZ_FILES):
        cls, text = seeds[int(rng.integers(len(seeds)))]
        p.write_bytes(_mutate(rng, text))
        try:
            if cls is PipelineConfig:
                load_pipeline_config(p)
            else:
                load_config(cls, p)
        except ConfigError as exc:
            errors += 1
            assert "\n" not in str(exc).strip() or len(str(exc)) < 2000
    assert errors > FUZZ_FILES // 4
