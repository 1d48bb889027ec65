"""A ground Session over a pyserial port: open, pump bytes, drive ops with wall-clock timeouts.

Every PORT is opened with ``serial.serial_for_url`` (a device, ``socket://``, ``sim://``,
``loop://``...). Timeouts here are wall-clock (``time.monotonic``), so a sped-up
simulator does not break them.
"""

from __future__ import annotations

import errno
import re
import time
from collections.abc import Callable
from typing import Any

import serial

import ada_ground.ports  # noqa: F401  (registers sim://)
from ada_ground.link.events import Event, HeartbeatReceived, IdentityReceived
from ada_ground.link.ops import Op
from ada_ground.link.session import Session
from ada_ground.station.errors import (
    AgentNotAnsweringError,
    LinkError,
    NotMavlinkError,
    PortBusyError,
    PortNotFoundError,
    PortPermissionError,
    PublishedFirmwareError,
)
from firmware_protocol.mavlink import HEARTBEAT_PERIOD_S, signing_timestamp
from firmware_protocol.wire import DEFAULT_BAUD

READ_TIMEOUT_S = 0.01
PRELUDE_BYTES = 256 * 1024  # bytes kept while waiting for a HEARTBEAT (a capture goes on)
_TEXT = bytes(range(0x20, 0x7F)) + b"\r\n\t"
_DUMP_LINE = re.compile(rb"(-?\d+\.\d{6}, -?\d+\.\d{6}|dummy|up, up, up you go|----------)")


_TCP_FORMS = ("tcp:", "tcpout:")  # MAVProxy's TCP client forms
_UNSUPPORTED_FORMS = ("udp:", "udpin:", "udpout:", "udpbcast:", "tcpin:")
_DEVICE_BAUD = re.compile(r"^(?P<device>[^:?]+),(?P<baud>\d+)$")


def pyserial_url(text: str) -> tuple[str, int | None]:
    """A PORT as the user typed it -> (what ``serial.serial_for_url`` opens, the baud rate
    it names or None). Besides pyserial's own forms (a device, ``socket://HOST:PORT``,
    ``sim://...``) MAVProxy's are accepted: ``tcp:HOST:PORT`` / ``tcpout:HOST:PORT`` (as
    ``socket://``) and ``DEVICE,BAUD``. pyserial has no UDP handler and no listening TCP
    one, so ``udp:``/``udpin:``/``udpout:``/``tcpin:`` are refused (LinkError) with the
    form to use instead."""
    for prefix in _TCP_FORMS:
        if text.startswith(prefix):
            address, q, query = text[len(prefix):].partition("?")
            host, sep, port = address.rpartition(":")
            if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
                raise LinkError(text, f"expected {prefix}HOST:PORT with a port number, e.g. "
                                "tcp:127.0.0.1:5760")
            return f"socket://{host}:{port}{q}{query}", None
    if text.startswith(_UNSUPPORTED_FORMS):
        raise LinkError(text, "UDP links and listening TCP ports are not something ada-ground "
                        "opens (pyserial has no handler for them); an ADA is on a serial "
                        "port, `sim serve` listens on TCP: use tcp:HOST:PORT or "
                        "socket://HOST:PORT")
    if text.startswith("socket://"):
        host, sep, port = text[len("socket://"):].partition("?")[0].rpartition(":")
        if not sep or not port.isdigit():
            raise LinkError(text, "expected socket://HOST:PORT with a port number, e.g. "
                            "socket://127.0.0.1:5760")
    m = _DEVICE_BAUD.match(text) if "://" not in text else None
    if m is not None:
        return m["device"], int(m["baud"])
    return text, None


def open_port(url: str, *, baud: int = DEFAULT_BAUD) -> serial.SerialBase:
    """Open the PORT ``url`` (see :func:`pyserial_url`, the one place a PORT text becomes
    a pyserial URL) with ``serial.serial_for_url``; one clear error for a missing,
    forbidden or busy port. A ``faults=SPEC`` query item puts the port behind the
    fault-injecting wire of :mod:`ada_ground.link.faults` (for rehearsals)."""
    from ada_ground.ports.faulty import open_port as open_with_faults

    given = url
    url, named_baud = pyserial_url(url)
    baud = named_baud or baud
    is_device = "://" not in url
    kwargs: dict[str, Any] = {"baudrate": baud, "timeout": READ_TIMEOUT_S,
                              "write_timeout": 5.0}
    if is_device:
        kwargs["exclusive"] = True  # another ground station on the port is 'busy'
    try:
        return open_with_faults(url, **kwargs)
    except ValueError as exc:  # unknown URL scheme, bad baud rate
        raise LinkError(given, str(exc)) from None
    except serial.SerialException as exc:
        raise _port_error(given, exc) from None
    except OSError as exc:
        raise _port_error(given, exc) from None


def _port_error(url: str, exc: BaseException) -> LinkError:
    code = getattr(exc, "errno", None)
    text = str(exc)
    if code == errno.ENOENT or "No such file" in text or "could not open port" in text \
            and "No such" in text:
        return PortNotFoundError(url, "no such port (is the agent plugged in? "
                                 "list ports with `python -m serial.tools.list_ports`)")
    if code in (errno.EACCES, errno.EPERM) or "Permission denied" in text:
        return PortPermissionError(url, "permission denied; on Linux add yourself to the "
                                   "dialout group (`sudo usermod -aG dialout $USER`, then "
                                   "log in again)")
    if code == errno.EBUSY or "exclusively lock" in text or "busy" in text.lower():
        return PortBusyError(url, "port busy: another program has it open")
    if code == errno.ECONNREFUSED or "Connection refused" in text:
        return PortNotFoundError(url, "connection refused (is `ada-ground sim serve` running?)")
    return LinkError(url, f"cannot open: {text}")


def signing_timestamp_now() -> int:
    """MAVLink's signing clock now (10 us units since 2015-01-01, from the wall clock)."""
    return signing_timestamp(time.time())


def looks_like_text_dump(sample: bytes) -> bool:
    """True if ``sample`` has lines like the published firmware prints."""
    return len(_DUMP_LINE.findall(sample)) >= 2


def _text_line(sample: bytes) -> str | None:
    """The first line of ``sample``, quoted and cut, if ``sample`` is text; else None."""
    if b"\n" not in sample or len(sample.translate(None, _TEXT)) > 0.1 * len(sample):
        return None
    line = next((ln for ln in sample.decode("ascii", "replace").splitlines() if ln.strip()), "")
    return repr(line[:40] + ("..." if len(line) > 40 else ""))


Listener = Callable[[Event], None]


class Link:
    """One open port and its Session; ``pump`` moves bytes, ``run`` drives an op."""

    def __init__(self, port: serial.SerialBase, *, name: str | None = None,
                 session: Session | None = None) -> None:
        self.port = port
        self.name = name or str(port.port)
        self.session = session or Session()
        self.listeners: list[Listener] = []
        self.raw_listeners: list[Callable[[bytes], None]] = []
        self.opened_s = time.monotonic()
        self.last_heartbeat_s: float | None = None

    @classmethod
    def open(cls, url: str, *, baud: int = DEFAULT_BAUD, record: bool = False,
             key: bytes | None = None) -> Link:
        """Open ``url`` and wrap it; with ``key`` every frame is signed and only frames
        signed with it are accepted (SPEC.md "Signing")."""
        session = Session(record=record)
        if key is not None:
            session.setup_signing(key, signing_timestamp_now())
        return cls(open_port(url, baud=baud), name=url, session=session)

    def close(self) -> None:
        """Close the port (unless it was handed on, see :meth:`connect`)."""
        if self.port is None:
            return
        try:
            self.port.close()
        except (OSError, serial.SerialException):
            pass

    def __enter__(self) -> Link:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- pumping
    def _read(self) -> bytes:
        try:
            n = self.port.in_waiting
            return self.port.read(n if n > 0 else 1)
        except (OSError, serial.SerialException) as exc:
            raise LinkError(self.name, f"port failed: {exc}") from None

    def _write(self) -> None:
        out = self.session.data_to_send()
        if out:
            try:
                self.port.write(out)
            except (OSError, serial.SerialException) as exc:
                raise LinkError(self.name, f"port failed: {exc}") from None

    def pump(self) -> list[Event]:
        """Send what is queued (heartbeat when due), read what arrives within the read
        timeout, return the new events (listeners see them first)."""
        now = time.monotonic()
        self.session.tick(now)
        self._write()
        data = self._read()
        if data:
            for fn in self.raw_listeners:
                fn(data)
            self.session.receive_data(data)
        events = self.session.events()
        for ev in events:
            if isinstance(ev, HeartbeatReceived):
                self.last_heartbeat_s = time.monotonic()
            for fn in self.listeners:
                fn(ev)
        return events

    def run(self, op: Op, timeout_s: float = 30.0,
            error: type[LinkError] = AgentNotAnsweringError) -> Op:
        """Drive ``op`` until it finishes or ``timeout_s`` of wall time passed; a failed or
        timed-out op raises ``error`` (AgentNotAnsweringError) with its reason."""
        op.start(time.monotonic())
        deadline = time.monotonic() + timeout_s
        while not op.finished:
            for ev in self.pump():
                op.handle(ev)
            now = time.monotonic()
            op.tick(now)
            if not op.finished and now > deadline:
                op.error = f"no answer within {timeout_s:g} s"
        self._write()  # e.g. a final LOG_REQUEST_END
        if op.error is not None:
            raise error(self.name, op.error)
        return op

    def wait(self, seconds: float) -> None:
        """Keep pumping for ``seconds`` (heartbeats, telemetry)."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.pump()

    # --- connecting
    def connect(self, timeout_s: float = 5.0, identity_timeout_s: float = 1.5) -> Session:
        """Wait for the agent's HEARTBEAT, then ask for AUTOPILOT_VERSION (optional)."""
        deadline = time.monotonic() + timeout_s
        prelude = bytearray()

        def keep(data: bytes) -> None:
            if len(prelude) < PRELUDE_BYTES:
                prelude.extend(data)

        self.raw_listeners.append(keep)
        try:
            while self.session.heartbeats == 0:
                self.pump()
                self._published_at_port(prelude)
                if time.monotonic() > deadline:
                    raise self._silence_error(timeout_s)
        finally:
            self.raw_listeners.remove(keep)
        self.session.request_identity()
        deadline = time.monotonic() + identity_timeout_s
        asked_again = False
        while self.session.identity is None and time.monotonic() < deadline:
            if any(isinstance(e, IdentityReceived) for e in self.pump()):
                break
            if not asked_again and time.monotonic() > deadline - identity_timeout_s / 2:
                self.session.request_identity()
                asked_again = True
        return self.session

    def _published_at_port(self, prelude: bytearray) -> None:
        """PublishedFirmwareError as soon as the published firmware's lines arrive and no
        MAVLink frame did; the open port and the bytes so far go with it (the link lets
        go of the port)."""
        if self.session.stats.frames_received or not looks_like_text_dump(bytes(prelude)):
            return
        port, self.port = self.port, None
        raise PublishedFirmwareError(
            self.name, "it speaks no MAVLink: this is the published firmware's serial text "
            f"dump; record it with `ada-ground download-logs {self.name} --out DIR`, then "
            "`ada-ground analyse report DIR`", serial_port=port, seen=bytes(prelude))

    def _silence_error(self, timeout_s: float) -> LinkError:
        st = self.session.stats
        text = _text_line(bytes(self.session.codec.junk_sample))
        if text is not None:
            return NotMavlinkError(self.name, f"{st.junk_bytes} bytes of text arrived ({text}), "
                                   "neither MAVLink nor the published firmware's dump (wrong "
                                   "baud rate, or not an ADA?)")
        if timeout_s < 2 * HEARTBEAT_PERIOD_S and not (st.frames_received or st.bad_signatures
                                                      or st.unsigned_rejected):
            return AgentNotAnsweringError(self.name, f"agent not answering: no HEARTBEAT "
                                          f"within {timeout_s:g} s (it sends one a second: "
                                          "give --timeout 2 or more)")
        if st.junk_bytes or st.crc_errors:
            return NotMavlinkError(self.name, f"{st.junk_bytes + st.bytes_received} bytes "
                                   "arrived but no MAVLink HEARTBEAT (wrong baud rate, or "
                                   "not an ADA?)")
        if st.unsigned_rejected and self.session.signing:
            return AgentNotAnsweringError(self.name, "the agent's frames are not signed (it "
                                          "has no key?): install one with `ada-ground key "
                                          "install`, or connect with --key none")
        if st.bad_signatures:
            return AgentNotAnsweringError(self.name, "the agent's frames are signed with "
                                          "another key (or replayed): check --key / ADA_KEY")
        if st.frames_received:
            return AgentNotAnsweringError(self.name, "MAVLink frames arrive but none from "
                                          "ADA (system 1, component 1)")
        return AgentNotAnsweringError(self.name, f"agent not answering: nothing arrived within "
                                      f"{timeout_s:g} s (an ADA running the published firmware "
                                      "is silent until its dive: `download-logs --published` "
                                      "waits for its dump)")
