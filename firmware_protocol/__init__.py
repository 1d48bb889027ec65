"""The contract between the ground station and ADA's firmware: no I/O, nothing else of ours."""

from firmware_protocol.dive import DiveState
from firmware_protocol.errors import DecodeError, EncodeError, ParamError, ProtocolError

__all__ = ["DecodeError", "DiveState", "EncodeError", "ParamError", "ProtocolError"]
