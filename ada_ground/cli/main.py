"""``ada-ground``: the command line. Each command group lives in its own small module."""

from __future__ import annotations

from ada_ground.cli import analyse, connect, demo, dive, key, logs, params, sim
from ada_ground.cli._errors import run_guarded
from ada_ground.cli._typer import new_app

app = new_app(name="ada-ground", help="Ground station, simulated agent and log analysis for "
              "ADA, the Autonomous Diving Agent.")

for _module in (connect, params, dive, logs, sim, analyse, demo, key):
    _module.register(app)


def main() -> None:
    """Console-script entry point."""
    run_guarded(app)


if __name__ == "__main__":
    main()
