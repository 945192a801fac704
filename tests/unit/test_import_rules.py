"""The import rules of docs/architecture.md, checked on the source (every import statement,
at the top of a module or inside a function): nothing imports a layer above its own, the
pure layers import no MuJoCo, serial, plotting or file-format library, the NatNet library
needs only the standard library, and nothing in the package imports the test harnesses."""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

import mantagrid

SRC = Path(mantagrid.__file__).resolve().parent

RANKS = {
    "mantagrid": 0,
    "mantagrid.errors": 0,
    "mantagrid.events": 0,
    "mantagrid.interrupts": 0,
    "mantagrid.configuration": 0,
    "mantagrid.layout": 1,
    "mantagrid.cloth": 2,
    "mantagrid.objects": 1,
    "mantagrid.control": 2,
    "mantagrid.dead_actuators": 2,
    "mantagrid.planning": 2,
    "mantagrid.surface": 2,
    "mantagrid.mocap.natnet": 3,
    "mantagrid.drivers": 3,
    "mantagrid.platform.base": 4,
    "mantagrid.platform.tracking": 4,
    "mantagrid.mocap": 5,
    "mantagrid.platform": 6,
    "mantagrid.recording": 7,
    "mantagrid.progress": 7,
    "mantagrid.plotting": 7,
    "mantagrid.video": 7,
    "mantagrid.runtime": 8,
    "mantagrid.calibration": 9,
    "mantagrid.experiments": 9,
    "mantagrid.viewer": 9,
    "mantagrid.reproduce": 9,
    "mantagrid.rl": 9,
    "mantagrid.commands": 10,
    "mantagrid.cli": 10,
    "mantagrid.testing": 11,
}
"""Layers, lowest first: a module may import its own rank and below."""

PURE_RANK = 2
PURE_THIRD_PARTY = {"numpy", "pydantic", "yaml"}
HEAVY = {
    "mujoco",
    "serial",
    "pyarrow",
    "matplotlib",
    "imageio",
    "imageio_ffmpeg",
    "rich",
    "typer",
    "ray",
}
RAY_MODULES = {"mantagrid.experiments.ray_executor"}
"""The only modules that import Ray (the ``cluster`` extra), and only inside functions."""


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _rank(module: str) -> int:
    best = max((p for p in RANKS if module == p or module.startswith(p + ".")), key=len)
    return RANKS[best]


def _imports(path: Path) -> list[str]:
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    return imports_in(path.read_text(encoding="utf-8"), package)


def imports_in(source: str, package: str) -> list[str]:
    """Every module an import statement in ``source`` names (relative ones resolved)."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                found.append(f"{base}.{node.module}" if node.module else base)
            elif node.module:
                found.append(node.module)
    return found


MODULES = sorted(SRC.rglob("*.py"))


def test_every_module_has_a_layer() -> None:
    assert MODULES
    for path in MODULES:
        _rank(_module_name(path))  # raises ValueError (max of nothing) if unplaced


def upward(name: str, targets: list[str]) -> list[str]:
    """The imports of module ``name`` that belong to a higher layer."""
    own = _rank(name)
    return [t for t in targets if t.startswith("mantagrid") and _rank(t) > own]


def test_no_module_imports_a_layer_above_its_own() -> None:
    found = {_module_name(p): upward(_module_name(p), _imports(p)) for p in MODULES}
    assert not {name: bad for name, bad in found.items() if bad}


def test_third_party_use_follows_the_layer() -> None:
    for path in MODULES:
        _check_third_party(path)


def _check_third_party(path: Path) -> None:
    name = _module_name(path)
    roots = {t.split(".")[0] for t in _imports(path)} - {"mantagrid", "__future__"}
    third_party = {r for r in roots if r not in sys.stdlib_module_names}
    if name.startswith("mantagrid.mocap.natnet"):
        assert not third_party, f"{name}: the NatNet library is stdlib-only, imports {third_party}"
        assert all(
            t.startswith(("mantagrid.errors", "mantagrid.mocap.natnet"))
            for t in _imports(path)
            if t.startswith("mantagrid")
        ), name
    elif _rank(name) <= PURE_RANK:
        assert third_party <= PURE_THIRD_PARTY, f"{name} (pure) imports {third_party}"
    if name.startswith("mantagrid.drivers"):
        assert not third_party & (HEAVY - {"serial"}), name


def test_only_the_ray_executor_imports_ray_and_only_when_it_runs() -> None:
    for path in MODULES:
        name = _module_name(path)
        uses_ray = any(t == "ray" or t.startswith("ray.") for t in _imports(path))
        assert not uses_ray or name in RAY_MODULES, f"{name} imports ray"
        if name in RAY_MODULES:
            tree = ast.parse(path.read_text(encoding="utf-8"))
            top = [n for n in tree.body if isinstance(n, ast.Import | ast.ImportFrom)]
            assert not any(
                t == "ray" or t.startswith("ray.") for n in top for t in _node_imports(n)
            ), f"{name} imports ray at module level"


def _node_imports(node: ast.Import | ast.ImportFrom) -> list[str]:
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names]
    return [node.module or ""] if not node.level else []


def test_nothing_in_the_package_imports_the_test_harnesses() -> None:
    for path in MODULES:
        name = _module_name(path)
        if name.startswith("mantagrid.testing"):
            continue
        offending = [t for t in _imports(path) if t.startswith("mantagrid.testing")]
        assert not offending, f"{name} imports {offending}"


def test_the_checker_sees_violations() -> None:
    """The checker is not blind: upward imports, at the top or inside a function, absolute
    or relative, are found; downward ones are not."""
    source = (
        "import numpy\n"
        "from mantagrid.errors import ConfigError\n"
        "def f():\n"
        "    from mantagrid.runtime.loop import run_episode\n"
        "    from ..platform import base\n"
    )
    targets = imports_in(source, "mantagrid.control")
    assert "mantagrid.platform" in targets  # the relative import, resolved
    assert upward("mantagrid.control.position", targets) == [
        "mantagrid.runtime.loop",
        "mantagrid.platform",
    ]
    assert upward("mantagrid.commands.reach", targets) == []
    assert _rank("mantagrid.mocap.tracker") > _rank("mantagrid.mocap.natnet.decode")


LEARNING = {"gymnasium", "pettingzoo"}


def test_only_the_rl_package_imports_the_learning_libraries() -> None:
    for path in MODULES:
        name = _module_name(path)
        roots = {t.split(".")[0] for t in _imports(path)}
        if not (name == "mantagrid.rl" or name.startswith("mantagrid.rl.")):
            assert not roots & LEARNING, f"{name} imports {roots & LEARNING}"


def test_the_cli_does_not_import_the_learning_libraries() -> None:
    script = (
        "import sys, mantagrid.cli\n"
        "loaded = sorted(m for m in ('gymnasium', 'pettingzoo') if m in sys.modules)\n"
        "print('loaded:', loaded)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "PYTHONPATH": str(SRC.parent)},
    )
    assert done.returncode == 0, done.stderr
    assert "loaded: []" in done.stdout
