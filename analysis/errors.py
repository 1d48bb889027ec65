"""Exceptions of the analysis pipeline: one base, typed subclasses."""

from __future__ import annotations

from pathlib import Path


class AnalysisError(Exception):
    """Base of every error raised by :mod:`analysis`; the CLI prints it as one line."""


class InputError(AnalysisError):
    """An input path that is not a log folder, image or text dump we can read."""

    def __init__(self, path: str | Path, reason: str) -> None:
        self.path = str(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")


class SignalError(AnalysisError):
    """A signal too short, non-finite or unevenly sampled for the computation asked."""

    def __init__(self, what: str, reason: str) -> None:
        self.what = what
        self.reason = reason
        super().__init__(f"{what}: {reason}")


class OutputError(AnalysisError):
    """An output directory or file that cannot be written."""

    def __init__(self, path: str | Path, reason: str) -> None:
        self.path = str(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")
