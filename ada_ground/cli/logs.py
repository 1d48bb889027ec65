"""`ada-ground download-logs`: not built yet."""

from __future__ import annotations

import typer

from ada_ground.cli._stub import register_stub

HELP = "Download the agent's logs into a log folder"


def register(app: typer.Typer) -> None:
    """Add `download-logs` to the main app."""
    register_stub(app, "download-logs", HELP)
