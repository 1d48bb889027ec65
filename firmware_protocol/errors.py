"""Exceptions of the link contract: one base, typed subclasses that carry their fields."""

from __future__ import annotations


class ProtocolError(Exception):
    """Base of every error raised by :mod:`firmware_protocol`."""


class DecodeError(ProtocolError):
    """Bytes that do not decode as ``fmt``; ``offset`` is the first bad byte."""

    def __init__(self, fmt: str, offset: int, reason: str) -> None:
        self.fmt = fmt
        self.offset = offset
        self.reason = reason
        super().__init__(f"{fmt}: byte {offset}: {reason}")


class ImplausibleError(DecodeError):
    """Bytes that decode as ``fmt`` but hold values the hardware cannot produce (a format
    without a header or checksum, EEPROM v1, is judged by its values)."""


class EncodeError(ProtocolError):
    """Values that cannot be written in ``fmt`` (out of range, too many records)."""

    def __init__(self, fmt: str, reason: str) -> None:
        self.fmt = fmt
        self.reason = reason
        super().__init__(f"{fmt}: {reason}")


class ParamError(ProtocolError):
    """A parameter name or value that the table does not allow."""

    def __init__(self, name: str, reason: str) -> None:
        self.name = name
        self.reason = reason
        super().__init__(f"parameter {name}: {reason}")
