"""The one way the CLI makes a typer app or command group, so every command looks alike.

Help is typer's plain (click-style) rendering: its rich rendering (``rich_markup_mode``,
on by default when rich is installed) prints a type beside every option, so a flag reads
``--rerun <bool>`` as if it took a value. Plain help shows ``--rerun`` alone and
``--speed <float>`` for options that take one. Errors are ours (``_errors.run_guarded``).
"""

from __future__ import annotations

import typer


def new_app(name: str | None = None, help: str | None = None) -> typer.Typer:  # noqa: A002
    """A command group (or the main app) with the CLI's settings."""
    return typer.Typer(name=name, help=help, no_args_is_help=True, rich_markup_mode=None,
                       pretty_exceptions_enable=False, add_completion=False)
