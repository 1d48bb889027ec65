"""Framing over pymavlink's codec: bytes in -> messages + link statistics; messages -> bytes.

pymavlink does the CRC, the CRC_EXTRA, signing and the sequence numbers; this module
only counts what happens on the wire (frames, CRC errors, sequence gaps, junk bytes)
and keeps a sample of the junk, so a station can tell a text dump from silence.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

JUNK_SAMPLE_BYTES = 512


@dataclass(frozen=True, slots=True)
class LinkStats:
    """Counters of one direction of a link, as seen by the receiver."""

    bytes_received: int = 0
    frames_received: int = 0
    crc_errors: int = 0
    seq_gaps: int = 0  # times the sequence number jumped
    frames_lost: int = 0  # frames missing by the sequence numbers
    junk_bytes: int = 0  # bytes that were not part of any frame
    bad_values: int = 0  # frames with a good CRC whose content the profile refuses
    bad_signatures: int = 0  # signed frames with a wrong signature or an old timestamp
    unsigned_rejected: int = 0  # unsigned frames refused because signing is on
    frames_sent: int = 0
    bytes_sent: int = 0


class _Sink:
    """The 'file' pymavlink writes packed frames into."""

    def __init__(self) -> None:
        self.buf = bytearray()

    def write(self, data: bytes) -> None:
        self.buf += data


class Codec:
    """One end's MAVLink codec: parse incoming bytes, pack outgoing messages."""

    def __init__(self, sysid: int, compid: int) -> None:
        self._sink = _Sink()
        self.mav = mavlink.MAVLink(self._sink, srcSystem=sysid, srcComponent=compid)
        self.mav.robust_parsing = True  # bad frames come back as MAVLink_bad_data
        self._last_seq: dict[tuple[int, int], int] = {}
        self._c = {k: 0 for k in LinkStats.__slots__}
        self.junk_sample = bytearray()
        self._clock_origin: tuple[float, int] | None = None

    # --- signing (MAVLink 2; pymavlink signs and checks, we only set it up)
    def setup_signing(self, secret_key: bytes, *, link_id: int = 0, timestamp_10us: int = 0,
                      sign_outgoing: bool = True,
                      allow_unsigned: Callable[[int], bool] | None = None,
                      streams: Mapping[tuple[int, int, int], int] | None = None) -> None:
        """Sign what we send and check what we receive with ``secret_key`` (32 bytes).
        ``allow_unsigned(msg_id)`` says which unsigned messages are still accepted;
        ``timestamp_10us`` is the 48-bit signing clock (10 us since 2015-01-01);
        ``streams`` the last timestamp seen per (link id, system, component)."""
        if len(secret_key) != 32:
            raise ValueError("a MAVLink 2 signing key is 32 bytes")
        sig = self.mav.signing
        sig.secret_key = bytes(secret_key)
        sig.link_id = link_id
        sig.timestamp = timestamp_10us
        sig.sign_outgoing = sign_outgoing
        sig.stream_timestamps = dict(streams or {})
        sig.allow_unsigned_callback = (
            None if allow_unsigned is None else (lambda _mav, msg_id: allow_unsigned(msg_id)))
        self._clock_origin = None
        if not getattr(self.mav, "_ada_checked", False):
            self.mav.check_signature = self._check_signature_keeping_streams(
                self.mav.check_signature)
            self.mav._ada_checked = True

    def clear_signing(self) -> None:
        """Stop signing and accept unsigned frames again."""
        sig = self.mav.signing
        sig.secret_key = None
        sig.sign_outgoing = False
        sig.allow_unsigned_callback = None
        sig.stream_timestamps = {}

    @property
    def signing(self) -> bool:
        """True when a key is set."""
        return self.mav.signing.secret_key is not None

    @property
    def signing_timestamp(self) -> int:
        """The timestamp the next signed frame goes out with (10 us units)."""
        return int(self.mav.signing.timestamp)

    def advance_signing_clock(self, timestamp_10us: int) -> None:
        """Move the signing clock forward to ``timestamp_10us`` (never back)."""
        sig = self.mav.signing
        sig.timestamp = max(int(sig.timestamp), int(timestamp_10us))

    def tick_signing_clock(self, now_s: float) -> None:
        """Let the signing clock run with the caller's clock (10 us per 10 us of
        ``now_s``) from the first call after set-up, so a quiet link's timestamps do not
        fall behind its peer's (pymavlink only counts one per frame sent)."""
        if not self.signing:
            return
        if self._clock_origin is None:
            self._clock_origin = (now_s, self.signing_timestamp)
            return
        t0, ts0 = self._clock_origin
        self.advance_signing_clock(ts0 + int((now_s - t0) * 100_000))

    def signing_streams(self) -> dict[tuple[int, int, int], int]:
        """Last accepted timestamp per (link id, system, component)."""
        return dict(self.mav.signing.stream_timestamps)

    def _check_signature_keeping_streams(
            self, check: Callable[[bytearray, int, int], bool]
    ) -> Callable[[bytearray, int, int], bool]:
        """pymavlink stores a stream's timestamp before it checks the signature, so one
        frame with a corrupted (CRC does not cover it) or forged timestamp would lock the
        stream out; put the old timestamp back when the signature does not verify."""
        def checked(msgbuf: bytearray, src_system: int, src_component: int) -> bool:
            streams = self.mav.signing.stream_timestamps
            key = (msgbuf[-13], src_system, src_component)
            before = streams.get(key)
            ok = check(msgbuf, src_system, src_component)
            if not ok:
                if before is None:
                    streams.pop(key, None)
                else:
                    streams[key] = before
            return ok
        return checked

    # --- sending
    def pack(self, msg: mavlink.MAVLink_message) -> bytes:
        """Frame ``msg`` (next sequence number, signed if signing is set up)."""
        self.mav.send(msg)
        data = bytes(self._sink.buf)
        self._sink.buf.clear()
        self._c["frames_sent"] += 1
        self._c["bytes_sent"] += len(data)
        return data

    # --- receiving
    def feed(self, data: bytes) -> list[mavlink.MAVLink_message]:
        """Parse ``data``; return the good messages in order (bad frames are counted)."""
        self._c["bytes_received"] += len(data)
        try:
            msgs = self.mav.parse_buffer(data) or []
        except mavlink.MAVError:  # defensive: robust parsing should not raise
            self._c["crc_errors"] += 1
            return []
        good: list[mavlink.MAVLink_message] = []
        for m in msgs:
            if isinstance(m, mavlink.MAVLink_bad_data):
                self._count_bad(m)
                continue
            self._count_good(m)
            good.append(m)
        return good

    def _count_bad(self, m: mavlink.MAVLink_bad_data) -> None:
        reason = str(m.reason)
        if reason == "Bad prefix":
            self._c["junk_bytes"] += len(m.data)
            room = JUNK_SAMPLE_BYTES - len(self.junk_sample)
            if room > 0:
                self.junk_sample += bytes(m.data[:room])
        elif "signature" in reason.lower():
            signed = len(m.data) > 2 and m.data[2] & mavlink.MAVLINK_IFLAG_SIGNED
            self._c["bad_signatures" if signed else "unsigned_rejected"] += 1
        else:
            self._c["crc_errors"] += 1

    def _count_good(self, m: mavlink.MAVLink_message) -> None:
        self._c["frames_received"] += 1
        key = (m.get_srcSystem(), m.get_srcComponent())
        seq = m.get_seq()
        last = self._last_seq.get(key)
        if last is not None:
            lost = (seq - last - 1) % 256
            if lost and lost != 255:  # 255: the same frame again (a duplicate), not a gap
                self._c["seq_gaps"] += 1
                self._c["frames_lost"] += lost
        self._last_seq[key] = seq

    def reject(self) -> None:
        """Count a frame with a good CRC whose content the profile refuses."""
        self._c["bad_values"] += 1

    def stats(self) -> LinkStats:
        """A snapshot of the counters."""
        return LinkStats(**self._c)
