"""Hostile messages over real Zenoh: every payload is either accepted or counted by reason, and no
exception reaches Zenoh's callback thread.

Oracle: the subscriber's own counters: received == published, received == accepted + malformed,
no ``internal`` reason (an exception caught at the callback boundary), and every accepted payload
either decodes within the limits or raises only DecodeError (which the monitor counts).
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from pipelines.testing import synthetic_passes, wire_messages
from pipelines.transport.config import ZenohConfig
from pipelines.transport.publisher import Publisher
from pipelines.transport.session import open_session
from pipelines.transport.subscriber import Subscriber
from pipelines.transport.testing import free_port, tcp
from shm.io import DecodeError, SampleBlock, decode
from shm.io.limits import MAX_T_NS

pytestmark = pytest.mark.integration


def _mutate(rng: np.random.Generator, data: bytes) -> bytes:
    b = bytearray(data)
    how = rng.integers(4)
    if how == 0 and b:
        for _ in range(int(rng.integers(1, 4))):
            b[int(rng.integers(len(b)))] = int(rng.integers(256))
    elif how == 1:
        b = b[: int(rng.integers(len(b) + 1))]
    elif how == 2:
        tokens = [b"1e999", b"5e-324", b"NaN", b"[]", b"[" * 2000, b"9" * 5000, b'"../x"', b"\xff", b"-1"]
        i = int(rng.integers(len(b) + 1))
        b[i:i + int(rng.integers(0, 12))] = tokens[int(rng.integers(len(tokens)))]
    else:
        b = bytearray(rng.integers(0, 256, int(rng.integers(0, 64)), dtype=np.uint8).tobytes())
    return bytes(b)
N_MESSAGES = 2_000  # fuzzed live messages per run: about 3 s
SEED = 11


def test_fuzzed_live_messages_are_accepted_or_counted_never_raised() -> None:
    rng = np.random.default_rng(SEED)
    wire = wire_messages(synthetic_passes([1.0]))
    port = free_port()
    with open_session(ZenohConfig().with_endpoints(listen=(tcp(port),))) as a, \
            open_session(ZenohConfig().with_endpoints(connect=(tcp(port),))) as b:
        sub = Subscriber(a, "shm/**")
        pub = Publisher(b)
        assert pub.wait_for_peers(1, 10)
        sent = []
        for _ in range(N_MESSAGES):
            m = wire[int(rng.integers(len(wire)))]
            data = _mutate(rng, m.data)
            pub.put(m.topic, data)
            sent.append(m.topic)
        deadline = time.monotonic() + 30
        got = []
        while time.monotonic() < deadline:
            got += sub.drain(0.2)
            if sub.stats().received >= N_MESSAGES:
                break
        got += sub.drain(0.5)
        st = sub.stats()
    assert st.received == N_MESSAGES
    assert st.accepted + sum(st.malformed.values()) == st.received
    assert "internal" not in st.reasons, st.reasons
    assert sum(st.reasons.values()) == sum(st.malformed.values())
    for inc in got:  # the subscriber checks sample-block headers; the monitor's decode checks the rest
        try:
            msg = decode(inc.schema.name, inc.data)
        except DecodeError:
            continue
        if isinstance(msg, SampleBlock):
            assert abs(msg.end_ns) <= MAX_T_NS and msg.fs_hz > 0
