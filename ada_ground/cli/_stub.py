"""Placeholder commands for groups that are not built yet: they say so and exit 2."""

from __future__ import annotations

from ada_ground.errors import NotBuiltError


def not_built(what: str) -> None:
    """Raise the one-line 'not built yet' error for ``what``."""
    raise NotBuiltError(f"'{what}' is not built yet in this version")
