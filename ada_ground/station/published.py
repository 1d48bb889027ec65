"""The published firmware at a port: what its bytes say it is doing (``connect``, the capture).

The sketch speaks no MAVLink; its text tells its state (SPEC.md "Serial text dump"):
silent while it waits to be pressed under water, ``dummy`` at 40 Hz while diving,
``up, up, up you go`` at each motor step while surfacing, data lines and ``----------``
while it dumps its RAM log, forever. :class:`SketchMonitor` follows the lines (bytes and
a clock in, a :class:`SketchView` out); :func:`render` draws a view with rich.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from rich.table import Table

from firmware_protocol import textdump

SILENT, DIVING, SURFACING, DUMPING, OTHER = "silent", "diving", "surfacing", "dumping", "other"
WINDOW_S = 1.0  # rates are measured over the last second


@dataclass(frozen=True, slots=True)
class SketchView:
    """What the published firmware's output shows so far."""

    phase: str  # silent, diving, surfacing, dumping, other (text that is none of these)
    bytes: int
    bytes_per_s: float  # over the last second
    dummy_lines: int
    dummy_hz: float  # 'dummy' lines per second over the last second (40 while diving)
    up_lines: int
    data_lines: int
    separators: int
    block_line: int  # data lines since the last separator: how far into the block
    other_lines: int
    elapsed_s: float


class SketchMonitor:
    """Follows the published firmware's lines; ``feed`` bytes with the time they came."""

    def __init__(self, start_s: float) -> None:
        self.start_s = start_s
        self._tail = b""
        self._counts = {"dummy": 0, "up": 0, "data": 0, "separator": 0, "other": 0}
        self._phase = SILENT
        self._block_line = 0
        self._bytes = 0
        self._recent: deque[tuple[float, int, int]] = deque()  # (time, bytes, dummy lines)

    def feed(self, data: bytes, now_s: float) -> None:
        """Bytes read at ``now_s`` (the text after the last LF waits for its end)."""
        self._bytes += len(data)
        pieces = (self._tail + data).split(b"\n")
        self._tail = pieces.pop()[-200:]  # a line longer than this is not the sketch's
        dummies = 0
        for raw in pieces:
            line = raw.decode("latin-1").removesuffix("\r")
            if line == textdump.DUMMY:
                key, phase = "dummy", DIVING
                dummies += 1
            elif line == textdump.UP:
                key, phase = "up", SURFACING
            else:
                kind = textdump.kind_of(line)
                key = kind if kind in ("data", "separator") else "other"
                phase = DUMPING if key != "other" else self._phase
                if key == "separator":
                    self._block_line = 0
                elif key == "data":
                    self._block_line += 1
            self._counts[key] += 1
            self._phase = phase
        if self._phase == SILENT and self._bytes and pieces:
            self._phase = OTHER
        self._recent.append((now_s, len(data), dummies))
        while self._recent and self._recent[0][0] < now_s - WINDOW_S:
            self._recent.popleft()

    def view(self, now_s: float) -> SketchView:
        """The state now."""
        while self._recent and self._recent[0][0] < now_s - WINDOW_S:
            self._recent.popleft()
        span = min(WINDOW_S, max(now_s - self.start_s, 1e-3))
        recent_bytes = sum(b for _, b, _ in self._recent)
        recent_dummy = sum(d for _, _, d in self._recent)
        c = self._counts
        return SketchView(self._phase, self._bytes, recent_bytes / span, c["dummy"],
                          recent_dummy / span, c["up"], c["data"], c["separator"],
                          self._block_line, c["other"], now_s - self.start_s)


_PHASE_TEXT = {
    SILENT: "silent: waiting to be pressed under water (P >= 1050 mbar), or not an ADA",
    DIVING: "diving: prints 'dummy' every 25 ms loop",
    SURFACING: "surfacing: prints 'up, up, up you go' at every motor step",
    DUMPING: "dumping its 40 Hz RAM log, block after block, forever",
    OTHER: "text that is not the published firmware's",
}


def phase_text(phase: str) -> str:
    """One line that says what a phase means."""
    return _PHASE_TEXT[phase]


def render(view: SketchView, port: str, block_lines: int = textdump.BLOCK_LINES) -> Table:
    """The live view of a published ADA (no MAVLink: no telemetry, only its text)."""
    t = Table(title=f"ADA at {port}: the published firmware (serial text, no MAVLink)",
              show_header=False, expand=False)
    t.add_column("what", style="bold")
    t.add_column("value")
    t.add_row("state", phase_text(view.phase))
    if view.dummy_lines:
        t.add_row("dive", f"{view.dummy_lines} 'dummy' lines ({view.dummy_lines * 0.025:.1f} s of "
              f"dive), {view.dummy_hz:.1f} Hz now")
    if view.up_lines:
        t.add_row("surfacing", f"{view.up_lines} motor steps ('up, up, up you go')")
    if view.data_lines or view.separators:
        t.add_row("dump", f"{view.separators} block ends seen; line {view.block_line} of "
                  f"{block_lines} ({100.0 * min(view.block_line, block_lines) / block_lines:.0f} %)"
                  " of the current block")
    if view.other_lines:
        t.add_row("other lines", str(view.other_lines))
    t.add_row("bytes", f"{view.bytes} ({view.bytes_per_s / 1000:.1f} kB/s now)")
    t.add_row("watching", f"{view.elapsed_s:.1f} s")
    if view.phase in (DIVING, SURFACING, DUMPING):
        t.add_row("to record it", f"ada-ground download-logs {port} --out DIR")
    return t
