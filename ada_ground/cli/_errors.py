"""The one place where exceptions become a single line on stderr and exit code 2, and
where Ctrl-C becomes a line saying what was interrupted and what is left (exit 130).

Typer turns a KeyboardInterrupt inside a command into ``Exit(130)`` (typer/core.py
``_main``), which ``standalone_mode=False`` returns as the exit code 130: so a command
that has something to say about an interrupt wraps its work in :func:`on_interrupt`,
which turns the KeyboardInterrupt into :class:`Interrupted` before typer sees it.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import typer

from ada_ground.errors import AdaGroundError
from firmware_protocol.errors import ProtocolError

EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130  # 128 + SIGINT, what a shell reports for Ctrl-C


class Interrupted(Exception):  # noqa: N818 (it is an event, not a fault)
    """Ctrl-C during a command; the message says what was interrupted and what is left
    (printed after ``prefix``; a subclass whose text already says it sets ``prefix = ""``)."""

    prefix = "interrupted: "


@contextmanager
def on_interrupt(what: str | Callable[[], str]) -> Iterator[None]:
    """On Ctrl-C inside the block, end the command with ``ada-ground: interrupted: WHAT``
    (``what`` may be a function, called then, to report the state at that moment)."""
    try:
        yield
    except KeyboardInterrupt:
        raise Interrupted(what() if callable(what) else what) from None


def _known_errors() -> tuple[type[BaseException], ...]:
    known: list[type[BaseException]] = [AdaGroundError, ProtocolError]
    try:  # analysis is optional at import time of the CLI
        from analysis.errors import AnalysisError

        known.append(AnalysisError)
    except ImportError:
        pass
    return tuple(known)


def run_guarded(app: Callable[..., object]) -> None:
    """Run ``app``; our exceptions and typer's usage errors print ``ada-ground: <message>``
    and exit 2 (a bare group prints its help); Ctrl-C prints what was interrupted and
    exits 130."""
    try:
        code = app(standalone_mode=False)
    except Interrupted as exc:
        print(f"\nada-ground: {exc.prefix}{exc}", file=sys.stderr)
        sys.exit(EXIT_INTERRUPTED)
    except typer.TyperException as exc:  # typer's usage errors (bad option, missing value)
        if type(exc).__name__ == "NoArgsIsHelpError":  # a group named without a command
            print(exc.format_message())
        else:
            print(f"ada-ground: {exc.format_message()} (see --help)", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)
    except _known_errors() as exc:
        print(f"ada-ground: {exc}", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)
    except (KeyboardInterrupt, typer.Abort):
        code = EXIT_INTERRUPTED
    if code == EXIT_INTERRUPTED:  # typer's Exit(130) for a KeyboardInterrupt
        print("\nada-ground: interrupted (Ctrl-C)", file=sys.stderr)
    if isinstance(code, int) and code:
        sys.exit(code)
