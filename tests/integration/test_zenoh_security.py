"""The TLS / mTLS + user-password + access-control example of docs/data.md, run as documented.

Oracle: what the client publishes (a replayed recording plus one truth message that the ACL must
refuse) against what the router-mode recorder writes; a client with a wrong password gets nothing.
"""

from __future__ import annotations

import re
import shutil
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from pipelines.transport.testing import Proc, free_port, shm_command
from shm.io import McapReader, write_bundles
from shm.io.synthetic import sine_passes

pytestmark = [pytest.mark.integration, pytest.mark.timeout(120),
              pytest.mark.skipif(shutil.which("openssl") is None, reason="needs openssl to make certificates")]

DOC = Path(__file__).resolve().parents[2] / "docs" / "data.md"


def _doc_toml(name: str) -> str:
    text = DOC.read_text()
    m = re.search(rf"`{re.escape(name)}`:\s*```toml\n(.*?)```", text, re.S)
    assert m, f"no {name} example in {DOC}"
    return m.group(1)


def _certs(d: Path) -> None:
    d.mkdir()
    run = lambda *a: subprocess.run(a, cwd=d, check=True, capture_output=True, timeout=60)  # noqa: E731
    run("openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", "ca.key", "-out", "ca.pem", "-days",
        "2", "-subj", "/CN=shm-test-ca")
    for who in ("server", "client"):
        (d / f"{who}.ext").write_text("subjectAltName=DNS:localhost,IP:127.0.0.1\nbasicConstraints=CA:FALSE\n"
                                      "keyUsage=digitalSignature,keyEncipherment\n"
                                      "extendedKeyUsage=serverAuth,clientAuth\n")
        run("openssl", "req", "-newkey", "rsa:2048", "-nodes", "-keyout", f"{who}.key", "-out", f"{who}.csr",
            "-subj", "/CN=localhost")
        run("openssl", "x509", "-req", "-in", f"{who}.csr", "-CA", "ca.pem", "-CAkey", "ca.key", "-CAcreateserial",
            "-out", f"{who}.pem", "-days", "2", "-extfile", f"{who}.ext")
    (d / "users.txt").write_text("feed:change-me\n")


TRUTH_PUBLISHER = textwrap.dedent("""
    import sys, time
    from pipelines.transport import Publisher, load_zenoh_config, open_session
    with open_session(load_zenoh_config(sys.argv[1])) as node:
        pub = Publisher(node)
        pub.wait_for_subscribers(["shm/demo/truth/leak"], 10)
        pub.put("shm/demo/truth/leak", b'{"run_id":"x","seed":1,"scenario":{}}')
        time.sleep(0.5)
""")


def test_documented_tls_mtls_password_and_acl_example(tmp_path: Path) -> None:
    _certs(tmp_path / "certs")
    port = free_port()
    for name in ("router.toml", "client.toml"):
        (tmp_path / name).write_text(_doc_toml(name).replace("localhost:7447", f"localhost:{port}"))
    wrong = _doc_toml("client.toml").replace("localhost:7447", f"localhost:{port}")
    wrong = wrong.replace('password = "change-me"', 'password = "guess"')
    wrong = wrong.replace("[zenoh]\n", "[zenoh]\nconnect_timeout_s = 2.0\n", 1)
    (tmp_path / "wrong.toml").write_text(wrong)
    src = tmp_path / "in.mcap"
    write_bundles(src, sine_passes(1, duration_s=1.0), site="demo", block_s=0.1)
    out = tmp_path / "site.mcap"
    (tmp_path / "truth.py").write_text(TRUTH_PUBLISHER)
    with Proc([*shm_command(), "record", "--out", str(out), "--zenoh-config", "router.toml"], tmp_path,
              "record", cwd=tmp_path) as rec:  # the example's certificate paths are relative to the folder
        rec.wait_for("ready")
        with Proc([*shm_command(), "replay", str(src), "--rate", "max", "--zenoh-config", "client.toml",
                   "--wait-subscribers-s", "10"], tmp_path, "replay", cwd=tmp_path) as rep:
            assert rep.wait(60) == 0, rep.stderr
        with Proc([sys.executable, "truth.py", "client.toml"], tmp_path, "truth", cwd=tmp_path) as t:
            assert t.wait(60) == 0, t.stderr
        with Proc([sys.executable, "-m", "pipelines.transport.probe", "--zenoh-config", "wrong.toml",
                   "--duration-s", "1"], tmp_path, "wrong", cwd=tmp_path) as w:
            assert w.wait(60) != 0  # refused: wrong password
        rec.signal(signal.SIGINT)
        assert rec.wait(20) == 0, rec.stderr
    stored = {m.topic for m in McapReader(src).messages()}
    got = [m.topic for m in McapReader(out).messages()]
    assert set(got) == stored - {t for t in stored if "/truth/" in t}  # the replayed truth was refused too
    assert len(got) == sum(1 for m in McapReader(src).messages() if "/truth/" not in m.topic)
    assert "shm/demo/truth/leak" not in got


# -- the secure deployment profile (configs/zenoh/secure/) ---------------------------------------------------
PROFILE = Path(__file__).resolve().parents[2] / "configs" / "zenoh" / "secure"

ROLE = textwrap.dedent("""
    # one process of a role: `monitor` answers acknowledgements and publishes one alarm and one result,
    # anyone else publishes a fake alarm and result; every role then tries to acknowledge
    import sys, time
    from pipelines.transport import Publisher, load_zenoh_config, open_session
    from pipelines.stages.alarm import to_alarm_message
    from shm.alarms.events import AlarmEvent
    from shm.io import Result, encode

    role, site = sys.argv[2], "demo"
    alarm = to_alarm_message(AlarmEvent("B1", "cwt_damage", "cwt", "damage_index", "raised", "alarm", "ok", 9.0,
                                        1.0, f"{role}-pass", 1_000_000_000, 1))
    result = Result(bridge_id="B1", method="cwt", pass_id=f"{role}-pass", t_ns=1_000_000_000,
                    indices={"damage_index": 9.0})
    with open_session(load_zenoh_config(sys.argv[1])) as node:
        if role == "monitor":
            def on_ack(query):
                print("ack", query.key_expr, file=sys.stderr, flush=True)
                query.reply(str(query.key_expr), b"queued")
            node.own(node.session.declare_queryable(f"shm/{site}/ack/**", on_ack))
        pub = Publisher(node)
        for topic, msg in ((f"shm/{site}/alarms/B1", alarm), (f"shm/{site}/results/B1/cwt", result)):
            schema, data = encode(msg)
            pub.put(topic, data, encoding=schema.zenoh_encoding)
        print("published", file=sys.stderr, flush=True)
        if role == "monitor":
            time.sleep(float(sys.argv[3]))
        else:
            time.sleep(0.5)
""")


def test_secure_profile_only_the_monitor_alarms_and_only_operators_acknowledge(tmp_path: Path) -> None:
    # Oracle: the roles of the profile. The recorder (the router) writes the monitor's alarm and result and
    # no other role's, although every payload is valid (the ACL, not the codec, refuses them); the monitor
    # hears the operator's acknowledgement and no one else's.
    _certs(tmp_path / "certs")
    (tmp_path / "certs" / "users.txt").write_text("".join(f"{r}:change-me-{r}\n" for r in ("feed", "monitor",
                                                                                        "operator")))
    port = free_port()
    for name in ("router", "feed", "monitor", "operator"):
        (tmp_path / f"{name}.toml").write_text((PROFILE / f"{name}.toml").read_text().replace(
            "localhost:7447", f"localhost:{port}"))
    (tmp_path / "role.py").write_text(ROLE)
    src = tmp_path / "in.mcap"
    write_bundles(src, sine_passes(1, duration_s=1.0), site="demo", block_s=0.1)
    out = tmp_path / "site.mcap"
    with Proc([*shm_command(), "record", "--out", str(out), "--zenoh-config", "router.toml"], tmp_path,
              "record", cwd=tmp_path) as rec:
        rec.wait_for("ready")
        with Proc([sys.executable, "role.py", "monitor.toml", "monitor", "30"], tmp_path, "monitor",
                  cwd=tmp_path) as mon:
            mon.wait_for("published")
            with Proc([*shm_command(), "replay", str(src), "--rate", "max", "--zenoh-config", "feed.toml",
                       "--wait-subscribers-s", "10"], tmp_path, "replay", cwd=tmp_path) as rep:
                assert rep.wait(60) == 0, rep.stderr  # the feed still publishes its data
            for role in ("feed", "operator"):
                with Proc([sys.executable, "role.py", f"{role}.toml", role], tmp_path, f"fake-{role}",
                          cwd=tmp_path) as fake:
                    assert fake.wait(60) == 0, fake.stderr
            acks = {}
            for role in ("feed", "monitor", "operator"):
                with Proc([*shm_command(), "monitor", "--acknowledge", "B1/cwt_damage", "--zenoh-config",
                           f"{role}.toml", "--site", "demo"],
                          tmp_path, f"ack-{role}", cwd=tmp_path) as ack:
                    acks[role] = (ack.wait(60), ack.stderr)
            mon.signal(signal.SIGINT)
            mon.wait(20)
            heard = mon.stderr
        rec.signal(signal.SIGINT)
        assert rec.wait(20) == 0, rec.stderr
    assert acks["operator"][0] == 0, acks["operator"][1]
    for role in ("feed", "monitor"):  # refused by the router: the query never reaches the monitor
        assert acks[role][0] == 2 and "no monitor" in acks[role][1], acks[role]
    assert heard.count("ack shm/demo/ack/B1/cwt_damage") == 1
    got = list(McapReader(out).messages())
    alarm_or_result = [m for m in got if "/alarms/" in m.topic or "/results/" in m.topic]
    assert len(alarm_or_result) == 2  # the monitor's alarm and result only
    from shm.io import decode

    assert {decode(m.channel.schema_name, m.data).pass_id for m in alarm_or_result} == {"monitor-pass"}
    data = [m for m in got if "/bridge/" in m.topic]
    assert len(data) == sum(1 for m in McapReader(src).messages() if "/bridge/" in m.topic)
