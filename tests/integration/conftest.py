"""Fixtures shared by integration modules: one run of docs/usage.md's commands per session."""

from __future__ import annotations

import importlib.util
import shutil
import sys
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[2]
GUIDE = ROOT / "docs" / "usage.md"


def console_blocks() -> ModuleType:
    """``docs/tools/console_blocks.py`` (a script, not a package module)."""
    spec = importlib.util.spec_from_file_location("console_blocks", ROOT / "docs" / "tools" / "console_blocks.py")
    assert spec and spec.loader
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up there
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="session")
def usage_guide(tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    """The commands of docs/usage.md and one fresh run of them (raises if one exits other than stated).

    The guide's last block checks the exported rules with promtool (Debian's ``prometheus`` package,
    which ``make tools`` installs for ``make test``).
    """
    if shutil.which("promtool") is None:
        pytest.skip("promtool is not installed (Debian package prometheus; `make tools` installs it)")
    cb = console_blocks()
    cmds = cb.commands(GUIDE.read_text())
    return cb, cmds, cb.run(cmds, tmp_path_factory.mktemp("guide") / "railshm", timeout_s=400)
