"""The package's layout: modules (the tests' too) short enough to read in one sitting, imports
flowing one way (``train`` -> ``controllers`` -> ``puma_env``) and no Gymnasium inside the control
maths."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("puma_env", "controllers", "train", "benchmarks")
MAX_LINES = 400  # the tests too
# What each package may not import: the layers above it (and, for the controllers, any env API).
FORBIDDEN = {
    "puma_env": ("controllers", "train", "benchmarks"),
    "controllers": ("train", "benchmarks", "gymnasium", "stable_baselines3"),
    "train": ("benchmarks",),
}


def modules(package: str) -> list[Path]:
    return sorted((ROOT / package).rglob("*.py"))


def imported_roots(path: Path) -> set[str]:
    """The top-level names of every module ``path`` imports, at any depth of its code."""
    roots: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            roots.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            roots.add(node.module.split(".")[0])
    return roots


@pytest.mark.parametrize("package", (*PACKAGES, "tests"))
def test_every_module_is_at_most_400_lines(package):
    long = {str(p.relative_to(ROOT)): n for p in modules(package) if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not long, f"modules over {MAX_LINES} lines: {long}"


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_imports_flow_one_way(package):
    found = {str(p.relative_to(ROOT)): sorted(imported_roots(p) & set(FORBIDDEN[package])) for p in modules(package)}
    offending = {path: names for path, names in found.items() if names}
    assert not offending, f"{package} may not import {FORBIDDEN[package]}: {offending}"


def test_the_import_scan_sees_nested_and_from_imports(tmp_path):
    source = tmp_path / "m.py"
    source.write_text(
        "import numpy.linalg\ndef f():\n    from train.training.config import load_config\nfrom . import x\n"
    )
    assert imported_roots(source) == {"numpy", "train"}


# The rooms of ``train``: what each may not import. puma-eval and puma-train share only the root
# modules (``train.algorithms``, ``train.path_sets``); the studies measure with both.
ROOMS = {
    "train/evaluation": ("train.training", "train.studies"),
    "train/training": ("train.evaluation", "train.studies"),
    "train/algorithms.py": ("train.evaluation", "train.training", "train.studies"),
    "train/path_sets.py": ("train.evaluation", "train.training", "train.studies"),
}


def imported_modules(path: Path) -> set[str]:
    """The full dotted names of every module ``path`` imports, at any depth of its code."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


@pytest.mark.parametrize("room", sorted(ROOMS))
def test_the_rooms_of_train_import_one_way(room):
    place = ROOT / room
    paths = sorted(place.rglob("*.py")) if place.is_dir() else [place]
    assert paths, f"{room} holds no module"
    offending = {
        str(p.relative_to(ROOT)): sorted(m for m in imported_modules(p) if m.startswith(ROOMS[room])) for p in paths
    }
    offending = {path: names for path, names in offending.items() if names}
    assert not offending, f"{room} may not import {ROOMS[room]}: {offending}"
