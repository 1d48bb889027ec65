"""A pyserial port put through the fault model (:mod:`ada_ground.link.faultspec`).

``open_port`` takes the ``faults=SPEC`` query item off any URL (``sim://?x=1&faults=...``,
``loop://?faults=...``, a device path) and opens the rest with ``serial.serial_for_url``,
as pyserial's ``spy://`` takes its options off the port it wraps::

    port = FaultySerial(serial.serial_for_url("loop://"), spec)   # wraps any SerialBase
    port = open_port("loop://?faults=corrupt=0.01,seed=3", timeout=1)
    port = open_port("/dev/ttyUSB0", faults="drop=0.001", baudrate=57600)
    port.rx_stats, port.tx_stats

The wrapper owns the inner port: it closes it on ``close()`` and drives it with a short
read timeout. Delayed outgoing bytes leave when the wrapper is next used (read, write,
in_waiting, flush).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import serial

from ada_ground.errors import FaultSpecError
from ada_ground.link.faults import RX_STREAM, TX_STREAM, FaultInjector, FaultStats
from ada_ground.link.faultspec import FaultSpec, format_value, parse_faults


class LinkDisconnected(serial.SerialException):
    """The faulty link has died (``disconnect_after`` / ``disconnect_at_s``)."""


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
                self._dead = f"disconnect_at_s={format_value(self.spec.disconnect_at_s)}"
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
