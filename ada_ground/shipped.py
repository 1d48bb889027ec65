"""The folders shipped with ada-ground: the plan files and (for the SITL build) the firmware.

In a source checkout they are the repository's top-level ``plans/`` and ``firmware/``;
an installed package carries copies under ``ada_ground/_data/`` (pyproject.toml maps
them there). This module is the only place that knows where they are.
"""

from __future__ import annotations

from pathlib import Path

from ada_ground.errors import UsageError

_PACKAGE = Path(__file__).resolve().parent
PLAN_SUFFIX = ".toml"


def data_dir(name: str) -> Path:
    """The shipped folder ``name`` (``plans`` or ``firmware``)."""
    for candidate in (_PACKAGE / "_data" / name, _PACKAGE.parent / name):
        if candidate.is_dir():
            return candidate
    raise UsageError(f"the shipped {name}/ folder is missing from this installation "
                     f"(looked in {_PACKAGE / '_data'} and {_PACKAGE.parent})")


def shipped_plans() -> dict[str, Path]:
    """Name -> file of every shipped plan (``hold`` -> .../plans/hold.toml)."""
    return {p.stem: p for p in sorted(data_dir("plans").glob(f"*{PLAN_SUFFIX}"))}


def plan_path(spec: str | Path) -> Path:
    """A plan given as a shipped name (``hold``) or a file path (``my/hold.toml``).

    A name without a folder or suffix is a shipped plan unless a file of that name
    exists; anything else is a path. UsageError names both when neither exists."""
    path = Path(spec)
    if path.is_file():
        return path
    text = str(spec)
    if path.suffix != PLAN_SUFFIX and "/" not in text and "\\" not in text:
        plans = shipped_plans()
        if text in plans:
            return plans[text]
        raise UsageError(f"plan {text!r}: no such file, and no shipped plan of that name "
                         f"(shipped: {', '.join(plans)})")
    return path  # the plan loader reports the missing file with its name
