"""`ada-ground demo`: not built yet."""

from __future__ import annotations

import typer

from ada_ground.cli._stub import register_stub

HELP = "Plan upload, dive, download and report on the built-in simulated ADA"


def register(app: typer.Typer) -> None:
    """Add `demo` to the main app."""
    register_stub(app, "demo", HELP)
