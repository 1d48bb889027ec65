"""`ada-ground key`: not built yet."""

from __future__ import annotations

import typer

from ada_ground.cli._stub import register_stub

HELP = "MAVLink 2 signing keys: generate and install"


def register(app: typer.Typer) -> None:
    """Add `key` to the main app."""
    register_stub(app, "key", HELP)
