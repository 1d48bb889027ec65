"""Faulty links: a seeded fault model any pyserial port (or byte stream) can be put through.

The fault model (one :class:`FaultSpec`, written as a compact string)::

    corrupt=0.01,drop=0.001,burst=0.001:20,dup=0.01,frame_drop=0.05,
    delay_ms=20,jitter_ms=5,disconnect_after=5000,seed=3

=================  =========================================================  ==============
key                meaning                                                    allowed
=================  =========================================================  ==============
corrupt            P(one random bit of a byte is flipped), per byte           [0, 1]
drop               P(a byte is lost), per byte                                [0, 1]
burst=RATE:LEN     P(a burst of LEN lost bytes starts here), per byte         [0, 1] : [1, 10**6]
dup                P(a chunk, or in frame mode a frame, arrives twice)        [0, 1]
frame_drop         P(a whole MAVLink frame is lost), per frame (frame mode)   [0, 1]
frames             1 = frame-aware mode (implied by frame_drop > 0)           0 or 1
delay_ms           latency of every chunk / frame, ms                         [0, 600000]
jitter_ms          latency varies uniformly by ±jitter_ms (order is kept)     [0, 600000]
disconnect_after   the link dies after this many bytes (both directions)      [0, 2**63)
disconnect_at_s    the link dies this many seconds after it opened            [0, 10**9]
seed               makes a run replayable; the two directions get own seeds   [0, 2**63)
=================  =========================================================  ==============

Byte faults are applied in this order: lost (drop, burst), then corrupted. Byte-level
draws are made per input byte, so the byte faults do not depend on how the stream was
split into chunks. In frame mode the clean sender stream is cut into MAVLink frames
(v2: 0xFD, ``len + 12`` bytes, ``+ 13`` if signed; v1: 0xFE, ``len + 8``) and each frame
is dropped, duplicated and delayed whole, so ``frame_drop=0.05`` loses exactly whole frames.

API::

    spec = parse_faults("corrupt=0.01,frame_drop=0.05,seed=3")   # FaultSpecError on bad input
    str(spec)                                                     # the compact string again

    inj = FaultInjector(spec)              # sans-I/O, one direction
    out = inj.feed(data, now_s)            # bytes that have arrived by now_s
    out += inj.poll(later_s)               # delayed bytes as their time comes
    inj.next_due_s, inj.disconnected, inj.stats  # disconnect_at_s counts from the first feed

    pair = SessionPair(ground, agent, fault=WireFaults(spec))   # the in-memory wire
    port = FaultySerial(serial.serial_for_url("loop://"), spec)   # wraps any SerialBase
    port = open_port("loop://?faults=corrupt=0.01,seed=3", timeout=1)
    port = open_port("/dev/ttyUSB0", faults="drop=0.001", baudrate=57600)
    port.rx_stats, port.tx_stats

``open_port`` takes the ``faults=`` query item off any URL (``sim://?x=1&faults=...``,
``loop://?faults=...``, a device path) and opens the rest with ``serial.serial_for_url``,
as pyserial's ``spy://`` takes its options off the port it wraps. The wrapper owns the
inner port: it closes it on ``close()`` and drives it with a short read timeout.
Delayed outgoing bytes leave when the wrapper is next used (read, write, in_waiting, flush).
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace

import numpy as np
import serial

from ada_ground.errors import FaultSpecError

__all__ = [
    "FaultInjector",
    "FaultSpec",
    "FaultStats",
    "FaultySerial",
    "LinkDisconnected",
    "WireFaults",
    "open_port",
    "parse_faults",
    "split_faults_url",
]

MAVLINK2_STX = 0xFD
MAVLINK1_STX = 0xFE
_SIGNED_FLAG = 0x01
_MAX_BURST = 1_000_000
_MAX_DELAY_MS = 600_000.0
_MAX_INT = 2**63 - 1
_BLOCK = 1 << 16  # bytes per vectorised draw, bounds memory to a few MB per feed
RX_STREAM = 1
TX_STREAM = 2


class LinkDisconnected(serial.SerialException):
    """The faulty link has died (``disconnect_after`` / ``disconnect_at_s``)."""


@dataclass(frozen=True, slots=True)
class FaultSpec:
    """What goes wrong on a link; all rates are probabilities, see the module table."""

    corrupt: float = 0.0
    drop: float = 0.0
    burst_rate: float = 0.0
    burst_len: int = 0
    dup: float = 0.0
    frame_drop: float = 0.0
    frames: bool = False
    delay_ms: float = 0.0
    jitter_ms: float = 0.0
    disconnect_after: int | None = None
    disconnect_at_s: float | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        for key in ("corrupt", "drop", "dup", "frame_drop"):
            _check_float(key, getattr(self, key), 0.0, 1.0)
        _check_float("burst", self.burst_rate, 0.0, 1.0)
        if self.burst_rate > 0:
            _check_int("burst", self.burst_len, 1, _MAX_BURST)
        _check_float("delay_ms", self.delay_ms, 0.0, _MAX_DELAY_MS)
        _check_float("jitter_ms", self.jitter_ms, 0.0, _MAX_DELAY_MS)
        if self.disconnect_after is not None:
            _check_int("disconnect_after", self.disconnect_after, 0, _MAX_INT)
        if self.disconnect_at_s is not None:
            _check_float("disconnect_at_s", self.disconnect_at_s, 0.0, 1e9)
        _check_int("seed", self.seed, 0, _MAX_INT)

    @property
    def frame_mode(self) -> bool:
        """True when the stream is cut into MAVLink frames before faults apply."""
        return self.frames or self.frame_drop > 0

    @property
    def is_clean(self) -> bool:
        """True when nothing would ever go wrong (the wrapper can be skipped)."""
        return (
            self.corrupt == self.drop == self.burst_rate == self.dup == self.frame_drop == 0
            and self.delay_ms == self.jitter_ms == 0
            and self.disconnect_after is None
            and self.disconnect_at_s is None
        )

    def without_disconnect(self) -> FaultSpec:
        """The same spec with both disconnect triggers off."""
        return replace(self, disconnect_after=None, disconnect_at_s=None)

    def __str__(self) -> str:
        parts: list[str] = []
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "burst_len" or value == f.default:
                continue
            if f.name == "burst_rate":
                parts.append(f"burst={_fmt(value)}:{self.burst_len}")
            elif f.name == "frames":
                parts.append("frames=1")
            else:
                parts.append(f"{f.name}={_fmt(value)}")
        return ",".join(parts)


def _fmt(value: float | int) -> str:
    """Shortest text that parses back to ``value`` (``20`` rather than ``20.0``)."""
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    return repr(value)


def _check_float(key: str, value: object, lo: float, hi: float) -> None:
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    if not ok or not math.isfinite(float(value)) or not lo <= value <= hi:  # type: ignore[operator]
        raise FaultSpecError(key, f"{value!r} is not a number in [{_fmt(lo)}, {_fmt(hi)}]")


def _check_int(key: str, value: object, lo: int, hi: int) -> None:
    if not isinstance(value, int) or isinstance(value, bool) or not lo <= value <= hi:
        raise FaultSpecError(key, f"{value!r} is not an integer in [{lo}, {hi}]")


# key -> (kind, allowed range as shown in errors)
_KEYS: dict[str, tuple[str, str]] = {
    "corrupt": ("rate", "a number in [0, 1]"),
    "drop": ("rate", "a number in [0, 1]"),
    "burst": ("burst", f"RATE:LEN with RATE in [0, 1] and LEN an integer in [1, {_MAX_BURST}]"),
    "dup": ("rate", "a number in [0, 1]"),
    "frame_drop": ("rate", "a number in [0, 1]"),
    "frames": ("flag", "0 or 1"),
    "delay_ms": ("ms", f"a number of ms in [0, {int(_MAX_DELAY_MS)}]"),
    "jitter_ms": ("ms", f"a number of ms in [0, {int(_MAX_DELAY_MS)}]"),
    "disconnect_after": ("count", f"an integer number of bytes in [0, {_MAX_INT}]"),
    "disconnect_at_s": ("seconds", "a number of seconds in [0, 1e9]"),
    "seed": ("count", f"an integer in [0, {_MAX_INT}]"),
}


def parse_faults(text: str) -> FaultSpec:
    """Parse ``key=value,...`` (see the module table); ``""`` or ``none`` is a clean link.

    Raises FaultSpecError (a UsageError) naming the bad key and its allowed range.
    """
    text = text.strip()
    if text.lower() in ("", "none"):
        return FaultSpec()
    values: dict[str, object] = {}
    seen: dict[str, str] = {}
    for item in text.split(","):
        key, sep, raw = item.strip().partition("=")
        key = key.strip().lower()
        if key not in _KEYS:
            known = ", ".join(_KEYS)
            raise FaultSpecError(key or item.strip() or "(empty)", f"unknown key (known: {known})")
        kind, allowed = _KEYS[key]
        if not sep or not raw.strip():
            raise FaultSpecError(key, f"needs a value: {key}=<{allowed}>")
        if key in seen:
            raise FaultSpecError(key, "given twice")
        seen[key] = raw.strip()
        bad = FaultSpecError(key, f"{raw.strip()!r} is not {allowed}")
        try:
            if kind == "burst":
                rate, colon, length = raw.partition(":")
                if not colon:
                    raise bad
                values["burst_rate"] = float(rate)
                values["burst_len"] = int(length)
            elif kind == "flag":
                if raw.strip() not in ("0", "1"):
                    raise bad
                values[key] = raw.strip() == "1"
            elif kind == "count":
                values[key] = int(raw)
            else:
                values[key] = float(raw)
        except ValueError:
            raise bad from None
    try:
        return FaultSpec(**values)  # type: ignore[arg-type]
    except FaultSpecError as exc:
        raise FaultSpecError(exc.key, f"{seen[exc.key]!r} is not {_KEYS[exc.key][1]}") from None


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


def split_faults_url(url: str) -> tuple[str, str | None]:
    """Take the ``faults=SPEC`` item off a port URL: ``("loop://", "corrupt=0.01")``."""
    base, sep, query = url.partition("?")
    if not sep:
        return url, None
    spec: str | None = None
    kept: list[str] = []
    for item in query.split("&"):
        if item.startswith("faults="):
            if spec is not None:
                raise FaultSpecError("faults", f"given twice in {url!r}")
            spec = item[len("faults="):]
        else:
            kept.append(item)
    rest = "&".join(kept)
    return (f"{base}?{rest}" if rest else base), spec


class FaultySerial(serial.SerialBase):
    """A pyserial port that puts the wrapped port's traffic through two FaultInjectors.

    ``read``/``write``/``in_waiting``/``timeout``/``close`` behave as pyserial's; when the
    link dies every call raises :class:`LinkDisconnected` (a ``serial.SerialException``).
    """

    def __init__(
        self,
        port: serial.SerialBase,
        spec: FaultSpec | str,
        *,
        clock: Callable[[], float] = time.monotonic,
        poll_s: float = 0.005,
    ) -> None:
        self._inner = port
        self.spec = parse_faults(spec) if isinstance(spec, str) else spec
        self._clock = clock
        self._poll_s = poll_s
        clean = self.spec.without_disconnect()
        self._rx = FaultInjector(clean, stream=RX_STREAM)
        self._tx = FaultInjector(clean, stream=TX_STREAM)
        self._rxbuf = bytearray()
        self._passed = 0
        self._opened_s = 0.0
        self._dead: str | None = None
        super().__init__(
            None, baudrate=port.baudrate, timeout=port.timeout, write_timeout=port.write_timeout
        )
        self._port = port.port
        self.name = self.portstr = port.name
        if port.is_open:
            self._start()

    # -- pyserial interface ------------------------------------------------------------

    def open(self) -> None:
        """Open the wrapped port (if closed) and start the link clock."""
        if self.is_open:
            raise serial.SerialException("Port is already open.")
        if not self._inner.is_open:
            self._inner.open()
        self._start()

    def close(self) -> None:
        """Close the wrapped port; held bytes are lost."""
        if self.is_open:
            self.is_open = False
            self._inner.close()

    @property
    def rx_stats(self) -> FaultStats:
        """Counters of the inbound direction (wrapped port -> caller)."""
        return self._rx.stats

    @property
    def tx_stats(self) -> FaultStats:
        """Counters of the outbound direction (caller -> wrapped port)."""
        return self._tx.stats

    @property
    def in_waiting(self) -> int:
        """Bytes that have arrived and can be read without waiting."""
        self._check()
        self._pump(0.0)
        return len(self._rxbuf)

    def read(self, size: int = 1) -> bytes:
        """Up to ``size`` arrived bytes, waiting at most ``timeout`` (None: for ever)."""
        self._check()
        deadline = serial.Timeout(self._timeout)
        while len(self._rxbuf) < size:
            self._pump(0.0 if deadline.is_non_blocking else self._wait_s(deadline))
            if deadline.expired() or self._dead:
                break
        out = bytes(self._rxbuf[:size])
        del self._rxbuf[:size]
        return out

    def write(self, data: bytes) -> int:  # type: ignore[override]
        """Send ``data`` through the outbound faults; returns ``len(data)``."""
        self._check()
        data = serial.to_bytes(data)
        now = self._clock()
        sent = self._tx.feed(self._budget(data, now), now)
        if sent:
            self._inner.write(sent)
        return len(data)

    def flush(self) -> None:
        """Wait until every held outbound byte has been handed to the wrapped port."""
        self._check()
        while (due := self._tx.next_due_s) is not None and not self._dead:
            time.sleep(max(0.0, due - self._clock()))
            self._pump(0.0)
        self._inner.flush()

    def reset_input_buffer(self) -> None:
        """Forget arrived bytes here and in the wrapped port."""
        self._check()
        self._rxbuf.clear()
        self._inner.reset_input_buffer()

    def reset_output_buffer(self) -> None:
        """Forget bytes queued in the wrapped port."""
        self._check()
        self._inner.reset_output_buffer()

    def cancel_read(self) -> None:
        """Delegate to the wrapped port."""
        self._inner.cancel_read()

    def cancel_write(self) -> None:
        """Delegate to the wrapped port."""
        self._inner.cancel_write()

    def _reconfigure_port(self) -> None:
        if self._inner.is_open and self._inner.baudrate != self._baudrate:
            self._inner.baudrate = self._baudrate
        self._inner.write_timeout = self._write_timeout

    # -- internals ---------------------------------------------------------------------

    def _start(self) -> None:
        self._inner.timeout = self._poll_s
        self._opened_s = self._clock()
        self.is_open = True

    def _check(self) -> None:
        if not self.is_open:
            raise serial.PortNotOpenError()
        if self._dead is None and self.spec.disconnect_at_s is not None:
            if self._clock() - self._opened_s >= self.spec.disconnect_at_s:
                self._dead = f"disconnect_at_s={_fmt(self.spec.disconnect_at_s)}"
        if self._dead is not None:
            raise LinkDisconnected(f"faults: link disconnected ({self._dead})")

    def _budget(self, data: bytes, now: float) -> bytes:
        """Count bytes against ``disconnect_after`` (both directions); cut at the limit."""
        limit = self.spec.disconnect_after
        if limit is None or self._dead:
            return b"" if self._dead else data
        room = limit - self._passed
        if len(data) >= room:
            self._passed = limit
            self._dead = f"disconnect_after={limit} bytes"
            return data[:room]
        self._passed += len(data)
        return data

    def _wait_s(self, deadline: serial.Timeout) -> float:
        return self._poll_s if deadline.is_infinite else max(0.0, deadline.time_left())

    def _pump(self, wait_s: float) -> None:
        """Move due outbound bytes out and inbound bytes in, waiting up to ``wait_s``."""
        now = self._clock()
        sent = self._tx.poll(now)
        if sent:
            self._inner.write(sent)
        data = b""
        waiting = self._inner.in_waiting
        if waiting:
            data = self._inner.read(waiting)
        elif wait_s > 0:
            dues = [d for d in (self._rx.next_due_s, self._tx.next_due_s) if d is not None]
            if dues:
                time.sleep(max(0.0, min(wait_s, self._poll_s, min(dues) - now)))
            else:
                data = self._inner.read(1)  # blocks at most poll_s
                if data and self._inner.in_waiting:
                    data += self._inner.read(self._inner.in_waiting)
            now = self._clock()
        if data:
            self._rxbuf += self._rx.feed(self._budget(data, now), now)
        self._rxbuf += self._rx.poll(now)


def open_port(
    url: str, faults: FaultSpec | str | None = None, **kwargs: object
) -> serial.SerialBase:
    """Open ``url`` with ``serial.serial_for_url``; wrap it in FaultySerial if faults are asked.

    Faults come from ``faults`` or from a ``faults=SPEC`` query item of the URL (not both).
    """
    base, from_url = split_faults_url(url)
    if from_url is not None and faults is not None:
        raise FaultSpecError("faults", "given both in the URL and as an argument")
    spec = faults if faults is not None else from_url
    if isinstance(spec, str):
        spec = parse_faults(spec)
    port = serial.serial_for_url(base, **kwargs)
    if spec is None or spec.is_clean:
        return port
    return FaultySerial(port, spec)
