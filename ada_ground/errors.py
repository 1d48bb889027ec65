"""Exceptions of the ground station and the simulated agent: one base, typed subclasses."""

from __future__ import annotations


class AdaGroundError(Exception):
    """Base of every error raised by :mod:`ada_ground`; the CLI prints it as one line."""


class UsageError(AdaGroundError):
    """Bad input from the user: a file, a plan key, an option value."""


class NotBuiltError(AdaGroundError):
    """A command group that exists in the CLI but is not implemented yet."""
