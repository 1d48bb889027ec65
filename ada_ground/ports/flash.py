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


class FlashLock:
    """An exclusive claim on a flash file (``PATH.lock``, ``flock``) for as long as one
    server runs, so two servers do not share a flash by accident."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(str(path) + ".lock")
        self._fd: int | None = None

    def acquire(self) -> bool:
        """True if this process now holds the claim, False if another one does."""
        import fcntl

        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o600)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            return False
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self._fd = fd
        return True

    def holder(self) -> str:
        """The pid written by the process holding the claim ('' if unknown)."""
        try:
            return self.path.read_text().strip()
        except OSError:
            return ""

    def release(self) -> None:
        """Give the claim up (the lock file stays; it is empty of meaning once unlocked)."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None
