"""Errors of the link cores: the peer broke the protocol (h11's RemoteProtocolError).

Our own misuse of a core (a bad parameter name or value) is refused before anything is
sent, as :class:`firmware_protocol.errors.ParamError`."""

from __future__ import annotations

from ada_ground.errors import AdaGroundError


class RemoteProtocolError(AdaGroundError):
    """The agent sent something the profile does not allow (e.g. a 4 GB log)."""
