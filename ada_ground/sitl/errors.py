"""The SITL's exceptions (one base, an AdaGroundError: the CLI prints it as one line)."""

from __future__ import annotations

from ada_ground.errors import AdaGroundError


class SitlError(AdaGroundError):
    """The SITL firmware cannot be built or driven."""


class BuildError(SitlError):
    """Building the SITL library failed (no compiler, a compile error)."""
