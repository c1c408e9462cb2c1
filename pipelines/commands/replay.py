"""``shm replay FILE.mcap [--rate 1.0|max] [--loop] [--topics ...]``: publish a recording over Zenoh.

Messages are published in file order at their original relative log times (× ``--rate``), with a
sleep-then-spin scheduler (:class:`shm.io.pacing.Pacer`); ``--rate max`` sends as fast as possible.
Payload bytes are those stored in the file. Asset metadata is also served through a queryable.
Progress (messages, % of the file's time span) is printed every ``--progress-s``; at the end, the
messages sent and the lateness of the releases (p50/p99/max), and a warning for a truncated file (the
messages of its readable prefix are sent) or skipped corrupt data (``--skip-corrupt``). A replay that
no subscriber received (nothing listening, or a wrong endpoint) ends with a warning and exit code 1;
``--topics`` matching nothing is a usage error (exit 2).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from shm.cli import CommandError, Subparsers

__all__ = ["register"]


def register(sub: Subparsers) -> None:
    from pipelines.transport.cli import add_zenoh_args

    p = sub.add_parser("replay", help="publish an MCAP recording over Zenoh with its original timing",
                       description="Publish an MCAP recording over Zenoh with its original relative timing.")
    p.add_argument("file", help="MCAP recording")
    p.add_argument("--rate", default="1.0", help="real-time factor, or 'max' (default 1.0)")
    p.add_argument("--loop", action="store_true", help="start again at the end (until interrupted)")
    p.add_argument("--topics", nargs="+", metavar="TOPIC",
                   help="only these sensors / topics / key expressions (asset metadata is always sent)")
    p.add_argument("--skip-corrupt", action="store_true", help="skip corrupt chunks instead of stopping")
    p.add_argument("--site", default="demo", help="site name of the liveliness token")
    p.add_argument("--wait-subscribers-s", type=float, default=0.0,
                   help="wait up to this long for a subscriber before publishing (default 0)")
    p.add_argument("--wait-peers", type=int, default=0,
                   help="before publishing, wait (up to --wait-subscribers-s) until linked to this many peers")
    p.add_argument("--flush-timeout-s", type=float, default=30.0,
                   help="at the end, wait up to this long until every monitor or recorder has received all "
                        "messages (default 30)")
    p.add_argument("--stats-json", help="write replay statistics (lateness) to this JSON file")
    p.add_argument("--progress-s", type=float, default=5.0, help="print progress this often, s (default 5; 0: never)")
    add_zenoh_args(p)
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from pipelines.transport.cli import stop_on_signals, zenoh_config_from_args
    from pipelines.transport.publisher import Publisher
    from pipelines.transport.queryable import InfoServer
    from pipelines.transport.session import open_session
    from shm.io.errors import CorruptFileError
    from shm.io.mcap_read import McapReader
    from shm.io.pacing import Pacer, parse_rate
    from shm.io.schemas import SCHEMAS
    from shm.io.topics import parse_topic

    path = Path(args.file)
    if path.is_dir():
        raise CommandError(f"{path}: is a folder, not an MCAP file")
    if not path.is_file():
        raise CommandError(f"{path}: no such file")
    if args.progress_s < 0:
        raise CommandError(f"--progress-s={args.progress_s} must be >= 0")
    if not args.flush_timeout_s >= 0:
        raise CommandError(f"--flush-timeout-s={args.flush_timeout_s} must be >= 0")
    try:
        rate = parse_rate(args.rate)
    except ValueError as exc:
        raise CommandError(f"--rate: {exc}") from None
    cfg = zenoh_config_from_args(args)
    stop = stop_on_signals()
    pacer = Pacer(rate, sleep=stop.wait)  # SIGINT / SIGTERM end a long pause at once
    sent = loops = 0
    with open_session(cfg) as node:
        node.declare_token(args.site, "replay")
        pub = Publisher(node)
        info = InfoServer(node)
        wanted: dict[int, bool] = {}
        encodings: dict[int, str | None] = {}
        is_info: dict[int, bool] = {}
        try:
            every = _topics(path, args.skip_corrupt)
        except CorruptFileError as exc:
            raise CommandError(str(exc)) from None
        topics = sorted(t for t in every if _selected(t, args.topics))
        if args.topics and not any(not _is_info(t) for t in topics):
            from shm.io.topics import parse_topic

            kinds = {t: parse_topic(t) for t in every}
            names = sorted({k.name for k in kinds.values() if k is not None and k.kind.endswith("_sensor")})
            raise CommandError(f"--topics {' '.join(args.topics)}: matches no topic of {path}; its sensors: "
                               f"{', '.join(names[:20]) or '(none)'}{' ...' if len(names) > 20 else ''}")
        declared: list[Any] = []
        for topic in topics:  # declare every publisher up front: a new publisher may miss its first messages
            declared.append(pub.declare(topic))
        if args.wait_subscribers_s > 0:
            if args.wait_peers:
                pub.wait_for_peers(args.wait_peers, args.wait_subscribers_s)
            pub.wait_for_subscribers(topics, args.wait_subscribers_s)
        t0_log, t1_log = _time_span(path)
        reached = False
        reader: McapReader | None = None
        t_wall0 = t_progress = t_check = time.monotonic()
        try:
            while not stop.is_set():
                reader = McapReader(path, skip_corrupt=args.skip_corrupt)
                pacer.restart()
                for m in reader.messages():
                    if stop.is_set():
                        break
                    now = time.monotonic()
                    if not reached and now - t_check > 0.2:
                        reached = any(p.matching_status.matching for p in declared)
                        t_check = now
                    if args.progress_s and now - t_progress >= args.progress_s:
                        t_progress = now
                        frac = (m.log_time_ns - t0_log) / (t1_log - t0_log) if t1_log > t0_log else 1.0
                        print(f"shm replay: {sent} message(s) sent, {100 * frac:.0f} % of the file"
                              f"{f' (loop {loops + 1})' if args.loop else ''}, {now - t_wall0:.1f} s",
                              file=sys.stderr, flush=True)
                    cid = m.channel.id
                    w = wanted.get(cid)
                    if w is None:
                        w = wanted[cid] = _selected(m.topic, args.topics)
                        schema = SCHEMAS.get(m.channel.schema_name)
                        encodings[cid] = schema.zenoh_encoding if schema else None
                        kind = parse_topic(m.topic)
                        is_info[cid] = kind is not None and kind.kind in ("bridge_info", "train_info")
                        if w:
                            declared.append(pub.declare(m.topic))  # before the deadline, not delaying the message
                    if not w:
                        continue
                    data = bytes(m.data)
                    if is_info[cid]:
                        info.update(m.topic, data, encodings[cid])
                    if pacer.wait(m.log_time_ns) < 0:
                        break
                    pub.put(m.topic, data, encoding=encodings[cid])
                    sent += 1
                loops += 1
                if not args.loop:
                    break
        except CorruptFileError as exc:
            raise CommandError(str(exc)) from None
        if reader is not None:
            _warn_damage(path, reader.report)
        reached = reached or any(p.matching_status.matching for p in declared)
        if reached and sent and not stop.is_set():
            pub.flush(args.flush_timeout_s)  # the session's close would drop what a slow subscriber has not read
        linked = len(node.session.info.peers_zid()) + len(node.session.info.routers_zid())
        late = pacer.lateness()
        stats = {"file": str(path), "messages": sent, "loops": loops, "rate": args.rate, "reached_subscriber": reached,
                 "lateness_p50_s": late.p50_s, "lateness_p99_s": late.p99_s, "lateness_max_s": late.max_s}
        if args.stats_json:
            Path(args.stats_json).write_text(json.dumps(stats, indent=2))
        print(f"shm replay: {sent} message(s) of {path.name} sent in {time.monotonic() - t_wall0:.1f} s"
              f"{f' ({loops} loop(s))' if args.loop else ''}; lateness p50 {late.p50_s * 1e3:.3f} ms, "
              f"p99 {late.p99_s * 1e3:.3f} ms, max {late.max_s * 1e3:.3f} ms", file=sys.stderr, flush=True)
    if not reached and sent:
        where = f"connect {', '.join(args.connect)}" if args.connect else \
            (f"listen {', '.join(args.listen)}" if args.listen else "peer discovery")
        why = "no Zenoh peer was reachable" if not linked else f"{linked} peer(s) linked, none subscribed"
        print(f"shm replay: warning: no subscriber received any of the {sent} message(s): {why} ({where})",
              file=sys.stderr, flush=True)
        return 0 if stop.is_set() else 1  # stopped by the user: they saw it; otherwise a failed delivery
    return 0


def _warn_damage(path: Path, report: Any) -> None:
    """A warning per problem the reader met (truncation, skipped corrupt data): a partial replay is not silent."""
    if report.truncated_at is None and not report.corrupt and not report.orphans:
        return
    from pipelines.runners.batch import describe_issues

    for issue in describe_issues(report):
        print(f"shm replay: warning: {path.name}: {issue}", file=sys.stderr, flush=True)


def _is_info(topic: str) -> bool:
    from shm.io.topics import parse_topic

    t = parse_topic(topic)
    return t is not None and t.kind in ("bridge_info", "train_info")


def _time_span(path: Path) -> tuple[int, int]:
    """First and last log time of a recording (from its summary; ``(0, 0)`` when it has none), ns."""
    try:
        from mcap.reader import make_reader

        with open(path, "rb") as f:
            summary = make_reader(f).get_summary()
        st = summary.statistics if summary is not None else None
        if st is not None:
            return int(st.message_start_time), int(st.message_end_time)
    except Exception:  # noqa: BLE001 - damaged summary: progress is then reported without a fraction
        pass
    return 0, 0


def _selected(topic: str, patterns: list[str] | None) -> bool:
    from shm.io.topics import key_matches, parse_topic

    t = parse_topic(topic)
    if patterns is None or (t is not None and t.kind in ("bridge_info", "train_info")):
        return True
    return any(key_matches(p, topic) for p in patterns)


def _topics(path: Path, skip_corrupt: bool) -> set[str]:
    """Topics of a recording: from its summary, or by reading it when the summary is missing."""
    from pipelines.archive import recording_topics

    return recording_topics(path, skip_corrupt=skip_corrupt)
