"""Finding the Rerun viewer that ships with this environment, activated or not.

rerun-sdk installs the viewer binary inside its ``rerun_cli`` package and a ``rerun``
launcher beside the interpreter; an un-activated venv (``.venv/bin/ada-ground ...``) has
neither on PATH, which is where ``rerun.spawn`` looks by default. The order:
``$ADA_RERUN_VIEWER`` (a path, for another build of the viewer), the ``rerun_cli``
package, ``rerun`` beside ``sys.executable``, then PATH. None: one line, exit 2.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ada_ground.errors import UsageError

ENV = "ADA_RERUN_VIEWER"


class ViewerNotFoundError(UsageError):
    """No Rerun viewer executable was found (or $ADA_RERUN_VIEWER names none)."""


def _executable(p: Path) -> bool:
    return p.is_file() and os.access(p, os.X_OK)


def candidates(python: str | None = None, path_env: str | None = None) -> list[Path]:
    """Where a viewer may be, in order (those that do not exist are left out)."""
    out: list[Path] = []
    spec = importlib.util.find_spec("rerun_cli")
    if spec is not None and spec.origin:
        out.append(Path(spec.origin).parent / "rerun")
    out.append(Path(python or sys.executable).with_name("rerun"))
    found = shutil.which("rerun", path=path_env)
    if found:
        out.append(Path(found))
    return [p for p in out if _executable(p)]


def viewer_executable(python: str | None = None, path_env: str | None = None) -> str:
    """The viewer to run (see module doc); :class:`ViewerNotFoundError` if there is none."""
    named = os.environ.get(ENV)
    if named:
        if not _executable(Path(named)):
            raise ViewerNotFoundError(f"{ENV}={named}: no such viewer executable")
        return named
    found = candidates(python, path_env)
    if not found:
        raise ViewerNotFoundError("the Rerun viewer is not installed in this environment "
                                  "(pip install rerun-sdk), or set ADA_RERUN_VIEWER to one")
    return str(found[0])


def viewer_to_type() -> str:
    """The viewer as a user would type it: the one :func:`viewer_executable` runs, but the
    ``rerun`` launcher beside the interpreter (``.venv/bin/rerun``) in place of the
    ``rerun_cli`` binary it starts; relative when below the current folder; ``rerun`` if
    none is installed."""
    try:
        exe = Path(viewer_executable())
    except ViewerNotFoundError:
        return "rerun"
    launcher = Path(sys.executable).with_name("rerun")
    if not os.environ.get(ENV) and _executable(launcher):
        exe = launcher
    try:
        return str(exe.relative_to(Path.cwd()))
    except ValueError:
        return str(exe)


VIEWER_PORT = 9876
VIEWER_START_S = 15.0


def _listening(port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(0.2)
        return s.connect_ex(("127.0.0.1", port)) == 0


def spawn_viewer(port: int = VIEWER_PORT, timeout_s: float = VIEWER_START_S) -> str:
    """A native Rerun viewer listening on 127.0.0.1:``port`` (one already there is used);
    returns its gRPC URL. One line (ViewerNotFoundError) if it is missing or cannot start."""
    url = f"rerun+http://127.0.0.1:{port}/proxy"
    if _listening(port):
        return url
    exe = viewer_executable()
    log = tempfile.TemporaryFile()
    proc = subprocess.Popen([exe, "--bind", "127.0.0.1", "--port", str(port)],
                            stdin=subprocess.DEVNULL, stdout=log, stderr=log,
                            start_new_session=True, env={**os.environ, "RERUN_APP_ONLY": "true"})
    deadline = time.monotonic() + timeout_s
    up_since = None
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            log.seek(0)
            lines = [ln.strip() for ln in log.read().decode(errors="replace").splitlines()
                     if ln.strip()]
            why = next((ln for ln in reversed(lines) if ln.startswith("Error")),
                       lines[-1] if lines else "no message")
            raise ViewerNotFoundError(f"the Rerun viewer ({exe}) could not start (exit "
                                      f"{proc.returncode}): {why.rsplit(': ', 1)[-1][:160]}")
        if _listening(port):
            up_since = up_since or time.monotonic()
            if time.monotonic() - up_since > 0.8:  # still up: it opened its window
                return url
        time.sleep(0.1)
    proc.terminate()
    raise ViewerNotFoundError(f"the Rerun viewer ({exe}) did not start within {timeout_s:g} s")
