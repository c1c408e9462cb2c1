"""Topic names (Zenoh key expressions = MCAP topics) and the message type each carries.

::

    shm/<site>/bridge/<bridge_id>/<sensor>      SampleBlock (bridge-mounted sensors)
    shm/<site>/train/<train_id>/<sensor>        SampleBlock (train-mounted sensors)
    shm/<site>/train/<train_id>/odometry        Odometry
    shm/<site>/events/<bridge_id>               AxleEvent
    shm/<site>/results/<bridge_id>/<method>     Result
    shm/<site>/alarms/<bridge_id>               Alarm
    shm/<site>/truth/<run_id>                   Truth
    shm/<site>/info/bridge/<bridge_id>          BridgeInfo
    shm/<site>/info/train/<train_id>            TrainInfo

Liveliness tokens of running components live under ``shm/<site>/live/<component>/<id>`` (they
never carry data). ``odometry`` is therefore not a valid train sensor name.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

from shm.io.schemas import (
    ALARM,
    AXLE_EVENT,
    BRIDGE_INFO,
    ODOMETRY,
    RESULT,
    SAMPLE_BLOCK,
    TRAIN_INFO,
    TRUTH,
    MessageSchema,
)

__all__ = [
    "TopicInfo",
    "TopicKind",
    "alarm_topic",
    "bridge_info_topic",
    "bridge_sensor_topic",
    "events_topic",
    "key_matches",
    "liveliness_key",
    "odometry_topic",
    "parse_topic",
    "result_topic",
    "topic_safe",
    "train_info_topic",
    "train_sensor_topic",
    "truth_topic",
]

TopicKind = Literal["bridge_sensor", "train_sensor", "odometry", "events", "results", "alarms", "truth",
                    "bridge_info", "train_info"]

_SCHEMA_OF: dict[str, MessageSchema] = {
    "bridge_sensor": SAMPLE_BLOCK, "train_sensor": SAMPLE_BLOCK, "odometry": ODOMETRY, "events": AXLE_EVENT,
    "results": RESULT, "alarms": ALARM, "truth": TRUTH, "bridge_info": BRIDGE_INFO, "train_info": TRAIN_INFO,
}
_CHUNK = re.compile(r"^[^/*$#?]+$")


def _chunk(name: str, what: str) -> str:
    if not _CHUNK.match(name):
        raise ValueError(f"{what}={name!r} must be a non-empty name without '/', '*', '$', '#' or '?'")
    return name


def bridge_sensor_topic(site: str, bridge_id: str, sensor: str) -> str:
    """``shm/<site>/bridge/<bridge_id>/<sensor>``."""
    return f"shm/{_chunk(site, 'site')}/bridge/{_chunk(bridge_id, 'bridge_id')}/{_chunk(sensor, 'sensor')}"


def train_sensor_topic(site: str, train_id: str, sensor: str) -> str:
    """``shm/<site>/train/<train_id>/<sensor>``; a sensor may not be called ``odometry``."""
    if sensor == "odometry":
        raise ValueError("sensor name 'odometry' is reserved for the train's odometry topic")
    return f"shm/{_chunk(site, 'site')}/train/{_chunk(train_id, 'train_id')}/{_chunk(sensor, 'sensor')}"


def odometry_topic(site: str, train_id: str) -> str:
    """``shm/<site>/train/<train_id>/odometry``."""
    return f"shm/{_chunk(site, 'site')}/train/{_chunk(train_id, 'train_id')}/odometry"


def events_topic(site: str, bridge_id: str) -> str:
    """``shm/<site>/events/<bridge_id>``."""
    return f"shm/{_chunk(site, 'site')}/events/{_chunk(bridge_id, 'bridge_id')}"


def result_topic(site: str, bridge_id: str, method: str) -> str:
    """``shm/<site>/results/<bridge_id>/<method>``."""
    return f"shm/{_chunk(site, 'site')}/results/{_chunk(bridge_id, 'bridge_id')}/{_chunk(method, 'method')}"


def alarm_topic(site: str, bridge_id: str) -> str:
    """``shm/<site>/alarms/<bridge_id>``."""
    return f"shm/{_chunk(site, 'site')}/alarms/{_chunk(bridge_id, 'bridge_id')}"


def topic_safe(name: str) -> str:
    """``name`` with every character outside ``[A-Za-z0-9_.-]`` replaced by ``_`` (for free-text ids)."""
    out = re.sub(r"[^A-Za-z0-9_.-]", "_", name)
    return out or "_"


def truth_topic(site: str, run_id: str) -> str:
    """``shm/<site>/truth/<run_id>``; a free-text run id is made topic-safe (:func:`topic_safe`)."""
    return f"shm/{_chunk(site, 'site')}/truth/{topic_safe(run_id)}"


def bridge_info_topic(site: str, bridge_id: str) -> str:
    """``shm/<site>/info/bridge/<bridge_id>``."""
    return f"shm/{_chunk(site, 'site')}/info/bridge/{_chunk(bridge_id, 'bridge_id')}"


def train_info_topic(site: str, train_id: str) -> str:
    """``shm/<site>/info/train/<train_id>``."""
    return f"shm/{_chunk(site, 'site')}/info/train/{_chunk(train_id, 'train_id')}"


def liveliness_key(site: str, component: str, ident: str) -> str:
    """``shm/<site>/live/<component>/<id>``: a running component's liveliness token."""
    return f"shm/{_chunk(site, 'site')}/live/{_chunk(component, 'component')}/{_chunk(ident, 'id')}"


@dataclass(frozen=True)
class TopicInfo:
    """A parsed topic.

    Parameters
    ----------
    kind
        What the topic carries.
    site
        Site name.
    owner
        Bridge id, train id or run id the topic belongs to.
    name
        Sensor name (sensor topics), method (results), else ``""``.
    """

    topic: str
    kind: TopicKind
    site: str
    owner: str
    name: str = ""

    @property
    def schema(self) -> MessageSchema:
        """The schema of the messages on this topic."""
        return _SCHEMA_OF[self.kind]


def parse_topic(topic: str) -> TopicInfo | None:
    """Parse a topic of the table above; ``None`` for anything else."""
    p = topic.split("/")
    if len(p) < 4 or p[0] != "shm" or not all(p):
        return None
    site, kind = p[1], p[2]
    if kind == "bridge" and len(p) == 5:
        return TopicInfo(topic, "bridge_sensor", site, p[3], p[4])
    if kind == "train" and len(p) == 5:
        if p[4] == "odometry":
            return TopicInfo(topic, "odometry", site, p[3])
        return TopicInfo(topic, "train_sensor", site, p[3], p[4])
    if kind == "events" and len(p) == 4:
        return TopicInfo(topic, "events", site, p[3])
    if kind == "results" and len(p) == 5:
        return TopicInfo(topic, "results", site, p[3], p[4])
    if kind == "alarms" and len(p) == 4:
        return TopicInfo(topic, "alarms", site, p[3])
    if kind == "truth" and len(p) == 4:
        return TopicInfo(topic, "truth", site, p[3])
    if kind == "info" and len(p) == 5 and p[3] in ("bridge", "train"):
        return TopicInfo(topic, "bridge_info" if p[3] == "bridge" else "train_info", site, p[4])
    return None


def key_matches(pattern: str, topic: str) -> bool:
    """Whether ``topic`` matches a Zenoh-style key expression (``*`` = one chunk, ``**`` = any chunks).

    A pattern without ``/`` matches the last element of the topic (a sensor name), with ``*`` as
    a wildcard within it.
    """
    if "/" not in pattern and pattern != "**":
        return _glob_chunk(pattern, topic.rsplit("/", 1)[-1])
    return _match(pattern.split("/"), topic.split("/"))


def _glob_chunk(pat: str, s: str) -> bool:
    if pat == "*":
        return True
    rx = "^" + ".*".join(re.escape(part) for part in pat.split("*")) + "$"
    return re.match(rx, s) is not None


def _match(pat: Sequence[str], parts: Sequence[str]) -> bool:
    if not pat:
        return not parts
    if pat[0] == "**":
        return any(_match(pat[1:], parts[i:]) for i in range(len(parts) + 1))
    return bool(parts) and _glob_chunk(pat[0], parts[0]) and _match(pat[1:], parts[1:])
