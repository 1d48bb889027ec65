"""Errors of the link cores (h11's split): the peer broke the protocol, or we misused it."""

from __future__ import annotations

from ada_ground.errors import AdaGroundError


class RemoteProtocolError(AdaGroundError):
    """The agent sent something the profile does not allow (e.g. a 4 GB log)."""


class LocalProtocolError(AdaGroundError):
    """We asked the core for something the profile does not allow."""
