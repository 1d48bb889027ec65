"""`ada-ground download-logs`: not built yet."""

from __future__ import annotations

import typer

from ada_ground.cli._stub import not_built


def register(app: typer.Typer) -> None:
    """Add `download-logs` to the main app."""

    @app.command("download-logs", help="Download the agent's logs into a log folder (not built yet)",
                 context_settings={"allow_extra_args": True, "ignore_unknown_options": True})
    def _cmd(ctx: typer.Context) -> None:
        not_built("download-logs")
