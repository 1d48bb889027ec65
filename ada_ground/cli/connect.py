"""`ada-ground connect`: not built yet."""

from __future__ import annotations

import typer

from ada_ground.cli._stub import register_stub

HELP = "Live view of an agent on PORT"


def register(app: typer.Typer) -> None:
    """Add `connect` to the main app."""
    register_stub(app, "connect", HELP)
