"""`ada-ground analyse`: not built yet."""

from __future__ import annotations

import typer

from ada_ground.cli._stub import register_stub

HELP = "Turn dive logs into the paper's analyses: report, metrics, Rerun recording"


def register(app: typer.Typer) -> None:
    """Add `analyse` to the main app."""
    register_stub(app, "analyse", HELP)
