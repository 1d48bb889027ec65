"""What can go wrong between the ground station and an agent: one line each, exit code 2."""

from __future__ import annotations

from ada_ground.errors import AdaGroundError, UsageError


class LinkError(AdaGroundError):
    """Base of the station's link errors; ``port`` names the port."""

    def __init__(self, port: str, reason: str) -> None:
        self.port = port
        self.reason = reason
        super().__init__(f"{port}: {reason}")


class PortNotFoundError(LinkError):
    """The port does not exist."""


class PortPermissionError(LinkError):
    """The user may not open the port."""


class PortBusyError(LinkError):
    """Another program holds the port."""


class NotMavlinkError(LinkError):
    """Bytes arrive but they are not MAVLink (e.g. the published firmware's text dump)."""


class PublishedFirmwareError(NotMavlinkError):
    """The published firmware's text at the port. Holds the port, still open, and the
    bytes read so far, so that a capture goes on without re-opening anything."""

    def __init__(self, port: str, reason: str, *, serial_port: object = None,
                 seen: bytes = b"") -> None:
        super().__init__(port, reason)
        self.serial_port = serial_port
        self.seen = seen


class CaptureError(LinkError):
    """A capture of the published firmware's dump that did not complete; nothing written."""


class AgentNotAnsweringError(LinkError):
    """No HEARTBEAT, or no answer to a request within its time."""


class AgentBusyError(LinkError):
    """The agent refuses: it is diving (or the command is not allowed in its state)."""


class ParamSetError(LinkError):
    """A parameter write was not confirmed by its echo."""


class DiveUploadError(LinkError):
    """A plan could not be uploaded; the message says what the agent holds now."""


class DownloadError(LinkError):
    """A log could not be downloaded or did not verify."""


class ParamFileError(UsageError):
    """A parameter file line that cannot be read; names file and line."""

    def __init__(self, path: str, line: int, reason: str) -> None:
        self.path = path
        self.line = line
        super().__init__(f"{path}:{line}: {reason}")
