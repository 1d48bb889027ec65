"""`ada-ground demo`: not built yet."""

from __future__ import annotations

import typer

from ada_ground.cli._stub import not_built


def register(app: typer.Typer) -> None:
    """Add `demo` to the main app."""

    @app.command("demo", help="Plan upload, dive, download and report on the built-in simulated ADA (not built yet)",
                 context_settings={"allow_extra_args": True, "ignore_unknown_options": True})
    def _cmd(ctx: typer.Context) -> None:
        not_built("demo")
