"""Run an agent endpoint in real time (x speed) in a thread, behind a paced byte pipe.

The adapter between the sans-I/O responder and anything with a clock: ``sim://``
(the pyserial handler) and ``sim serve`` (TCP, pty). The agent runs 40 loops per
second of agent time, ``speed`` agent seconds per wall second. Bytes in both
directions move at ``baud / 10`` bytes per wall second (8N1), through a token bucket
the size of a small UART buffer; ``baud = 0`` moves them at once, or, for an endpoint
whose port is USB serial (``usb_serial``), as fast as the host reads them up to USB full
speed's bulk limit: the agent is asked for more only while less than ``USB_HIGH_WATER``
bytes wait for the host, and at most ``USB_BYTES_S`` per second.
"""

from __future__ import annotations

import threading
import time
from collections import deque

from ada_ground.ports.endpoints import AgentEndpoint
from firmware_protocol.wire import BITS_PER_BYTE

TICK_S = 0.002  # wall-clock granularity of the pump
LOOKAHEAD_S = 0.01  # the agent hands the UART more bytes when it is this close to idle
MAX_CHUNK = 300  # bytes handed to the UART at once (any one MAVLink 2 frame fits)
MAX_STEPS_PER_TICK = 400  # if the host is too slow for ``speed``, agent time lags
USB_HIGH_WATER = 64 * 1024  # USB flow control: bytes waiting for the host before it stalls
USB_BYTES_S = 19 * 64 * 1000  # USB 1.1 full speed: 19 bulk packets of 64 B per 1 ms frame
USB_CHUNK = 16 * 1024  # most bytes asked of a USB endpoint at once


class _Wire:
    """One direction of an 8N1 line: bytes come out ``rate`` per second, in order, each
    byte at the moment its stop bit would arrive (rate 0: at once)."""

    def __init__(self, rate_bytes_s: float) -> None:
        self.rate = rate_bytes_s
        self.free_s = 0.0  # when the line is idle again
        self._q: deque[list] = deque()  # [start_s, data, delivered]

    def idle_in(self, now: float) -> float:
        """Seconds until everything put so far has arrived."""
        return max(0.0, self.free_s - now)

    def put(self, data: bytes, now: float) -> None:
        start = max(now, self.free_s)
        self._q.append([start, data, 0])
        self.free_s = start + (len(data) / self.rate if self.rate else 0.0)

    def take(self, now: float) -> bytes:
        out = bytearray()
        while self._q:
            item = self._q[0]
            start, data, done = item
            n = len(data) if not self.rate else min(len(data), int((now - start) * self.rate))
            if n > done:
                out += data[done:n]
                item[2] = n
            if n < len(data):
                break
            self._q.popleft()
        return bytes(out)


class AgentRunner:
    """An agent endpoint stepped in a background thread; the host side reads and writes bytes."""

    def __init__(self, responder: AgentEndpoint, *, speed: float = 1.0, baud: int = 115200) -> None:
        if speed <= 0:
            raise ValueError(f"speed must be > 0, not {speed!r}")
        self.responder = responder
        self.speed = speed
        self.baud = baud
        rate = baud / BITS_PER_BYTE if baud else 0.0
        self._down = _Wire(rate)
        self._up = _Wire(rate)
        self._lock = threading.Condition()
        self._to_host = bytearray()
        self._to_agent = bytearray()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.error: BaseException | None = None
        self.bytes_down = 0
        self.bytes_up = 0
        self.flow_control = not baud and bool(getattr(responder, "usb_serial", False))
        self._usb_credit = 0.0  # bytes the USB link may carry now (token bucket)
        self._usb_at = 0.0

    # --- lifecycle
    def start(self) -> AgentRunner:
        """Start the thread (returns self)."""
        self._thread = threading.Thread(target=self._run, name="ada-sim-agent", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop the thread and wake any reader."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        with self._lock:
            self._lock.notify_all()

    @property
    def running(self) -> bool:
        """True while the agent thread runs."""
        return self._thread is not None and self._thread.is_alive() and not self._stop.is_set()

    # --- host side
    def write(self, data: bytes) -> None:
        """Bytes from the host towards the agent."""
        with self._lock:
            self._to_agent += data

    def read(self, size: int, timeout_s: float | None) -> bytes:
        """Up to ``size`` bytes for the host; waits up to ``timeout_s`` for the first
        (None: until ``size`` bytes are there, 0: no waiting)."""
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        with self._lock:
            while True:
                have = len(self._to_host)
                if have >= size or (have and timeout_s is not None) or not self.running:
                    break
                if deadline is not None:
                    left = deadline - time.monotonic()
                    if left <= 0:
                        break
                    self._lock.wait(left)
                else:
                    self._lock.wait(0.1)
            out = bytes(self._to_host[:size])
            del self._to_host[:size]
            return out

    @property
    def in_waiting(self) -> int:
        """Bytes the host can read now."""
        with self._lock:
            return len(self._to_host)

    def reset_input(self) -> None:
        """Drop what the host has not read."""
        with self._lock:
            self._to_host.clear()

    # --- agent thread
    def _run(self) -> None:
        try:
            self._loop()
        except BaseException as exc:  # reported to the host side, never silently lost
            self.error = exc
        finally:
            self._stop.set()
            with self._lock:
                self._lock.notify_all()

    def _loop(self) -> None:
        r = self.responder
        dt = r.dt_s
        t0 = time.monotonic()
        steps = 0
        while not self._stop.is_set():
            now = time.monotonic()
            # host -> agent
            with self._lock:
                written = bytes(self._to_agent)
                self._to_agent.clear()
            if written:
                self._up.put(written, now)
            up = self._up.take(now)
            if up:
                self.bytes_up += len(up)
                r.receive_data(up)
            # agent -> host (before stepping: the first step may compile the kernels)
            r.tick(now)
            if not self._down.rate:
                chunk = self._usb_chunk(now) if self.flow_control else r.data_to_send()
                if chunk:
                    self._down.put(chunk, now)
            while self._down.rate and self._down.idle_in(now) < LOOKAHEAD_S:
                chunk = r.data_to_send(MAX_CHUNK)  # the UART buffer is nearly empty
                if not chunk:
                    break
                self._down.put(chunk, now)
            down = self._down.take(now)
            if down:
                self.bytes_down += len(down)
                with self._lock:
                    self._to_host += down
                    self._lock.notify_all()
            # agent loops due by now
            due = int((now - t0) * self.speed / dt) - steps
            for _ in range(min(due, MAX_STEPS_PER_TICK)):
                r.step()
            steps += max(0, due) if due <= MAX_STEPS_PER_TICK else MAX_STEPS_PER_TICK
            if due > MAX_STEPS_PER_TICK:  # fall behind instead of spiralling
                t0 += (due - MAX_STEPS_PER_TICK) * dt / self.speed
            time.sleep(TICK_S)


    def _usb_chunk(self, now: float) -> bytes:
        """USB flow control: more bytes only while the host keeps up, at most at the
        bus's rate."""
        self._usb_credit = min(self._usb_credit + (now - self._usb_at) * USB_BYTES_S,
                               float(USB_CHUNK))
        self._usb_at = now
        with self._lock:
            waiting = len(self._to_host)
        if waiting >= USB_HIGH_WATER or self._usb_credit < 1:
            return b""
        chunk = self.responder.data_to_send(int(self._usb_credit))
        self._usb_credit -= len(chunk)
        return chunk

