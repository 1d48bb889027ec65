"""`ada-ground params`: not built yet."""

from __future__ import annotations

import typer

from ada_ground.cli._stub import not_built


def register(app: typer.Typer) -> None:
    """Add `params` to the main app."""

    @app.command("params", help="List, get, set, load, save and diff the agent's parameters (not built yet)",
                 context_settings={"allow_extra_args": True, "ignore_unknown_options": True})
    def _cmd(ctx: typer.Context) -> None:
        not_built("params")
