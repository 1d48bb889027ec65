"""Placeholder commands for groups that are not built yet: they say so and exit 2."""

from __future__ import annotations

import typer

from ada_ground.errors import NotBuiltError


def not_built(what: str) -> None:
    """Raise the one-line 'not built yet' error for ``what``."""
    raise NotBuiltError(f"'{what}' is not built yet in this version")


def register_stub(app: typer.Typer, name: str, help_text: str) -> None:
    """Add a command ``name`` that only says it is not built yet."""

    @app.command(name, help=f"{help_text} (not built yet)",
                 context_settings={"allow_extra_args": True, "ignore_unknown_options": True})
    def _cmd(ctx: typer.Context) -> None:
        not_built(name)
