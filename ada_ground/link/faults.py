"""Faulty links, sans-I/O: a seeded :class:`FaultInjector` puts one direction of a byte
stream through a :class:`~ada_ground.link.faultspec.FaultSpec` (see its table).

Byte faults are applied in this order: lost (drop, burst), then corrupted. Byte-level
draws are made per input byte, so the byte faults do not depend on how the stream was
split into chunks. In frame mode the clean sender stream is cut into MAVLink frames
(v2: 0xFD, ``len + 12`` bytes, ``+ 13`` if signed; v1: 0xFE, ``len + 8``) and each frame
is dropped, duplicated and delayed whole, so ``frame_drop=0.05`` loses exactly whole frames.

API::

    inj = FaultInjector(spec)              # one direction
    out = inj.feed(data, now_s)            # bytes that have arrived by now_s
    out += inj.poll(later_s)               # delayed bytes as their time comes
    inj.next_due_s, inj.disconnected, inj.stats  # disconnect_at_s counts from the first feed

    pair = SessionPair(ground, agent, fault=WireFaults(spec))   # the in-memory wire
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field, fields

import numpy as np

from ada_ground.link.faultspec import FaultSpec, parse_faults

MAVLINK2_STX = 0xFD
MAVLINK1_STX = 0xFE
_SIGNED_FLAG = 0x01
_BLOCK = 1 << 16  # bytes per vectorised draw, bounds memory to a few MB per feed
RX_STREAM = 1
TX_STREAM = 2


@dataclass(frozen=True, slots=True)
class FaultStats:
    """Counters of one direction of a faulty link (bytes and frames)."""

    bytes_in: int = 0
    bytes_out: int = 0
    bytes_dropped: int = 0
    bytes_burst_lost: int = 0
    bytes_corrupted: int = 0
    bytes_cut: int = 0  # lost to a disconnect
    chunks_duplicated: int = 0
    frames_seen: int = 0
    frames_dropped: int = 0


@dataclass(slots=True)
class _Counters:
    values: dict[str, int] = field(
        default_factory=lambda: {f.name: 0 for f in fields(FaultStats)}
    )

    def add(self, name: str, n: int) -> None:
        self.values[name] += int(n)


class FaultInjector:
    """One direction of a faulty link, sans-I/O: bytes and ``now_s`` in, arrived bytes out.

    Deterministic for ``(spec.seed, stream)``. Byte faults depend only on the byte's
    position in the stream; chunk-level draws (dup, delay) depend on the chunking,
    frame-level draws (frame mode) on the frame sequence.
    """

    def __init__(self, spec: FaultSpec, *, stream: int = 0) -> None:
        self.spec = spec
        byte_seq, unit_seq = np.random.SeedSequence([spec.seed, stream]).spawn(2)
        self._byte_rng = np.random.default_rng(byte_seq)
        self._unit_rng = np.random.default_rng(unit_seq)
        self._burst_left = 0
        self._held: deque[tuple[float, bytes]] = deque()
        self._last_due = -math.inf
        self._partial = bytearray()  # frame mode: bytes of an incomplete frame
        self._start_s: float | None = None
        self._fed = 0
        self._count = _Counters()
        self.disconnected = False

    @property
    def stats(self) -> FaultStats:
        """A snapshot of the counters."""
        return FaultStats(**self._count.values)

    @property
    def next_due_s(self) -> float | None:
        """When the next held bytes arrive, or None if nothing is held."""
        return self._held[0][0] if self._held else None

    def feed(self, data: bytes, now_s: float) -> bytes:
        """Send ``data`` at ``now_s``; return every byte that has arrived by ``now_s``."""
        if self._start_s is None:
            self._start_s = now_s
        data = self._cut(bytes(data), now_s)
        if data:
            self._count.add("bytes_in", len(data))
            if self.spec.frame_mode:
                self._partial += data
                for unit, is_frame in self._split_frames():
                    self._send_unit(unit, now_s, is_frame)
            else:
                self._send_unit(data, now_s, False)
        return self.poll(now_s)

    def end(self, now_s: float) -> bytes:
        """End of stream: let an incomplete trailing frame through as plain bytes."""
        if self._partial:
            unit, self._partial = bytes(self._partial), bytearray()
            self._send_unit(unit, now_s, False)
        return self.poll(now_s)

    def poll(self, now_s: float) -> bytes:
        """Return the held bytes whose arrival time is ``<= now_s``."""
        out = bytearray()
        while self._held and self._held[0][0] <= now_s:
            out += self._held.popleft()[1]
        self._count.add("bytes_out", len(out))
        return bytes(out)

    # -- internals ---------------------------------------------------------------------

    def _cut(self, data: bytes, now_s: float) -> bytes:
        """Apply the disconnect triggers; bytes after the cut are lost."""
        spec = self.spec
        if not self.disconnected and spec.disconnect_at_s is not None:
            assert self._start_s is not None
            if now_s - self._start_s >= spec.disconnect_at_s:
                self._die(now_s)
        if not self.disconnected and spec.disconnect_after is not None:
            room = spec.disconnect_after - self._fed
            if len(data) >= room:
                self._count.add("bytes_cut", len(data) - room)
                self._fed += room
                self.disconnected = True
                return data[:room]
        if self.disconnected:
            self._count.add("bytes_cut", len(data))
            return b""
        self._fed += len(data)
        return data

    def _die(self, now_s: float) -> None:
        """Bytes still in flight (not due by ``now_s``) are lost with the cable."""
        arrived = deque(item for item in self._held if item[0] <= now_s)
        self._count.add("bytes_cut", sum(len(d) for due, d in self._held if due > now_s))
        self._held = arrived
        self.disconnected = True

    def _split_frames(self) -> list[tuple[bytes, bool]]:
        """Cut complete MAVLink frames (and bytes between frames) off the partial buffer."""
        units: list[tuple[bytes, bool]] = []
        buf = self._partial
        pos = 0
        while pos < len(buf):
            stx = buf[pos]
            if stx in (MAVLINK2_STX, MAVLINK1_STX):
                if len(buf) - pos < 3:
                    break
                if stx == MAVLINK2_STX:
                    total = buf[pos + 1] + 12 + (13 if buf[pos + 2] & _SIGNED_FLAG else 0)
                else:
                    total = buf[pos + 1] + 8
                if len(buf) - pos < total:
                    break
                units.append((bytes(buf[pos : pos + total]), True))
                pos += total
            else:
                found = (buf.find(MAVLINK2_STX, pos), buf.find(MAVLINK1_STX, pos))
                nxt = [i for i in found if i >= 0]
                end = min(nxt) if nxt else len(buf)
                units.append((bytes(buf[pos:end]), False))
                pos = end
        del buf[:pos]
        return units

    def _send_unit(self, unit: bytes, now_s: float, is_frame: bool) -> None:
        spec = self.spec
        u_drop, u_dup, u_delay = self._unit_rng.random(3)
        damaged = self._byte_faults(unit)
        if is_frame:
            self._count.add("frames_seen", 1)
            if u_drop < spec.frame_drop:
                self._count.add("frames_dropped", 1)
                return
        if not damaged:
            return
        copies = 1
        if (is_frame or not spec.frame_mode) and u_dup < spec.dup:
            copies = 2
            self._count.add("chunks_duplicated", 1)
        delay_s = max(0.0, spec.delay_ms + spec.jitter_ms * (2.0 * u_delay - 1.0)) / 1000.0
        due = max(now_s + delay_s, self._last_due)  # a serial line keeps the order
        self._last_due = due
        self._held.append((due, damaged * copies))

    def _byte_faults(self, unit: bytes) -> bytes:
        """Lose (drop, burst) and corrupt bytes; four uniform draws per input byte."""
        spec = self.spec
        out = bytearray()
        for start in range(0, len(unit), _BLOCK):
            arr = np.frombuffer(unit, dtype=np.uint8, count=min(_BLOCK, len(unit) - start),
                                offset=start).copy()
            n = arr.size
            u = self._byte_rng.random((n, 4))
            lost = u[:, 0] < spec.drop
            self._count.add("bytes_dropped", np.count_nonzero(lost))
            if spec.burst_rate > 0 or self._burst_left:
                burst = self._burst_mask(u[:, 1] < spec.burst_rate) & ~lost
                self._count.add("bytes_burst_lost", np.count_nonzero(burst))
                lost |= burst
            flip = (u[:, 2] < spec.corrupt) & ~lost
            if flip.any():
                bits = (u[flip, 3] * 8).astype(np.uint8)
                arr[flip] ^= np.left_shift(np.uint8(1), bits).astype(np.uint8)
                self._count.add("bytes_corrupted", np.count_nonzero(flip))
            out += arr[~lost].tobytes()
        return bytes(out)

    def _burst_mask(self, starts: np.ndarray) -> np.ndarray:
        """Bytes lost to bursts in this block; a burst may run on into the next block."""
        n = starts.size
        mask = np.zeros(n, dtype=bool)
        free_from = min(self._burst_left, n)
        mask[:free_from] = True
        self._burst_left -= free_from
        for s in np.flatnonzero(starts):
            if s < free_from:
                continue
            end = int(s) + self.spec.burst_len
            mask[s : min(end, n)] = True
            free_from = end
            self._burst_left = max(0, end - n)
        return mask


class WireFaults:
    """A ``SessionPair`` fault hook ``(direction, data, now_s) -> bytes``: one injector
    for ``"up"`` (ground -> agent) and one for ``"down"``, with their own seeds."""

    def __init__(self, spec: FaultSpec | str) -> None:
        self.spec = parse_faults(spec) if isinstance(spec, str) else spec
        self.up = FaultInjector(self.spec, stream=TX_STREAM)
        self.down = FaultInjector(self.spec, stream=RX_STREAM)

    def __call__(self, direction: str, data: bytes, now_s: float) -> bytes:
        return (self.up if direction == "up" else self.down).feed(data, now_s)
