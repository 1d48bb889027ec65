"""docs/architecture.md's import rules, enforced: every import of our code (at module level
or inside a function) goes along an allowed edge, and no module imports itself in a circle.
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
OURS = ("firmware_protocol", "ada_ground", "analysis")

# unit -> units it may import (besides itself). A unit is a package or a top-level module
# of ada_ground; the order is the layering of docs/architecture.md.
BASE = {"ada_ground.errors", "ada_ground.atomic", "ada_ground.shipped"}
ALLOWED: dict[str, set[str]] = {
    "firmware_protocol": set(),
    "ada_ground": set(),  # the package's (empty) __init__
    "ada_ground.errors": {"firmware_protocol"},
    "ada_ground.atomic": set(),
    "ada_ground.shipped": {"ada_ground.errors"},
    "ada_ground.control": {"firmware_protocol", *BASE},
    "ada_ground.logfolder": {"firmware_protocol", *BASE},
    "ada_ground.sim": {"firmware_protocol", "ada_ground.control", "ada_ground.logfolder",
                       *BASE},
    "ada_ground.link": {"firmware_protocol", *BASE},
    "ada_ground.ports": {"firmware_protocol", "ada_ground.link", "ada_ground.sim",
                         "ada_ground.sitl", *BASE},
    "ada_ground.sitl": {"firmware_protocol", "ada_ground.link", "ada_ground.sim",
                        "ada_ground.control", *BASE},
    "ada_ground.testing": {"firmware_protocol", "ada_ground.link", *BASE},
    "ada_ground.station": {"firmware_protocol", "ada_ground.link", "ada_ground.ports",
                           "ada_ground.logfolder", *BASE},
    "analysis": {"firmware_protocol", "ada_ground.control", "ada_ground.logfolder", *BASE},
    "ada_ground.experiments": {"firmware_protocol", "ada_ground.control", "ada_ground.sim",
                               "analysis", *BASE},
    "ada_ground.cli": {"*"},
}
FORBIDDEN_EXAMPLES = [  # edges the issue named; each must be refused by the table
    ("ada_ground.link", "ada_ground.sim"), ("analysis", "ada_ground.link"),
    ("analysis", "ada_ground.cli"), ("firmware_protocol", "ada_ground.control"),
    ("ada_ground.station", "ada_ground.sim"),
]


def unit_of(module: str) -> str | None:
    """The unit a dotted module name belongs to (None: not ours)."""
    parts = module.split(".")
    if parts[0] not in OURS:
        return None
    if parts[0] != "ada_ground" or len(parts) == 1:
        return parts[0]
    return ".".join(parts[:2])


def module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def our_modules() -> dict[str, Path]:
    out = {}
    for top in OURS:
        for path in (ROOT / top).rglob("*.py"):
            out[module_name(path)] = path
    return out


def imports_of(path: Path, name: str) -> set[str]:
    """Every module of ours that ``path`` imports, anywhere in the file."""
    tree = ast.parse(path.read_text(), str(path))
    found: set[str] = set()
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            subs = {f"{base}.{a.name}" for a in node.names} & set(our_modules())
            found.update(subs or {base})  # ``from pkg import module`` imports the module
    modules = our_modules()
    return {m for m in found if m in modules and unit_of(m) is not None}


def edges() -> dict[str, set[str]]:
    return {name: imports_of(path, name) for name, path in our_modules().items()}


def allowed(src: str, dst: str) -> bool:
    s, d = unit_of(src), unit_of(dst)
    if s == d or d is None:
        return True
    rule = ALLOWED.get(s or "", set())
    return "*" in rule or d in rule


def test_the_table_refuses_the_edges_the_issue_named() -> None:
    for src, dst in FORBIDDEN_EXAMPLES:
        assert not allowed(src + ".x", dst + ".y"), (src, dst)


def test_every_unit_is_in_the_table() -> None:
    units = {unit_of(m) for m in our_modules()}
    assert units <= set(ALLOWED), units - set(ALLOWED)


def test_imports_follow_the_layers() -> None:
    bad = sorted(f"{src} -> {dst}" for src, dsts in edges().items() for dst in dsts
                 if not allowed(src, dst))
    assert not bad, "forbidden imports:\n" + "\n".join(bad)


def test_no_import_cycles() -> None:
    graph = {src: {d for d in dsts if d != src} for src, dsts in edges().items()}
    # a package's __init__ importing its own submodules is not a circle of ideas
    for src in graph:
        graph[src] = {d for d in graph[src] if not d.startswith(src + ".")}
    seen: dict[str, int] = {}
    stack: list[str] = []

    def visit(n: str) -> list[str] | None:
        seen[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if seen.get(m) == 1:
                return stack[stack.index(m):] + [m]
            if m not in seen:
                cycle = visit(m)
                if cycle:
                    return cycle
        seen[n] = 2
        stack.pop()
        return None

    for n in sorted(graph):
        if n not in seen:
            cycle = visit(n)
            assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_every_package_is_shipped() -> None:
    """pyproject.toml lists packages explicitly (for the shipped folders): none missing."""
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())
                 ["tool"]["setuptools"]["packages"])
    on_disk = {module_name(p.parent / "__init__.py") for top in OURS
               for p in (ROOT / top).rglob("__init__.py")}
    assert on_disk <= listed, on_disk - listed


def test_modules_stay_small() -> None:
    """~400 lines at most, unless the module says at its top why it is longer."""
    long = [f"{name} ({n} lines)" for name, path in our_modules().items()
            if (n := len(path.read_text().splitlines())) > 400
            and "Longer than 400 lines because" not in path.read_text()[:2000]]
    assert not long, long


@pytest.mark.parametrize("heavy", ["pandas", "numpy", "pymavlink", "serial", "rerun",
                                   "numba", "scipy", "matplotlib"])
def test_help_loads_no_heavy_library(heavy: str) -> None:
    """``ada-ground --help`` imports only typer and our command modules."""
    code = (f"import sys, ada_ground.cli.main; "
            f"sys.exit(any(m == {heavy!r} or m.startswith({heavy!r} + '.') "
            f"for m in sys.modules))")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    assert subprocess.run([sys.executable, "-c", code], env=env).returncode == 0
