"""The simulated published ADA as an agent endpoint: ``sim://?build=published`` and
``sim serve --build published``.

The sketch (:mod:`ada_ground.sim.published`) prints; this adapter hands its bytes to a
port, with the line noise a real capture has when asked (:class:`LineNoise`): the host
joining in the middle of the dump, characters corrupted on the cable. Its port is the
Teensy's USB serial (``usb_serial``): with ``baud=0`` the runner moves bytes only as fast
as the host reads them (flow control, as USB does); with a baud rate it is a UART.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from ada_ground.sim.published import PRESS_DEPTH_M, PublishedSketch

BUILD = "published"
NOISE_CHARS = b"0123456789,.-x"  # what a corrupted character turns into


@dataclass(frozen=True, slots=True)
class LineNoise:
    """What the cable and the moment of plugging in do to the capture. Offsets count
    bytes of the dump (0 = the first byte of its first block).

    ``join_bytes``: None, the host hears everything from power-up; N, it joins N bytes
    into the dump and hears nothing before. ``char_error_rate``: probability that a dump
    byte arrives as one of :data:`NOISE_CHARS` (seeded by ``seed``; the same for any
    split of the stream into reads). ``corrupt_at``: dump offset -> the byte that arrives
    there instead (for tests that place one error)."""

    join_bytes: int | None = None
    char_error_rate: float = 0.0
    seed: int = 0
    corrupt_at: Mapping[int, int] = field(default_factory=dict)


class _Corrupter:
    """Seeded positions (geometric gaps) and replacement characters along the dump."""

    def __init__(self, noise: LineNoise) -> None:
        self.rate = noise.char_error_rate
        self.fixed = dict(noise.corrupt_at)
        self._rng = np.random.default_rng([noise.seed, 11])
        self._next = self._gap(0)
        self.corrupted = 0

    def _gap(self, after: int) -> int | None:
        return after + int(self._rng.geometric(self.rate)) - 1 if self.rate > 0 else None

    def apply(self, data: bytes, offset: int) -> bytes:
        end = offset + len(data)
        out: bytearray | None = None
        while self._next is not None and self._next < end:
            out = out if out is not None else bytearray(data)
            if self._next >= offset:
                out[self._next - offset] = NOISE_CHARS[int(self._rng.integers(len(NOISE_CHARS)))]
                self.corrupted += 1
            self._next = self._gap(self._next + 1)
        for pos, byte in self.fixed.items():
            if offset <= pos < end:
                out = out if out is not None else bytearray(data)
                out[pos - offset] = byte
                self.corrupted += 1
        return data if out is None else bytes(out)


class PublishedEndpoint:
    """An agent endpoint (``ports.endpoints.AgentEndpoint``) around a published sketch."""

    build = BUILD
    usb_serial = True  # with baud 0 the runner applies USB flow control

    def __init__(self, sketch: PublishedSketch, noise: LineNoise | None = None) -> None:
        self.sketch = sketch
        self.noise = noise or LineNoise()
        self._corrupter = _Corrupter(self.noise)
        self.bytes_ignored = 0  # what the ground sent: the sketch reads nothing
        self._joined = False

    @property
    def dt_s(self) -> float:
        return self.sketch.dt_s

    @property
    def personality(self) -> str:
        return self.sketch.personality

    @property
    def now_s(self) -> float:
        return self.sketch.now_s

    @property
    def params(self) -> dict[str, float]:
        return self.sketch.params

    def logs(self) -> dict[int, bytes]:
        """None over a link: the sketch only prints its log (see :meth:`ram`)."""
        return {}

    def ram(self) -> tuple[np.ndarray, np.ndarray] | None:
        """What the sketch holds in RAM (the truth a capture is checked against)."""
        return self.sketch.ram()

    def receive_data(self, data: bytes) -> None:
        self.bytes_ignored += len(data)

    def step(self) -> None:
        self.sketch.step()

    def tick(self, now_s: float) -> None:
        """The sketch keeps no link clock."""

    def data_to_send(self, max_bytes: int | None = None) -> bytes:
        """The sketch's next bytes as the host receives them (joined late, corrupted)."""
        if self.noise.join_bytes is not None and not self._joined:
            if not self.sketch.block:
                self.sketch.read()  # printed before the host listened
                return b""
            self.sketch.skip_dump_to(self.noise.join_bytes)
            self._joined = True
        data, offset = self.sketch.read(max_bytes)
        if offset is None:
            return data
        return self._corrupter.apply(data, offset)


def make_published(*, seed: int = 0, press_at_s: float | None = 0.0,
                   press_depth_m: float = PRESS_DEPTH_M,
                   noise: LineNoise | None = None) -> PublishedEndpoint:
    """A freshly powered-up simulated published ADA behind its serial port."""
    sketch = PublishedSketch(seed=seed, press_at_s=press_at_s, press_depth_m=press_depth_m)
    return PublishedEndpoint(sketch, noise)
