"""Dependency direction simulator -> shm <- pipelines: `shm` imports neither, nor zenoh; methods and stages never
name the simulation truth.

Oracle: the import statements and names in the source tree (static, so lazy imports inside functions count too).
"""

from __future__ import annotations

import ast
from pathlib import Path

FORBIDDEN_IN_SHM = ("simulator", "pipelines", "zenoh")


def imported_roots(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    roots: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            roots.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            roots.add(node.module.split(".")[0])
    return roots


def test_shm_imports_neither_simulator_pipelines_nor_zenoh(repo_root: Path) -> None:
    files = list((repo_root / "shm").rglob("*.py"))
    assert files
    for f in files:
        bad = imported_roots(f) & set(FORBIDDEN_IN_SHM)
        assert not bad, f"{f} imports {bad}"


def test_simulator_does_not_import_pipelines(repo_root: Path) -> None:
    for f in (repo_root / "simulator").rglob("*.py"):
        assert "pipelines" not in imported_roots(f), f


def test_pipelines_runtime_does_not_import_simulator(repo_root: Path) -> None:
    """Only the demo drives the simulator; stages, runners and transports work from the stream alone."""
    allowed = {repo_root / "pipelines" / "demo.py"}
    for f in (repo_root / "pipelines").rglob("*.py"):
        if f not in allowed:
            assert "simulator" not in imported_roots(f), f


# What carries the simulation truth: its type, the pair that holds it beside a bundle, the functions that
# return it, and the attributes that reach it.
TRUTH_NAMES = frozenset({"Truth", "BundleWithTruth", "pass_truth", "simulate_pass_with_truth",
                         "simulate_passes_with_truth", "read_bundles_with_truth", "truth", "truths"})


def truth_names(path: Path) -> set[str]:
    """Names, attributes and imported names of ``path`` that are in :data:`TRUTH_NAMES`."""
    tree = ast.parse(path.read_text(), filename=str(path))
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Name) and node.id in TRUTH_NAMES:
            found.add(node.id)
        elif isinstance(node, ast.Attribute) and node.attr in TRUTH_NAMES:
            found.add(node.attr)
        elif isinstance(node, ast.ImportFrom | ast.Import):
            found.update(a.name.rsplit(".", 1)[-1] for a in node.names if a.name.rsplit(".", 1)[-1] in TRUTH_NAMES)
    return found


def test_methods_and_pipeline_stages_never_name_the_truth(repo_root: Path) -> None:
    """The damage methods, DSP and alarms of ``shm`` and the pipelines' runtime work from bundles and streams,
    which hold no truth; they do not reach for it by name either. The demo and the test helpers write
    recordings with truth beside the bundles, and are the only exceptions."""
    allowed = {repo_root / "pipelines" / "demo.py", repo_root / "pipelines" / "testing.py"}
    files = [f for d in ("shm/damage", "shm/dsp", "shm/alarms", "pipelines") for f in (repo_root / d).rglob("*.py")
             if f not in allowed]
    assert len(files) > 20
    for f in files:
        assert not truth_names(f), f"{f} names {sorted(truth_names(f))}"
