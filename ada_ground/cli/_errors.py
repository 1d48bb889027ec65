"""The one place where exceptions become a single line on stderr and exit code 2."""

from __future__ import annotations

import sys
from collections.abc import Callable

import typer

from ada_ground.errors import AdaGroundError
from firmware_protocol.errors import ProtocolError

EXIT_BAD_INPUT = 2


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
    and exit 2 (a bare group prints its help); Ctrl-C exits 130."""
    try:
        code = app(standalone_mode=False)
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
        print("ada-ground: interrupted", file=sys.stderr)
        sys.exit(130)
    if isinstance(code, int) and code:
        sys.exit(code)
