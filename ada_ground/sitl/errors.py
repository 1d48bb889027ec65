"""The one exception base of ada_ground.sitl, and its build error (importable by every
module of the package without import cycles)."""

from __future__ import annotations

from ada_ground.errors import AdaGroundError


class SitlError(AdaGroundError):
    """The SITL firmware cannot be built or driven."""


class BuildError(SitlError):
    """Building the SITL library failed (no compiler, a compile error)."""
