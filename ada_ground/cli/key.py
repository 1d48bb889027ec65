"""`ada-ground key`: not built yet."""

from __future__ import annotations

import typer

from ada_ground.cli._stub import not_built


def register(app: typer.Typer) -> None:
    """Add `key` to the main app."""

    @app.command("key", help="MAVLink 2 signing keys: generate and install (not built yet)",
                 context_settings={"allow_extra_args": True, "ignore_unknown_options": True})
    def _cmd(ctx: typer.Context) -> None:
        not_built("key")
