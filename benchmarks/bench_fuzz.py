"""Hostile input, the long run: mutated config files, fuzzed messages and corrupt recordings.

Reuses the seeded generators of the test suite, at counts too large for it:

- configs: ``_mutate`` of ``tests/unit/test_config_hostile.py`` on the same seed files, each loaded
  through the real loaders (``load_pipeline_config`` / ``load_config(AlarmConfig, ...)``) in-process.
  Outcomes: ok, ConfigError; any other exception is a crash.
- messages: ``_mutate`` of ``tests/unit/test_io_hostile.py`` through :func:`shm.io.decode` in-process
  (accepted within the limits, or DecodeError by reason; anything else, or an accepted message outside
  the limits, is a crash); then, unless ``--no-zenoh``, ``_mutate`` of
  ``tests/integration/test_zenoh_hostile.py`` published over real Zenoh (two local sessions) to a
  validating subscriber (accepted or malformed by reason; an ``internal`` reason or a message missing
  is a crash).
- recordings: :func:`fuzz_recordings.corrupt` of ``recordings/sample.mcap``, every kind in turn; each
  file through ``shm info`` (every second one with ``--skip-corrupt``) and ``shm analyze`` (a pipeline
  with the peaks method; every ``--full-every``-th round of files, a round being one file of each
  kind, also with the default pipeline); every ``--replay-every``-th round through ``shm replay
  --rate max`` with nobody listening (every second such round with ``--skip-corrupt``). The commands run
  in-process (``shm.cli.main.main``) in a worker process; a run not finished after ``--timeout-s`` is
  a hang (the worker is killed and replaced). Oracle: :func:`fuzz_recordings.problem`.

Prints one table (inputs, outcomes by kind, crashes, hangs, time) with the machine and the date; exit
code 1 when there was a crash or a hang. Figures go to docs/performance.md, "Hostile input (fuzzing)".

Usage::

    nice .venv/bin/python benchmarks/bench_fuzz.py [--configs 10000] [--messages 10000] [--live 2000]
        [--recordings 1000] [--full-every 12] [--replay-every 4] [--seed 1] [--timeout-s 120] [--no-zenoh]
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import io
import logging
import multiprocessing as mp
import os
import platform
import sys
import tempfile
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import cpu_model  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
for sub in ("tests", "tests/unit", "tests/integration"):  # the generators live beside the tests
    sys.path.insert(0, str(ROOT / sub))

LIGHT_PIPELINE = 'site = ""\nalarms = ""\n[[methods]]\nname = "peaks"\nsensors = "auto"\nband_hz = [0.0, 30.0]\n'


@dataclass
class Part:
    """One row of the table."""

    name: str
    inputs: int = 0
    outcomes: Counter[str] = field(default_factory=Counter)
    crashes: list[str] = field(default_factory=list)
    hangs: int = 0
    seconds: float = 0.0
    slowest_s: float = 0.0


# -- configs -------------------------------------------------------------------------------------------------
def fuzz_configs(n: int, seed: int, tmp: Path) -> Part:
    from test_config_hostile import _mutate

    from pipelines.config import PipelineConfig, load_pipeline_config
    from shm.alarms import AlarmConfig
    from shm.config import ConfigError, load_config

    seeds = [(AlarmConfig, (ROOT / "configs/alarms/default.toml").read_bytes()),
             (AlarmConfig, (ROOT / "configs/alarms/strict.toml").read_bytes()),
             (PipelineConfig, (ROOT / "configs/pipelines/synthetic.toml").read_bytes()),
             (PipelineConfig, (ROOT / "configs/pipelines/default.toml").read_bytes())]
    rng = np.random.default_rng(seed)
    part = Part("configs (mutated TOML, real loaders)")
    t0 = time.perf_counter()
    p = tmp / "f.toml"
    for _ in range(n):
        cls, text = seeds[int(rng.integers(len(seeds)))]
        p.write_bytes(_mutate(rng, text))
        t = time.perf_counter()
        try:
            if cls is PipelineConfig:
                load_pipeline_config(p)
            else:
                load_config(cls, p)
            part.outcomes["ok"] += 1
        except ConfigError:
            part.outcomes["ConfigError"] += 1
        except Exception as exc:  # noqa: BLE001 - a crash: counted and named
            part.crashes.append(f"{type(exc).__name__}: {str(exc)[:200]}")
        part.slowest_s = max(part.slowest_s, time.perf_counter() - t)
        part.inputs += 1
    part.seconds = time.perf_counter() - t0
    return part


# -- messages ------------------------------------------------------------------------------------------------
def fuzz_messages(n: int, seed: int) -> Part:
    from test_io_hostile import REASONS, _mutate, _valid_messages, _within_limits

    from shm.io import DecodeError, decode, encode

    rng = np.random.default_rng(seed)
    seeds = [encode(m) for m in _valid_messages()]  # type: ignore[arg-type]
    part = Part("messages (mutated, shm.io.decode)")
    t0 = time.perf_counter()
    for _ in range(n):
        schema, data = seeds[int(rng.integers(len(seeds)))]
        bad = _mutate(rng, data, schema.message_encoding == "json")
        t = time.perf_counter()
        try:
            msg = decode(schema.name, bad)
            _within_limits(msg)
            part.outcomes["accepted"] += 1
        except DecodeError as exc:
            if exc.reason not in REASONS:
                part.crashes.append(f"unknown reason {exc.reason!r}")
            part.outcomes[exc.reason] += 1
        except Exception as exc:  # noqa: BLE001 - AssertionError from _within_limits included
            part.crashes.append(f"{schema.name}: {type(exc).__name__}: {str(exc)[:200]}")
        part.slowest_s = max(part.slowest_s, time.perf_counter() - t)
        part.inputs += 1
    part.seconds = time.perf_counter() - t0
    return part


def fuzz_live(n: int, seed: int, timeout_s: float) -> Part:
    from test_zenoh_hostile import _mutate

    from pipelines.testing import synthetic_passes, wire_messages
    from pipelines.transport.config import ZenohConfig
    from pipelines.transport.publisher import Publisher
    from pipelines.transport.session import open_session
    from pipelines.transport.subscriber import Subscriber
    from pipelines.transport.testing import free_port, tcp

    rng = np.random.default_rng(seed)
    wire = wire_messages(synthetic_passes([1.0]))
    part = Part("messages (mutated, live over Zenoh)")
    t0 = time.perf_counter()
    port = free_port()
    with open_session(ZenohConfig().with_endpoints(listen=(tcp(port),))) as a, \
            open_session(ZenohConfig().with_endpoints(connect=(tcp(port),))) as b:
        sub = Subscriber(a, "shm/**")
        pub = Publisher(b)
        if not pub.wait_for_peers(1, 10):
            part.crashes.append("the two Zenoh sessions did not link")
            return part
        for k in range(n):
            m = wire[int(rng.integers(len(wire)))]
            pub.put(m.topic, _mutate(rng, m.data))
            if k % 200 == 199:  # let the subscriber keep up (its queue is bounded)
                sub.drain(0.0)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and sub.stats().received < n:
            sub.drain(0.2)
        sub.drain(0.5)
        st = sub.stats()
    part.inputs = n
    part.outcomes["accepted"] = st.accepted
    for reason, count in st.reasons.items():
        part.outcomes[reason] += count
    if st.received != n:
        part.crashes.append(f"received {st.received} of {n}")
    if "internal" in st.reasons:
        part.crashes.append(f"{st.reasons['internal']} exception(s) in the callback")
    part.seconds = time.perf_counter() - t0
    return part


# -- recordings ----------------------------------------------------------------------------------------------
def _worker(conn: Any) -> None:
    """Runs ``shm`` commands in-process (main thread: replay installs signal handlers) until told to stop."""
    from shm.cli.main import main

    logging.basicConfig(level=logging.WARNING, force=True, format="%(levelname)s %(name)s: %(message)s")
    while True:
        argv = conn.recv()
        if argv is None:
            return
        out, err = io.StringIO(), io.StringIO()
        root = logging.getLogger()
        handler = logging.StreamHandler(err)
        root.handlers = [handler]
        escaped = ""
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                rc = main(argv)
            except SystemExit as exc:
                rc = exc.code if isinstance(exc.code, int) else 2
            except BaseException as exc:  # noqa: BLE001 - anything escaping main is a crash
                escaped, rc = f"{type(exc).__name__}: {str(exc)[:300]}", -1
        conn.send((rc, out.getvalue()[-100_000:], err.getvalue()[-100_000:], escaped))


class Worker:
    """A child process running commands, replaced when one hangs."""

    def __init__(self) -> None:
        self._ctx = mp.get_context("spawn")  # a clean interpreter: no Zenoh threads inherited
        self._start()

    def _start(self) -> None:
        self.conn, child = self._ctx.Pipe()
        self.proc = self._ctx.Process(target=_worker, args=(child,), daemon=True)
        self.proc.start()

    def run(self, argv: list[str], timeout_s: float) -> Any:
        from fuzz_recordings import Run

        t = time.perf_counter()
        self.conn.send(argv)
        if not self.conn.poll(timeout_s):
            self.proc.kill()
            self.proc.join()
            self._start()
            return Run(tuple(argv), None, "", "", time.perf_counter() - t)
        try:
            rc, out, err, escaped = self.conn.recv()
        except EOFError:  # the worker died (a signal, an abort in native code)
            code = self.proc.exitcode
            self.proc.join()
            self._start()
            return Run(tuple(argv), -999, "", "", time.perf_counter() - t, f"worker died (exit {code})")
        return Run(tuple(argv), rc, out, err, time.perf_counter() - t, escaped)

    def close(self) -> None:
        self.conn.send(None)
        self.proc.join(10)


def fuzz_recordings(n: int, seed: int, tmp: Path, *, full_every: int, replay_every: int,
                    timeout_s: float) -> list[Part]:
    from fuzz_recordings import KINDS, corrupt, layout, problem

    from pipelines.transport.testing import free_port, tcp

    data = (ROOT / "recordings" / "sample.mcap").read_bytes()
    lay = layout(data)
    rng = np.random.default_rng(seed)
    light = tmp / "light.toml"
    light.write_text(LIGHT_PIPELINE)
    parts = {k: Part(f"recordings: {k}") for k in ("info", "analyze", "analyze (default pipeline)", "replay")}
    made = Counter[str]()
    worker = Worker()
    t_all = time.perf_counter()
    try:
        for i in range(n):
            v = corrupt(data, KINDS[i % len(KINDS)], rng, lay)
            made[v.kind] += 1
            path = tmp / "v.mcap"
            path.write_bytes(v.data)
            jobs = [("info", ["info", str(path), *(["--skip-corrupt"] if i % 2 else [])]),
                    ("analyze", ["analyze", str(path), "--config", str(light), "--no-progress"])]
            rnd = i // len(KINDS)  # a round: one variant of every kind, so a subset by round covers every kind
            if full_every and rnd % full_every == 0:
                jobs.append(("analyze (default pipeline)", ["analyze", str(path), "--no-progress"]))
            if replay_every and rnd % replay_every == 0:
                skip = ["--skip-corrupt"] if (rnd // replay_every) % 2 else []
                jobs.append(("replay", ["replay", str(path), "--rate", "max", "--progress-s", "0",
                                        "--listen", tcp(free_port()), *skip]))
            for key, argv in jobs:
                part = parts[key]
                r = worker.run(argv, timeout_s)
                part.inputs += 1
                part.seconds += r.seconds
                part.slowest_s = max(part.slowest_s, r.seconds)
                why = problem(r, v)
                if why == "hang":
                    part.hangs += 1
                    (tmp.parent / f"hang-{key.split()[0]}-{v.name}.mcap").write_bytes(v.data)
                elif why is not None:
                    part.crashes.append(f"{v.name}: {why}: {r.stderr[-300:]}")
                    (tmp.parent / f"crash-{key.split()[0]}-{v.name}.mcap").write_bytes(v.data)
                else:
                    part.outcomes[f"exit {r.exit_code}"] += 1
            if (i + 1) % 100 == 0:
                print(f"  recordings: {i + 1}/{n} ({time.perf_counter() - t_all:.0f} s)", file=sys.stderr, flush=True)
    finally:
        worker.close()
    print(f"  recordings by kind: {', '.join(f'{k} {c}' for k, c in made.items())}", file=sys.stderr)
    return list(parts.values())


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--configs", type=int, default=10_000)
    p.add_argument("--messages", type=int, default=10_000, help="through shm.io.decode in-process")
    p.add_argument("--live", type=int, default=2_000, help="over real Zenoh")
    p.add_argument("--no-zenoh", action="store_true", help="skip the live messages")
    p.add_argument("--recordings", type=int, default=1_000)
    p.add_argument("--full-every", type=int, default=12,
                   help="analyze every n-th round of files (one of each kind) with the default pipeline (0: never)")
    p.add_argument("--replay-every", type=int, default=4, help="replay every n-th round of files (0: never)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--timeout-s", type=float, default=120.0, help="per command: longer is a hang")
    args = p.parse_args()

    t0 = time.perf_counter()
    parts: list[Part] = []
    with tempfile.TemporaryDirectory(prefix="bench-fuzz-") as d:
        tmp = Path(d) / "work"
        tmp.mkdir()
        # recordings first: the worker is spawned before this process starts any Zenoh session
        parts += fuzz_recordings(args.recordings, args.seed, tmp, full_every=args.full_every,
                                 replay_every=args.replay_every, timeout_s=args.timeout_s)
        parts.append(fuzz_configs(args.configs, args.seed, tmp))
        parts.append(fuzz_messages(args.messages, args.seed))
        if not args.no_zenoh:
            parts.append(fuzz_live(args.live, args.seed, args.timeout_s))
        kept = sorted(Path(d).glob("*.mcap"))
        if kept:
            keep = Path(tempfile.mkdtemp(prefix="bench-fuzz-findings-"))
            for f in kept:
                f.rename(keep / f.name)
            print(f"findings kept in {keep}", file=sys.stderr)
    total = time.perf_counter() - t0

    now = datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
    print(f"# bench_fuzz {now}; {cpu_model()}, {os.cpu_count()} CPU(s), Python {platform.python_version()}, "
          f"load average {os.getloadavg()[0]:.1f}; seed {args.seed}")
    print(f"| {'input':<38} | {'runs':>6} | {'outcomes':<60} | {'crashes':>7} | {'hangs':>5} | "
          f"{'time':>8} | {'slowest':>7} |")
    print(f"|{'-' * 40}|{'-' * 8}|{'-' * 62}|{'-' * 9}|{'-' * 7}|{'-' * 10}|{'-' * 9}|")
    for part in parts:
        outs = ", ".join(f"{k} {v}" for k, v in part.outcomes.most_common())
        print(f"| {part.name:<38} | {part.inputs:>6} | {outs:<60} | {len(part.crashes):>7} | {part.hangs:>5} | "
              f"{part.seconds:>6.1f} s | {part.slowest_s:>5.2f} s |")
    print(f"total {total:.0f} s")
    bad = [(part.name, c) for part in parts for c in part.crashes]
    for name, c in bad[:20]:
        print(f"CRASH {name}: {c}")
    return 1 if bad or any(part.hangs for part in parts) else 0


if __name__ == "__main__":
    sys.exit(main())
