"""Live telemetry sinks for ``connect``: a rich view, a Rerun stream, a MAVProxy-style tlog.

Each sink takes session events; none of them talks to the port.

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
"""

from __future__ import annotations

import math
import struct
import time
from pathlib import Path
from typing import Any, BinaryIO

from rich.table import Table

from ada_ground.link.events import Event, FrameReceived, HeartbeatReceived, TelemetryReceived
from ada_ground.link.session import Session

EXPERIMENT = "live"
TIMELINE = "agent_time"
RERUN_SIGNALS: dict[str, str] = {  # snapshot key -> quantity (entity path part)
    "z_m": "depth/{c}/{t}/z_m", "z_d_m": "depth/{c}/{t}/z_d_m", "error_m": "error/{c}/{t}",
    "gamma_deg": "membrane/{c}/{t}", "alpha_cmd_deg": "membrane_cmd/{c}/{t}",
    "d_hat_n_s": "dhat/{c}/{t}", "sigma_m_s2": "sigma/{c}/{t}",
    "pressure_pa": "pressure/{c}/{t}", "temperature_c": "temperature/{c}/{t}",
}
ROWS: tuple[tuple[str, str, str, str], ...] = (  # label, key, unit, format
    ("depth z", "z_m", "m", ".4f"), ("setpoint z_d", "z_d_m", "m", ".4f"),
    ("error z - z_d", "error_m", "m", "+.4f"), ("velocity zdot", "zdot_m_s", "m/s", "+.4f"),
    ("sigma", "sigma_m_s2", "m/s^2", "+.4f"), ("d_hat", "d_hat_n_s", "N/s", "+.5f"),
    ("membrane cmd alpha", "alpha_cmd_deg", "deg", "+.2f"),
    ("membrane actual gamma", "gamma_deg", "deg", "+.2f"),
    ("pressure", "pressure_pa", "Pa", ".0f"), ("temperature", "temperature_c", "degC", ".2f"),
    ("agent time", "t_s", "s", ".1f"),
)


def snapshot(session: Session) -> dict[str, float]:
    """The session's telemetry plus the derived error z - z_d."""
    snap = dict(session.telemetry)
    if "z_m" in snap and "z_d_m" in snap:
        snap["error_m"] = snap["z_m"] - snap["z_d_m"]
    return snap


def render(session: Session, port: str, started_s: float) -> Table:
    """The live table: identity, dive state, signals, link statistics."""
    t = Table(title=f"ADA on {port}", box=None, pad_edge=False, show_header=False)
    t.add_column(style="bold")
    t.add_column(justify="right")
    t.add_column()
    ident = session.identity
    t.add_row("firmware", ident.version_text if ident else "?", "")
    state = session.state.name.lower() if session.state is not None else "?"
    t.add_row("dive state", state + (" (armed)" if session.armed else ""), "")
    snap = snapshot(session)
    for label, key, unit, fmt in ROWS:
        v = snap.get(key)
        t.add_row(label, "-" if v is None or math.isnan(v) else format(v, fmt), unit)
    st = session.stats
    up_s = max(time.monotonic() - started_s, 1e-6)
    t.add_row("link", f"{st.frames_received} frames", f"{st.bytes_received / up_s:.0f} B/s")
    t.add_row("errors", f"{st.crc_errors} CRC, {st.seq_gaps} gaps",
              f"{st.frames_lost} lost, {st.junk_bytes} junk bytes")
    t.add_row("retries", f"{session.retries}", "requests sent again")
    t.add_row("signing", "on" if session.signing else "off",
              f"{st.bad_signatures} bad, {st.unsigned_rejected} unsigned refused"
              if session.signing else "")
    return t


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


class RerunSink:
    """Streams telemetry into a Rerun recording (spawned viewer, or a file in tests)."""

    def __init__(self, rec: Any, session: Session, trial: str, controller: str) -> None:
        import rerun as rr

        self.rr = rr
        self.rec = rec
        self.session = session
        self.paths = {k: f"/{EXPERIMENT}/" + p.format(c=_safe(controller), t=_safe(trial))
                      for k, p in RERUN_SIGNALS.items()}
        self.state_path = f"/{EXPERIMENT}/state/{_safe(controller)}/{_safe(trial)}"
        self.logged = 0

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
        if "z_m" in keys or "z_d_m" in keys:
            keys.add("error_m")
        for key in keys:
            p = self.paths.get(key)
            v = snap.get(key)
            if p is not None and v is not None and math.isfinite(v):
                self.rec.log(p, rr.Scalars(v))
                self.logged += 1


def _safe(part: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in part) or "_"
