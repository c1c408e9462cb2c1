"""Run the ``console`` blocks of a Markdown guide in order and rewrite their sample outputs in place.

Usage::

    .venv/bin/python docs/tools/console_blocks.py docs/usage.md --copy plots:docs/images/usage  # rewrite
    .venv/bin/python docs/tools/console_blocks.py docs/usage.md --check    # run, compare, exit 1 on a difference

A ``console`` block holds commands, each on a line starting with ``$ `` (continued on the next line
after a trailing ``\\``), and below each command the output it prints (stdout and stderr together, as
a terminal shows them). Conventions, so that the guide stays runnable as written:

- a command ending in ``&`` runs in the background; its output (collected when it ends) is shown
  below its own line; ``wait`` waits for it;
- a comment starts with two spaces and ``#``; ``(exit N)`` in it states the expected exit code
  (default 0): any other exit code stops the run;
- the commands run from a fresh folder that holds only a link to the repository's ``configs/``
  (a fresh checkout as far as the commands can tell), with this interpreter's ``bin/`` first on the
  ``PATH`` (an activated ``.venv``);
- the fixed Zenoh and metrics ports the guide names are replaced by free ones for the run and mapped
  back in the outputs; the run folder is shown as ``~/railshm``; progress-bar redraws are dropped.

:func:`stable` reduces an output to the parts that do not change from run to run (counts, names,
states; not timings, sizes or computed values), which ``tests/integration/test_docs_usage.py``
compares with the committed outputs.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Command", "Run", "commands", "main", "rewrite", "run", "stable"]

ROOT = Path(__file__).resolve().parents[2]
SHOWN_FOLDER = "~/railshm"
PORTS = ("7447", "9464")
"""Ports the guide names (the Zenoh default and the conventional metrics port)."""

_FENCE = re.compile(r"^```(\S*)\s*$")
_EXIT = re.compile(r"\(exit (\d+)\)")


@dataclass(frozen=True)
class Command:
    """One ``$`` command of a console block.

    Parameters
    ----------
    text
        The command as written (continuation lines joined with newlines), without the ``$``.
    first, last
        Line numbers (0-based) of its first line and of the last line of its committed output.
    output
        The committed sample output.
    exit_code
        The exit code the guide states (``(exit N)`` in the comment), else 0.
    background
        It ends in ``&``.
    """

    text: str
    first: int
    last: int
    output: tuple[str, ...]
    exit_code: int = 0
    background: bool = False

    @property
    def code(self) -> str:
        """The command without its comment and without the trailing ``&``."""
        lines = self.text.split("\n")
        last = lines[-1].split("  #", 1)[0].rstrip()
        if self.background:
            last = last[:-1].rstrip()
        return "\n".join([*lines[:-1], last])


def commands(text: str) -> list[Command]:
    """The commands of every ``console`` block of ``text``, in order."""
    lines = text.split("\n")
    out: list[Command] = []
    i = 0
    while i < len(lines):
        m = _FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        lang = m.group(1)
        j = i + 1
        while not lines[j].startswith("```"):
            j += 1
        if lang == "console":
            out += _parse_block(lines, i + 1, j)
        i = j + 1
    return out


def _parse_block(lines: list[str], start: int, end: int) -> list[Command]:
    cmds: list[Command] = []
    k = start
    while k < end:
        if not lines[k].startswith("$ "):
            raise ValueError(f"line {k + 1}: a console block starts with a '$ ' command, got {lines[k]!r}")
        first = k
        parts = [lines[k][2:]]
        while parts[-1].endswith("\\") and k + 1 < end:
            k += 1
            parts.append(lines[k])
        k += 1
        body_start = k
        while k < end and not lines[k].startswith("$ "):
            k += 1
        text = "\n".join(parts)
        last_line = parts[-1].split("  #", 1)
        m = _EXIT.search(last_line[1]) if len(last_line) > 1 else None
        cmds.append(Command(text, first, k - 1, tuple(lines[body_start:k]), int(m.group(1)) if m else 0,
                            last_line[0].rstrip().endswith("&")))
    return cmds


@dataclass(frozen=True)
class Run:
    """Outputs (as they would be shown), exit codes and wall times (s) of one run, per command."""

    outputs: tuple[tuple[str, ...], ...]
    exit_codes: tuple[int, ...]
    seconds: tuple[float, ...]
    folder: Path


def _free_port() -> str:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return str(s.getsockname()[1])


def _shown(raw: str, folder: Path, ports: dict[str, str]) -> tuple[str, ...]:
    text = raw.replace(str(folder.resolve()), SHOWN_FOLDER).replace(str(folder), SHOWN_FOLDER)
    for doc_port, port in ports.items():
        text = text.replace(port, doc_port)
    lines = text.split("\n")
    while lines and not lines[-1].strip():
        lines.pop()
    return tuple(ln.rstrip() for ln in lines if "\r" not in ln)  # progress-bar redraws end in \r


def run(cmds: list[Command], folder: Path, *, timeout_s: float = 600.0) -> Run:
    """Run ``cmds`` in order in ``folder`` (made fresh, with a ``configs`` link); raises on a wrong exit code."""
    folder.mkdir(parents=True, exist_ok=True)
    if not (folder / "configs").exists():
        (folder / "configs").symlink_to(ROOT / "configs")
    logs = Path(tempfile.mkdtemp(prefix="console-", dir=folder.parent))
    ports = {p: _free_port() for p in PORTS}
    script = ["cd " + _q(folder)]
    for i, c in enumerate(cmds):
        code = c.code
        for doc_port, port in ports.items():
            code = code.replace(doc_port, port)
        out, rc = _q(logs / f"{i}.out"), _q(logs / f"{i}.rc")
        if code.strip() == "wait":
            script.append(f"wait; echo 0 > {rc}")
            continue
        group = f"{{\n{code}\necho $? > {rc}\n}} > {out} 2>&1"
        t0, t1 = _q(logs / f"{i}.t0"), _q(logs / f"{i}.t1")
        group = f"date +%s.%N > {t0}\n{{\n{group}\ndate +%s.%N > {t1}\n}}"
        if c.background:
            script.append(group + " &")
        else:
            script += [group, f'[ "$(cat {rc})" = {c.exit_code} ] || {{ echo "command {i + 1} exited $(cat {rc})"'
                              f' >&2; cat {out} >&2; exit 100; }}']
    script.append("wait")
    env = {"PATH": f"{Path(sys.executable).parent}:/usr/bin:/bin", "HOME": str(folder), "MPLBACKEND": "Agg",
           "PYTHONUNBUFFERED": "1", "LANG": "C.UTF-8"}
    if os.environ.get("PYTHONPATH"):  # a checkout other than the installed one (e.g. a git worktree)
        env["PYTHONPATH"] = os.environ["PYTHONPATH"]
    res = subprocess.run(["bash", "-c", "\n".join(script)], capture_output=True, text=True, timeout=timeout_s,
                         env=env)
    try:
        if res.returncode != 0:
            raise RuntimeError(f"the guide's commands failed ({res.returncode}):\n{res.stderr[-6000:]}")
        outputs, codes, seconds = [], [], []
        for i, c in enumerate(cmds):
            rc_file = logs / f"{i}.rc"
            rc = int(rc_file.read_text()) if rc_file.exists() else -1
            if rc != c.exit_code:
                out = (logs / f"{i}.out").read_text(errors="replace") if (logs / f"{i}.out").exists() else ""
                raise RuntimeError(f"command {i + 1} ({c.text!r}) exited {rc}, expected {c.exit_code}:\n{out}")
            # bytes, not read_text: universal newlines would turn a progress bar's \r into line ends
            raw = (logs / f"{i}.out").read_bytes().decode(errors="replace") if (logs / f"{i}.out").exists() else ""
            outputs.append(_shown(raw, folder, ports))
            codes.append(rc)
            t0, t1 = logs / f"{i}.t0", logs / f"{i}.t1"
            seconds.append(float(t1.read_text()) - float(t0.read_text()) if t0.exists() and t1.exists() else 0.0)
        return Run(tuple(outputs), tuple(codes), tuple(seconds), folder)
    finally:
        shutil.rmtree(logs, ignore_errors=True)


def _q(p: Path | str) -> str:
    return "'" + str(p).replace("'", "'\\''") + "'"


def rewrite(text: str, cmds: list[Command], outputs: tuple[tuple[str, ...], ...]) -> str:
    """``text`` with each command's committed output replaced by ``outputs``."""
    lines = text.split("\n")
    for c, new in sorted(zip(cmds, outputs, strict=True), key=lambda p: -p[0].first):
        n_cmd = c.text.count("\n") + 1
        lines[c.first + n_cmd:c.last + 1] = list(new)
    return "\n".join(lines)


# what changes from run to run: timings, rates, sizes, computed values, times of day and process ids
_VOLATILE = [
    (re.compile(r"-resumed-\d{8}T\d{6}-\d+"), "-resumed-<time>-<pid>"),
    (re.compile(r"(127\.0\.0\.1|localhost|\]|\s):\d{2,5}\b"), "\\1:<port>"),
    (re.compile(r"\b\d+(\.\d+)?\s?(s|ms|µs|MB|kB|B|%|x|msg/s|pass/s|Hz/s)(?![\w/])"), "<n> \\2"),
    (re.compile(r"[-+]?\d+\.\d+(e[-+]?\d+)?|[-+]?\d+e[-+]?\d+"), "<x>"),
    (re.compile(r"(= |score )[-+]?\d+"), "\\1<x>"),
]
_DROP = re.compile(r"% of the file|MB so far|lateness")


def stable(lines: tuple[str, ...] | list[str]) -> list[str]:
    """The lines of an output that every run prints the same, masked and sorted (order may vary between
    concurrent processes)."""
    out = []
    for ln in lines:
        if _DROP.search(ln):
            continue
        for pat, rep in _VOLATILE:
            ln = pat.sub(rep, ln)
        out.append(re.sub(r"\s+", " ", ln).strip())
    return sorted(x for x in out if x and not set(x) <= {"="})


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("guide", type=Path, help="Markdown file, e.g. docs/usage.md")
    ap.add_argument("--check", action="store_true", help="compare with the committed outputs instead of rewriting")
    ap.add_argument("--keep", type=Path, help="run in this folder and keep it (default: a temporary one)")
    ap.add_argument("--copy", metavar="RUN_DIR:REPO_DIR", action="append", default=[],
                    help="after the run, copy the files of this folder of the run into this folder of the "
                         "repository (e.g. plots:docs/images/usage for the guide's pictures; repeatable)")
    args = ap.parse_args(argv)
    text = args.guide.read_text()
    cmds = commands(text)
    tmp = Path(tempfile.mkdtemp(prefix="guide-"))
    try:
        folder = args.keep or tmp / "railshm"
        result = run(cmds, folder)
        for c, t in zip(cmds, result.seconds, strict=True):
            print(f"{t:6.1f} s  $ {c.text.splitlines()[0][:100]}")
        if args.check:
            bad = [(c, o) for c, o in zip(cmds, result.outputs, strict=True) if stable(c.output) != stable(o)]
            for c, o in bad:
                print(f"{args.guide}:{c.first + 1}: $ {c.text}\n  committed: {c.output}\n  now:       {o}")
            return 1 if bad else 0
        args.guide.write_text(rewrite(text, cmds, result.outputs))
        print(f"{args.guide}: {len(cmds)} command(s) run, outputs rewritten")
        for spec in args.copy:
            src, _, dest = spec.partition(":")
            for f in sorted((folder / src).iterdir()):
                if f.is_file():
                    shutil.copy(f, ROOT / dest / f.name)
                    print(f"{dest}/{f.name} <- {src}/{f.name}")
        return 0
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
