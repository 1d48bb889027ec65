"""Live telemetry sinks for ``connect``: a terminal view, a Rerun stream, a MAVProxy tlog.

Each sink takes session events; none of them talks to the port. What was buffered
before the view opened (a pty holds seconds of old telemetry) is read by
:func:`skip_backlog` before any sink is attached, so every sink starts live.

Rerun entity paths follow analysis/rerun_writer.py with experiment ``live``
(``/live/<quantity>/<controller>/<trial>``), on the timeline ``agent_time`` (seconds
since the agent booted; the analysis' ``dive_time`` starts at each dive)::

    /live/depth/<ctl>/<trial>/z_m       depth [m, down]
    /live/depth/<ctl>/<trial>/z_d_m     setpoint [m]
    /live/error/<ctl>/<trial>           z - z_d [m]
    /live/membrane/<ctl>/<trial>        gamma, actual gear angle [deg]
    /live/membrane_cmd/<ctl>/<trial>    alpha, commanded angle [deg]
    /live/dhat/<ctl>/<trial>            d_hat [N/s]
    /live/sigma/<ctl>/<trial>           sigma [m/s^2]
    /live/pressure/<ctl>/<trial>        [Pa]
    /live/temperature/<ctl>/<trial>     [degC]
    /live/state/<ctl>/<trial>           DiveState (0 idle .. 4 surfaced)
    /live/link_rate/<ctl>/<trial>       received bytes per second (2 s windows), once a second
    /live/link_errors/<ctl>/<trial>/lost    frames lost (sequence gaps), cumulative
    /live/link_errors/<ctl>/<trial>/crc     CRC errors, cumulative
"""

from __future__ import annotations

import math
import struct
import time
from collections import deque
from pathlib import Path
from typing import Any, BinaryIO

from rich.console import Group
from rich.table import Table
from rich.text import Text

from ada_ground.link.events import Event, FrameReceived, HeartbeatReceived, TelemetryReceived
from ada_ground.link.session import Session
from firmware_protocol.dive import MEANING

EXPERIMENT = "live"
TIMELINE = "agent_time"
RERUN_SIGNALS: dict[str, str] = {  # snapshot key -> quantity (entity path part)
    "z_m": "depth/{c}/{t}/z_m", "z_d_m": "depth/{c}/{t}/z_d_m", "error_m": "error/{c}/{t}",
    "gamma_deg": "membrane/{c}/{t}", "alpha_cmd_deg": "membrane_cmd/{c}/{t}",
    "d_hat_n_s": "dhat/{c}/{t}", "sigma_m_s2": "sigma/{c}/{t}",
    "pressure_pa": "pressure/{c}/{t}", "temperature_c": "temperature/{c}/{t}",
}
SERIES = {  # snapshot key -> (series name with unit, colour)
    "z_m": ("depth z [m]", (70, 150, 230)), "z_d_m": ("setpoint z_d [m]", (220, 220, 220)),
    "error_m": ("z - z_d [m]", (70, 150, 230)), "gamma_deg": ("gamma [deg]", (240, 160, 60)),
    "alpha_cmd_deg": ("alpha cmd [deg]", (240, 200, 120)),
    "d_hat_n_s": ("d_hat [N/s]", (120, 220, 120)), "sigma_m_s2": ("sigma [m/s^2]", (200, 120, 230))}
ROWS: tuple[tuple[str, str, str, str], ...] = (  # label, key, unit, format
    ("depth z", "z_m", "m", ".4f"), ("setpoint z_d", "z_d_m", "m", ".4f"),
    ("error z - z_d", "error_m", "m", "+.4f"), ("velocity zdot", "zdot_m_s", "m/s", "+.4f"),
    ("sigma", "sigma_m_s2", "m/s^2", "+.4f"), ("d_hat", "d_hat_n_s", "N/s", "+.2e"),
    ("membrane cmd alpha", "alpha_cmd_deg", "deg", "+.2f"),
    ("membrane actual gamma", "gamma_deg", "deg", "+.2f"),
    ("pressure", "pressure_pa", "Pa", ".0f"), ("temperature", "temperature_c", "degC", ".2f"),
    ("agent time", "t_s", "s", ".1f"),
)
SPARK_KEYS = ("error_m", "zdot_m_s", "sigma_m_s2", "d_hat_n_s", "alpha_cmd_deg", "gamma_deg")
BLOCKS = "▁▂▃▄▅▆▇█"
SPARK_WIDTH = 30  # characters: one per second of the 30 s window
CAUGHT_UP_BYTES = 512  # less than this waiting after a read: the reader has caught up


def snapshot(session: Session) -> dict[str, float]:
    """The session's telemetry plus the derived error z - z_d."""
    snap = dict(session.telemetry)
    if "z_m" in snap and "z_d_m" in snap:
        snap["error_m"] = snap["z_m"] - snap["z_d_m"]
    return snap


def skip_backlog(link: Any, max_s: float = 20.0, quiet_reads: int = 3) -> int:
    """Read what the port and the agent side buffered before the view opened, with no
    sink attached; returns the bytes skipped. Done when ``quiet_reads`` reads in a row
    find less than CAUGHT_UP_BYTES waiting (the stream arrives at its own pace)."""
    start = link.session.stats.bytes_received
    deadline = time.monotonic() + max_s
    quiet = 0
    while quiet < quiet_reads and time.monotonic() < deadline:
        quiet = quiet + 1 if link.port.in_waiting < CAUGHT_UP_BYTES else 0
        link.pump()
    return link.session.stats.bytes_received - start


class History:
    """The last ``window_s`` of agent time of each signal (for sparklines and the strip)."""

    def __init__(self, window_s: float = 30.0) -> None:
        self.window_s = window_s
        self.t: deque[float] = deque()
        self.values: deque[dict[str, float]] = deque()

    def __call__(self, event: Event, session: Session | None = None) -> None:
        if isinstance(event, TelemetryReceived) and session is not None:
            self.add(snapshot(session))

    def add(self, snap: dict[str, float]) -> None:
        """Append one snapshot (needs ``t_s``); drop what is older than the window."""
        t = snap.get("t_s")
        if t is None or not math.isfinite(t):
            return
        if self.t and t < self.t[-1]:  # the agent rebooted: start again
            self.t.clear()
            self.values.clear()
        self.t.append(t)
        self.values.append(snap)
        while self.t and self.t[0] < t - self.window_s:
            self.t.popleft()
            self.values.popleft()

    def series(self, key: str) -> list[float]:
        """The finite values of ``key`` in the window, oldest first."""
        return [v[key] for v in self.values if key in v and math.isfinite(v[key])]

    def binned(self, key: str, width: int) -> list[float | None]:
        """``width`` time bins across the window: the last value in each (None if empty)."""
        out: list[float | None] = [None] * width
        if not self.t:
            return out
        t_end = self.t[-1]
        for t, v in zip(self.t, self.values, strict=True):
            x = v.get(key)
            if x is None or not math.isfinite(x):
                continue
            i = int((t - (t_end - self.window_s)) / self.window_s * (width - 1))
            if 0 <= i < width:
                out[i] = x
        return out


def sparkline(values: list[float | None], width: int = 24) -> str:
    """The last ``width`` values as block characters, scaled to their own range (a gap
    repeats the value before it)."""
    v: list[float] = []
    for x in values[-width:]:
        if x is not None:
            v.append(x)
        elif v:
            v.append(v[-1])
    if not v:
        return ""
    lo, hi = min(v), max(v)
    if hi - lo < 1e-12:
        return BLOCKS[3] * len(v)
    return "".join(BLOCKS[min(7, int((x - lo) / (hi - lo) * 7.999))] for x in v)


STRIP_MIN_SPAN_M = 0.06  # the strip spans at least this: at rest, sensor noise stays flat


def depth_strip(history: History, width: int = 48, rows: int = 7) -> Text:
    """Depth (█) and setpoint (─) over the window, the surface at the top, deeper down."""
    z = history.binned("z_m", width)
    zd = history.binned("z_d_m", width)
    seen = [x for x in z + zd if x is not None]
    out = Text()
    if not seen:
        return out.append("(no depth yet)", style="dim")
    lo = min(0.0, min(seen))
    hi = max(max(seen), lo + STRIP_MIN_SPAN_M)

    def row_of(x: float) -> int:
        return min(rows - 1, max(0, int(round((x - lo) / (hi - lo) * (rows - 1)))))

    grid = [[" "] * width for _ in range(rows)]
    for i in range(width):
        if zd[i] is not None:
            grid[row_of(zd[i])][i] = "─"
        if z[i] is not None:
            r = row_of(z[i])
            grid[r][i] = "▓" if grid[r][i] == "─" else "█"
    for r, line in enumerate(grid):
        depth = lo + (hi - lo) * r / (rows - 1)
        out.append(f"{depth:5.2f} m ".replace("-0.00", " 0.00"), style="dim")
        for ch in line:
            out.append(ch, style={"█": "cyan", "─": "white", "▓": "bold cyan"}.get(ch, ""))
        out.append("\n")
    out.append(f"        depth █, setpoint ─ (▓ on it); last {history.window_s:.0f} s",
               style="dim")
    return out


class LinkRate:
    """Received bytes per second over the last ``window_s`` of wall time."""

    def __init__(self, window_s: float = 2.0) -> None:
        self.window_s = window_s
        self.samples: deque[tuple[float, int]] = deque()

    def update(self, now_s: float, bytes_received: int) -> float:
        """Add a reading, return the rate over the window [B/s]."""
        self.samples.append((now_s, bytes_received))
        while len(self.samples) > 2 and self.samples[0][0] < now_s - self.window_s:
            self.samples.popleft()
        (t0, b0), (t1, b1) = self.samples[0], self.samples[-1]
        return (b1 - b0) / (t1 - t0) if t1 > t0 else 0.0


def render(session: Session, port: str, started_s: float, history: History | None = None,
           rate: LinkRate | None = None) -> Table | Group:
    """The live table (identity, dive state, signals with sparklines, link statistics)
    and, with a history, the depth-vs-setpoint strip below it."""
    t = Table(title=f"ADA on {port}", box=None, pad_edge=False, show_header=False)
    t.add_column(style="bold")
    t.add_column(justify="right")
    t.add_column()
    t.add_column(style="cyan")
    ident = session.identity
    t.add_row("firmware", ident.version_text if ident else "?", "", "")
    state = session.state.name.lower() if session.state is not None else "?"
    meaning = MEANING.get(session.state, "") if session.state is not None else ""
    t.add_row("dive state", state + (" (armed)" if session.armed else ""), "", meaning)
    snap = snapshot(session)
    for label, key, unit, fmt in ROWS:
        v = snap.get(key)
        spark = (sparkline(history.binned(key, SPARK_WIDTH), SPARK_WIDTH)
                 if history and key in SPARK_KEYS else "")
        t.add_row(label, "-" if v is None or math.isnan(v) else format(v, fmt), unit, spark)
    st = session.stats
    now = time.monotonic()
    bps = rate.update(now, st.bytes_received) if rate is not None \
        else st.bytes_received / max(now - started_s, 1e-6)
    t.add_row("link", f"{st.frames_received} frames", f"{bps:.0f} B/s", "")
    t.add_row("errors", f"{st.crc_errors} CRC, {st.seq_gaps} gaps",
              f"{st.frames_lost} lost, {st.junk_bytes} junk bytes", "")
    t.add_row("retries", f"{session.retries}", "requests sent again", "")
    t.add_row("signing", "on" if session.signing else "off",
              f"{st.bad_signatures} bad, {st.unsigned_rejected} unsigned refused"
              if session.signing else "", "")
    if history is None:
        return t
    return Group(t, Text(""), depth_strip(history))


class TlogWriter:
    """Raw frames as MAVProxy writes a .tlog: 8-byte big-endian µs UNIX time, then the frame."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._f: BinaryIO = open(self.path, "wb")  # noqa: SIM115 (closed in close())
        self.frames = 0

    def __call__(self, event: Event) -> None:
        if isinstance(event, FrameReceived):
            self._f.write(struct.pack(">Q", int(time.time() * 1e6)) + event.data)
            self.frames += 1

    def close(self) -> None:
        """Flush and close the file."""
        self._f.close()


def live_blueprint(window_s: float = 90.0) -> Any:
    """The Rerun layout for watching a dive: depth and setpoint on top; error, angles;
    σ, d̂; dive state and link statistics. Every plot scrolls over the last ``window_s``
    of agent time, following the newest data."""
    import rerun.blueprint as rrb

    start = rrb.TimeRangeBoundary.cursor_relative(seconds=-window_s)
    end = rrb.TimeRangeBoundary.cursor_relative(seconds=2.0)
    window = rrb.VisibleTimeRange(TIMELINE, start=start, end=end)  # the data shown
    axis = rrb.TimeAxis(view_range=rrb.TimeRange(start=start, end=end))  # the x axis
    legend = rrb.PlotLegend(corner=rrb.Corner2D.LeftTop)

    def plot(origin: str, name: str, contents: str | list[str] = "$origin/**") -> Any:
        return rrb.TimeSeriesView(origin=f"/{EXPERIMENT}/{origin}", contents=contents,
                                  name=name, time_ranges=window, axis_x=axis,
                                  plot_legend=legend)

    return rrb.Blueprint(
        rrb.Vertical(
            plot("depth", "depth z and setpoint z_d [m] (positive down)"),
            rrb.Horizontal(plot("error", "tracking error z - z_d [m]"),
                           plot("membrane", "membrane angle gamma [deg]"),
                           plot("membrane_cmd", "commanded angle alpha [deg]")),
            rrb.Horizontal(plot("sigma", "sliding variable sigma [m/s^2] (eq. 7)"),
                           plot("dhat", "d_hat [N/s] (eq. 6)")),
            rrb.Horizontal(plot("state", "dive state (0 idle, 1 armed, 2 diving, "
                                "3 ascending, 4 surfaced)"),
                           plot("link_rate", "link: received [B/s]"),
                           plot("link_errors", "link: frames lost, CRC errors (cumulative)")),
            row_shares=[3, 2, 2, 1.4]),
        rrb.TimePanel(state="collapsed", timeline=TIMELINE, play_state="following"),
        collapse_panels=True)


class RerunSink:
    """Streams telemetry into a Rerun recording (a spawned viewer, or a file in tests)."""

    def __init__(self, rec: Any, session: Session, trial: str, controller: str) -> None:
        import rerun as rr

        self.rr = rr
        self.rec = rec
        self.session = session
        c, t = _safe(controller), _safe(trial)
        self.paths = {k: f"/{EXPERIMENT}/" + p.format(c=c, t=t) for k, p in RERUN_SIGNALS.items()}
        self.state_path = f"/{EXPERIMENT}/state/{c}/{t}"
        self.link_paths = (f"/{EXPERIMENT}/link_rate/{c}/{t}",
                           f"/{EXPERIMENT}/link_errors/{c}/{t}")
        self.logged = 0
        self._rate = LinkRate()
        self._next_link_s = 0.0
        for key, (name, rgb) in SERIES.items():
            self.rec.log(self.paths[key], rr.SeriesLines(names=[name], colors=[rgb]),
                         static=True)
        for path, name in ((self.link_paths[0], "received [B/s]"),
                           (f"{self.link_paths[1]}/lost", "frames lost"),
                           (f"{self.link_paths[1]}/crc", "CRC errors"),
                           (self.state_path, "dive state")):
            self.rec.log(path, rr.SeriesLines(names=[name]), static=True)

    def __call__(self, event: Event) -> None:
        rr = self.rr
        if isinstance(event, HeartbeatReceived) and event.state is not None:
            self.rec.log(self.state_path, rr.Scalars(float(event.state)))
            return
        if not isinstance(event, TelemetryReceived):
            return
        snap = snapshot(self.session)
        if "t_s" in snap:
            self.rec.set_time(TIMELINE, duration=snap["t_s"])
        keys = {s.key for s in event.samples}
        if "z_d_m" in keys:  # Z_D follows the set's depth: z - z_d of one set, once
            keys.add("error_m")
        for key in keys:
            p = self.paths.get(key)
            v = snap.get(key)
            if p is not None and v is not None and math.isfinite(v):
                self.rec.log(p, rr.Scalars(v))
                self.logged += 1
        self._link(time.monotonic())

    def _link(self, now_s: float) -> None:
        """Link statistics, once a second."""
        st = self.session.stats
        bps = self._rate.update(now_s, st.bytes_received)
        if now_s < self._next_link_s:
            return
        self._next_link_s = now_s + 1.0
        rr = self.rr
        rate_path, errors_path = self.link_paths
        self.rec.log(rate_path, rr.Scalars(bps))
        self.rec.log(f"{errors_path}/lost", rr.Scalars(float(st.frames_lost)))
        self.rec.log(f"{errors_path}/crc", rr.Scalars(float(st.crc_errors)))


def _safe(part: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in part) or "_"
