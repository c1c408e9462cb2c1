"""docs/data.md ("Message limits and drop reasons") lists every message limit and every drop reason.

Oracle: the code. The limits are the ``MIN_``/``MAX_`` constants of :mod:`shm.io.limits`; the reasons are
the labels passed to :class:`~shm.io.errors.InvalidMessage` and to the segmentation's and runners'
drop counters, read from their sources.
"""

from __future__ import annotations

import re
from pathlib import Path

from shm.io import limits

SOURCES = ("shm/io/limits.py", "shm/io/jsonwire.py", "shm/io/protowire.py", "pipelines/stages/segmentation.py",
           "pipelines/runners/batch.py", "pipelines/runners/live.py")


def _section(repo_root: Path) -> str:
    text = (repo_root / "docs" / "data.md").read_text()
    return text.split("## Message limits and drop reasons", 1)[1].split("\n## ", 1)[0]


def test_every_limit_is_documented(repo_root: Path) -> None:
    doc = _section(repo_root)
    for name in (n for n in limits.__all__ if n.startswith(("MAX_", "MIN_"))):
        assert f"`{name}`" in doc, name


def test_every_drop_reason_is_documented(repo_root: Path) -> None:
    doc = _section(repo_root)
    reasons = {"malformed", "out_of_range"}  # DecodeError's and InvalidMessage's defaults
    for rel in SOURCES:
        p = repo_root / rel
        if not p.exists():
            continue
        src = p.read_text()
        for m in re.finditer(r"InvalidMessage\(", src):  # the label: a bare "snake_case" string closing the call
            label = re.search(r'"([a-z_]+)"\)', "\n".join(src[m.end():].split("\n")[:2]))
            if label:
                reasons.add(label.group(1))
        reasons |= set(re.findall(r'_drop\(st, "([a-z_]+)"\)', src))
        reasons |= set(re.findall(r'dropped\["([a-z_]+)"\]', src))
        reasons |= set(re.findall(r'"(unknown_topic|queue_overflow)":', src))
    reasons.discard("")
    missing = sorted(r for r in reasons if f"`{r}`" not in doc)
    assert not missing, f"docs/data.md lacks the reasons {missing}"
    assert {"non_finite", "empty", "too_large", "too_deep", "wrong_type", "sequence_outlier", "sequence_reset"} <= \
        reasons
