"""The fault model of a link, as data: one :class:`FaultSpec`, written as a compact string::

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

``parse_faults(text)`` reads the string (FaultSpecError naming the bad key and its
range), ``str(spec)`` writes it back. The injector that applies a spec is
:mod:`ada_ground.link.faults`; the pyserial wrapper :mod:`ada_ground.ports.faulty`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from ada_ground.errors import FaultSpecError

_MAX_BURST = 1_000_000
_MAX_DELAY_MS = 600_000.0
_MAX_INT = 2**63 - 1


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
                parts.append(f"burst={format_value(value)}:{self.burst_len}")
            elif f.name == "frames":
                parts.append("frames=1")
            else:
                parts.append(f"{f.name}={format_value(value)}")
        return ",".join(parts)


def format_value(value: float | int) -> str:
    """Shortest text that parses back to ``value`` (``20`` rather than ``20.0``)."""
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    return repr(value)


def _check_float(key: str, value: object, lo: float, hi: float) -> None:
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    if not ok or not math.isfinite(float(value)) or not lo <= value <= hi:  # type: ignore[operator]
        raise FaultSpecError(key, f"{value!r} is not a number in "
                             f"[{format_value(lo)}, {format_value(hi)}]")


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
