"""Exceptions of the analysis pipeline: one base, typed subclasses."""

from __future__ import annotations


class AnalysisError(Exception):
    """Base of every error raised by :mod:`analysis`; the CLI prints it as one line."""


class InputError(AnalysisError):
    """An input path that is not a log folder, image or text dump we can read."""
