"""The agent's flash as a file (``sim://...&flash=FILE``, ``sim serve --flash FILE``).

Each write replaces the whole file atomically with mode 0600 (it may hold the signing
key); a missing or unreadable file reads as empty flash.
"""

from __future__ import annotations

import os
from pathlib import Path

from ada_ground.atomic import write_atomic


class FileFlash:
    """A :class:`ada_ground.link.flash.Flash` kept in ``path``."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)

    def read(self) -> bytes:
        try:
            return self.path.read_bytes()
        except OSError:
            return b""

    def write(self, data: bytes) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(self.path, data, mode=0o600)
