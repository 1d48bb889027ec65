"""`ada-ground params`: not built yet."""

from __future__ import annotations

import typer

from ada_ground.cli._stub import register_stub

HELP = "List, get, set, load, save and diff the agent's parameters"


def register(app: typer.Typer) -> None:
    """Add `params` to the main app."""
    register_stub(app, "params", HELP)
