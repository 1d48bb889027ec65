"""`ada-ground analyse`: not built yet."""

from __future__ import annotations

import typer

from ada_ground.cli._stub import not_built


def register(app: typer.Typer) -> None:
    """Add `analyse` to the main app."""

    @app.command("analyse", help="Turn dive logs into the paper's analyses: a report, metrics, a Rerun recording (not built yet)",
                 context_settings={"allow_extra_args": True, "ignore_unknown_options": True})
    def _cmd(ctx: typer.Context) -> None:
        not_built("analyse")
