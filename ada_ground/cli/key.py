"""`ada-ground key generate [--out FILE]` and `ada-ground key install --port PORT [--key FILE]`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ada_ground.cli._link import BaudOpt, PortOpt, TimeoutOpt, connected
from ada_ground.cli._typer import new_app

HELP = "MAVLink 2 signing keys: generate and install"
group = new_app(help=HELP)


@group.command("generate")
def generate(out: Annotated[Path | None, typer.Option(
        "--out", "-o", help="key file to create (default ~/.config/ada-ground/signing.key); "
        "never overwritten")] = None) -> None:
    """Create a random 32-byte key in a new file readable by you only (0600)."""
    from ada_ground.station import keys as ops

    path = ops.generate_key_file(out)
    typer.echo(f"key written to {path} (mode 0600); install it with "
               f"`ada-ground key install --port PORT --key {path}`")


@group.command("install")
def install(
    port: str | None = PortOpt,
    key: Annotated[Path | None, typer.Option(
        "--key", envvar="ADA_KEY",
        help="key file to install (default ~/.config/ada-ground/signing.key)")]
    = None,
    current_key: Annotated[Path | None, typer.Option(
        "--current-key", help="the key the agent has now, if it has one")] = None,
    baud: int = BaudOpt, timeout: float = TimeoutOpt,
) -> None:
    """Send the key to the agent with SETUP_SIGNING and check a signed read and write.
    The key crosses the link in the clear: use the USB cable, never a radio."""
    from ada_ground.station import keys as ops
    from ada_ground.station.link import Link

    path = key if key is not None else ops.default_key_path()
    new = ops.load_key(path)
    current = ops.load_key(current_key) if current_key is not None else None
    with connected(port, baud, timeout, key=str(current_key) if current_key else "none") \
            as link:
        assert isinstance(link, Link)
        value = ops.install_key(link, new, current_key=current)
    typer.echo(f"key {path} installed on the agent; signed read and write of "
               f"{ops.VERIFY_PARAM} ({value:g}) confirmed. Use --key {path} (or ADA_KEY) "
               "from now on")


def register(app: typer.Typer) -> None:
    """Add `key` to the main app."""
    app.add_typer(group, name="key", help=HELP)
