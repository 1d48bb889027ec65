"""`ada-ground sim`: not built yet."""

from __future__ import annotations

import typer

from ada_ground.cli._stub import register_stub

HELP = "Run the simulated ADA: batch dives, sweeps, or serve it on TCP / a pty"


def register(app: typer.Typer) -> None:
    """Add `sim` to the main app."""
    register_stub(app, "sim", HELP)
