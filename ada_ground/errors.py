"""Exceptions of the ground station and the simulated agent: one base, typed subclasses."""

from __future__ import annotations


class AdaGroundError(Exception):
    """Base of every error raised by :mod:`ada_ground`; the CLI prints it as one line."""


class UsageError(AdaGroundError):
    """Bad input from the user: a file, a plan key, an option value."""


class FaultSpecError(UsageError):
    """A fault spec string (``corrupt=0.01,...``) with a bad key or value; names both."""

    def __init__(self, key: str, reason: str) -> None:
        self.key = key
        self.reason = reason
        super().__init__(f"fault spec: {key}: {reason}")


class LogFolderError(AdaGroundError):
    """A log folder that cannot be written or read; ``path`` names the file or folder."""

    def __init__(self, path: object, reason: str) -> None:
        self.path = str(path)
        self.reason = reason
        super().__init__(f"{path}: {reason}")


class LogFolderExistsError(LogFolderError):
    """The target already holds a complete log folder and overwrite was not asked for."""


class LogFolderIncompleteError(LogFolderError):
    """No meta.json: the folder was never finished (or is not a log folder)."""


class LogFolderCorruptError(LogFolderError):
    """A file is missing, unreadable or does not match its sha256 in meta.json."""


class SensorError(AdaGroundError):
    """A bad sensor model input: PROM with a wrong CRC, unknown oversampling ratio."""
