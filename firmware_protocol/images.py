"""Which log format a blob of bytes is, and the one table that decodes each into frames.

Every reader of logs (the download's verification, a log folder without its parquet
files, ``analyse report`` on a bare file) calls :func:`decode`; nothing else chooses a
decoder. Formats (SPEC.md "Log formats"): our EEPROM v2 and RAM images start with their
magic; a text dump has line ends and at least 90 % printable ASCII (a noisy capture has
some garbage); a published EEPROM v1 image is any other 2048 bytes (it has no header or checksum),
so :func:`decode` judges its values (:func:`firmware_protocol.eeprom_v1.check_plausible`)
unless told not to.
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from firmware_protocol import eeprom_v1, eeprom_v2, ramlog, textdump
from firmware_protocol.errors import DecodeError
from firmware_protocol.mavlink import LogId

V1, V2, RAM, TEXT = "v1", "v2", "ram", "text"
KINDS: dict[str, str] = {V1: "eeprom-v1", V2: "eeprom-v2", RAM: "ram", TEXT: "textdump"}
FORMATS_OF_LOG: dict[int, tuple[str, ...]] = {LogId.EEPROM: (V1, V2), LogId.RAM: (RAM,)}
_TEXT_BYTES = bytes(range(0x20, 0x7F)) + b"\r\n\t"


def sniff(data: bytes) -> str:
    """Which log format ``data`` is: ``"v2"``, ``"ram"``, ``"v1"`` or ``"text"``;
    anything else is a :class:`DecodeError`."""
    if not isinstance(data, bytes | bytearray | memoryview):
        raise DecodeError("sniff", 0, f"expected bytes, got {type(data).__name__}")
    data = bytes(data)
    if data.startswith(eeprom_v2.MAGIC):
        return V2
    if data.startswith(ramlog.MAGIC):
        return RAM
    if b"\n" in data and len(data.translate(None, _TEXT_BYTES)) <= 0.1 * len(data):
        return TEXT
    if len(data) == eeprom_v1.IMAGE_SIZE:
        return V1
    raise DecodeError("sniff", 0, f"{len(data)} bytes that are no known log format")


@dataclass(frozen=True, slots=True, eq=False)
class Decoded:
    """A decoded image: its format, the decoded object and the frames it yields
    (``records_2hz`` for EEPROM images, ``samples_40hz`` for RAM logs and dumps)."""

    fmt: str
    log: object  # V1Log | V2Log | RamLog | DumpResult
    records_2hz: pd.DataFrame | None = None
    samples_40hz: pd.DataFrame | None = None

    @property
    def kind(self) -> str:
        """``eeprom-v1``, ``eeprom-v2``, ``ram`` or ``textdump``."""
        return KINDS[self.fmt]


def decode(data: bytes, *, v1_period_s: float = eeprom_v1.PERIOD_S,
           v1_t0_s: float = 0.0, plausible: bool = True) -> Decoded:
    """Sniff and decode ``data``; every problem is a :class:`DecodeError`.

    ``v1_period_s``/``v1_t0_s`` time the v1 records (v1 has no header to say);
    ``plausible=False`` skips the v1 plausibility check (``ImplausibleError``)."""
    fmt = sniff(data)
    if fmt == V2:
        log2 = eeprom_v2.decode(data)
        return Decoded(fmt, log2, records_2hz=eeprom_v2.to_frame(log2))
    if fmt == RAM:
        ram = ramlog.decode(data)
        return Decoded(fmt, ram, samples_40hz=ramlog.to_frame(ram))
    if fmt == V1:
        log1 = eeprom_v1.decode(data)
        if plausible:
            eeprom_v1.check_plausible(log1, v1_period_s)
        return Decoded(fmt, log1, records_2hz=eeprom_v1.to_frame(log1, v1_period_s, v1_t0_s))
    dump = textdump.decode(data)
    return Decoded(fmt, dump, samples_40hz=textdump.to_frame(dump))


def decode_log(log_id: int, data: bytes, *, v1_period_s: float = eeprom_v1.PERIOD_S
               ) -> Decoded:
    """:func:`decode` of a log downloaded as ``log_id``, which must hold one of the
    formats that log id carries (:data:`FORMATS_OF_LOG`). A v1 image is not judged for
    plausibility: a download keeps what the device holds (the reader judges it)."""
    fmt = sniff(data)
    allowed = FORMATS_OF_LOG.get(log_id, ())
    if fmt not in allowed:
        raise DecodeError(f"log {log_id}", 0, f"holds a {KINDS[fmt]} image, expected "
                          f"{' or '.join(KINDS[f] for f in allowed) or 'no known log id'}")
    return decode(data, v1_period_s=v1_period_s, plausible=False)
