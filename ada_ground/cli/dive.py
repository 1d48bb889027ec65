"""`ada-ground dive`: not built yet."""

from __future__ import annotations

import typer

from ada_ground.cli._stub import register_stub

HELP = "Upload a plan, start, abort and watch a dive"


def register(app: typer.Typer) -> None:
    """Add `dive` to the main app."""
    register_stub(app, "dive", HELP)
