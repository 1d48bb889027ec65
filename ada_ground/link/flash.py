"""The agent's flash, sans-I/O: what the responder keeps across reboots, and its encoding.

A :class:`Flash` is a byte store (:class:`MemoryFlash` here; a file in
:mod:`ada_ground.ports.flash`; EEPROM/flash pages on the real firmware). The document
it holds is JSON: ``{"params": {NAME: value}, "signing": {"key": hex, "timestamp_10us":
int, "streams": {"link,sys,comp": int}}}``. :class:`AgentStore` reads and writes the two
sections; unreadable or invalid entries are skipped, as firmware would.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any, Protocol

from firmware_protocol.errors import ProtocolError
from firmware_protocol.params import validate


class Flash(Protocol):
    """A byte store that survives a reboot: ``read()`` is ``b""`` when empty."""

    def read(self) -> bytes: ...

    def write(self, data: bytes) -> None: ...


class MemoryFlash:
    """Flash that lives as long as the object (a simulated agent without a file)."""

    def __init__(self) -> None:
        self.data = b""

    def read(self) -> bytes:
        return self.data

    def write(self, data: bytes) -> None:
        self.data = bytes(data)


@dataclass(frozen=True, slots=True)
class SigningState:
    """What the agent keeps of signing across reboots (never printed: no key in repr)."""

    key: bytes = field(repr=False)
    timestamp_10us: int = 0
    streams: dict[tuple[int, int, int], int] = field(default_factory=dict)


class AgentStore:
    """Parameters and the signing state in a :class:`Flash` (each save rewrites it)."""

    def __init__(self, flash: Flash | None = None) -> None:
        self.flash: Flash = flash if flash is not None else MemoryFlash()

    def _read(self) -> dict[str, Any]:
        try:
            doc = json.loads(self.flash.read() or b"{}")
        except (OSError, ValueError):
            return {}
        return doc if isinstance(doc, dict) else {}

    def load(self) -> dict[str, float]:
        """Stored parameter values (unknown or invalid entries are skipped)."""
        raw = self._read().get("params")
        out: dict[str, float] = {}
        for name, v in raw.items() if isinstance(raw, dict) else ():
            try:
                out.update(validate({name: v}))
            except (ProtocolError, TypeError, ValueError):
                continue
        return out

    def save(self, values: dict[str, float]) -> None:
        """Store the parameter ``values``."""
        self._write("params", dict(values))

    def load_signing(self) -> SigningState | None:
        """The stored signing state (None: no key, or an unreadable entry)."""
        raw = self._read().get("signing")
        try:
            key = bytes.fromhex(raw["key"])
            streams = {tuple(int(x) for x in k.split(",")): int(v)
                       for k, v in raw.get("streams", {}).items()}
            if len(key) != 32 or any(len(k) != 3 for k in streams):
                return None
            return SigningState(key, int(raw["timestamp_10us"]), streams)  # type: ignore[arg-type]
        except (TypeError, ValueError, KeyError, AttributeError):
            return None

    def save_signing(self, state: SigningState | None) -> None:
        """Store (None: forget) the signing state."""
        self._write("signing", None if state is None else {
            "key": state.key.hex(), "timestamp_10us": state.timestamp_10us,
            "streams": {",".join(map(str, k)): v for k, v in sorted(state.streams.items())}})

    def _write(self, section: str, value: Any) -> None:
        doc = self._read()
        if value is None:
            doc.pop(section, None)
        else:
            doc[section] = value
        self.flash.write(json.dumps(doc, indent=1, sort_keys=True).encode())
