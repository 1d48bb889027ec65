"""The agent's log server, sans-I/O: LOG_ENTRY listings and the LOG_REQUEST_DATA queue.

Rules (SPEC.md "Logs over MAVLink"): an empty or erased (all 0xFF) image is no log; up
to :data:`MAX_LOG_REQUESTS` ranges queue up (MAVProxy asks for up to 20 at once), each
served from a snapshot of the image taken when it was asked for, 90 bytes a LOG_DATA;
a range past the end is one empty LOG_DATA; LOG_REQUEST_END and LOG_ERASE drop the queue.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterator, Mapping

from pymavlink.dialects.v20 import common as mavlink

from firmware_protocol import mavlink as profile

MAX_LOG_REQUESTS = 32


def present_logs(images: Mapping[int, bytes]) -> dict[int, bytes]:
    """The logs an agent holds: its images without empty or erased (all 0xFF) ones."""
    return {k: bytes(v) for k, v in images.items() if v and bytes(v).count(0xFF) != len(v)}


def log_entries(logs: Mapping[int, bytes], start: int, end: int
                ) -> list[mavlink.MAVLink_log_entry_message]:
    """LOG_ENTRY answers to LOG_REQUEST_LIST(start, end); one with num_logs 0 if none."""
    if not logs:
        return [mavlink.MAVLink_log_entry_message(0, 0, 0, 0, 0)]
    last = max(logs)
    return [mavlink.MAVLink_log_entry_message(log_id, len(logs), last, 0, len(logs[log_id]))
            for log_id in sorted(logs) if start <= log_id <= end]


class _Range:
    """One queued LOG_REQUEST_DATA range over a snapshot of the image."""

    def __init__(self, log_id: int, image: bytes, ofs: int, count: int) -> None:
        self.log_id = log_id
        self.image = image
        self.ofs = ofs
        self.end = min(len(image), ofs + count)

    def frames(self) -> Iterator[mavlink.MAVLink_log_data_message]:
        if self.ofs >= len(self.image):  # past the end: one empty LOG_DATA
            yield mavlink.MAVLink_log_data_message(self.log_id, self.ofs, 0,
                                                   [0] * profile.LOG_DATA_LEN)
            return
        for ofs in range(self.ofs, self.end, profile.LOG_DATA_LEN):
            chunk = self.image[ofs:min(ofs + profile.LOG_DATA_LEN, self.end)]
            yield mavlink.MAVLink_log_data_message(
                self.log_id, ofs, len(chunk), list(chunk.ljust(profile.LOG_DATA_LEN, b"\0")))


class LogServer:
    """The queue of requested ranges and the LOG_DATA frames that serve them."""

    def __init__(self) -> None:
        self._requests: deque[_Range] = deque()
        self._frames: Iterator[mavlink.MAVLink_log_data_message] | None = None

    @property
    def busy(self) -> bool:
        """True while LOG_DATA is due."""
        return self._frames is not None or bool(self._requests)

    def request(self, log_id: int, image: bytes, ofs: int, count: int) -> bool:
        """Queue a range of ``image``; False when the queue is full (the request is lost,
        as on a firmware with a fixed queue; the ground asks again)."""
        if len(self._requests) >= MAX_LOG_REQUESTS:
            return False
        self._requests.append(_Range(log_id, bytes(image), ofs, count))
        return True

    def clear(self) -> None:
        """Drop every queued range (LOG_REQUEST_END, LOG_ERASE, reboot)."""
        self._requests.clear()
        self._frames = None

    def next_frame(self) -> mavlink.MAVLink_log_data_message | None:
        """The next LOG_DATA to send, or None."""
        while self._frames is not None or self._requests:
            if self._frames is None:
                self._frames = self._requests.popleft().frames()
            msg = next(self._frames, None)
            if msg is not None:
                return msg
            self._frames = None
        return None
