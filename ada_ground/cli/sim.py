"""`ada-ground sim`: not built yet."""

from __future__ import annotations

import typer

from ada_ground.cli._stub import not_built


def register(app: typer.Typer) -> None:
    """Add `sim` to the main app."""

    @app.command("sim", help="Run the simulated ADA: batch dives, sweeps, or serve it on TCP / a pty (not built yet)",
                 context_settings={"allow_extra_args": True, "ignore_unknown_options": True})
    def _cmd(ctx: typer.Context) -> None:
        not_built("sim")
