"""A simulated agent that breaks the profile on purpose, to show the ground never turns
that into a wrong result (tests/test_misbehaving_agent.py).

:class:`Misbehaviour` says what goes wrong; :class:`MisbehavingResponder` is a
:class:`~ada_ground.link.responder.Responder` that does it, on real MAVLink bytes:

=====================  ==================================================================
field                  what the agent does
=====================  ==================================================================
wrong_length_every     every Nth LOG_DATA carries a wrong ``count`` (one byte short, or
                       a full 90 for the short last slot)
shuffle_offsets        the LOG_DATA of each request leave in a seeded random order
out_of_range_every     every Nth LOG_DATA is sent again at an offset past the log's end
                       or off the 90-byte grid, with data
resize_after/resize_by after this many LOG_DATA frames every log grows (> 0) or shrinks
                       (< 0) by ``resize_by`` bytes (the next listing shows it too)
echo               "stale": PARAM_SET stored, the old value echoed; "lie": the asked
                       value echoed, another one stored; "other": stored, a different
                       value echoed
entry_size             LOG_ENTRY claims this size (e.g. 2**32 - 1) whatever the log holds
=====================  ==================================================================
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from ada_ground.link.responder import Responder
from firmware_protocol import mavlink as profile
from firmware_protocol.errors import ProtocolError
from firmware_protocol.params import spec

ECHOES = ("stale", "lie", "other")


@dataclass(frozen=True, slots=True)
class Misbehaviour:
    """What the agent gets wrong (all off by default); see the module table."""

    wrong_length_every: int = 0
    shuffle_offsets: bool = False
    out_of_range_every: int = 0
    resize_after: int | None = None
    resize_by: int = 0
    echo: str | None = None
    entry_size: int | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        if self.echo is not None and self.echo not in ECHOES:
            raise ValueError(f"echo must be one of {', '.join(ECHOES)}, not {self.echo!r}")
        if self.wrong_length_every < 0 or self.out_of_range_every < 0:
            raise ValueError("every-N counts are >= 0")


class MisbehavingResponder(Responder):
    """A Responder that misbehaves as ``misbehaviour`` says."""

    def __init__(self, agent: Any, misbehaviour: Misbehaviour, **kwargs: Any) -> None:
        self.misbehaviour = misbehaviour
        self._rng = random.Random(misbehaviour.seed)
        self.log_data_sent = 0
        self.tampered = 0  # frames or answers that were made wrong
        super().__init__(agent, **kwargs)

    # --- logs
    def _logs(self) -> dict[int, bytes]:
        logs = super()._logs()
        m = self.misbehaviour
        if m.resize_after is None or self.log_data_sent < m.resize_after or not m.resize_by:
            return logs
        if m.resize_by > 0:
            return {k: v + bytes(self._rng.getrandbits(8) for _ in range(m.resize_by))
                    for k, v in logs.items()}
        return {k: v[:max(1, len(v) + m.resize_by)] for k, v in logs.items()}

    def _on_log_request_list(self, msg: mavlink.MAVLink_message) -> None:
        n = len(self._replies)
        super()._on_log_request_list(msg)
        size = self.misbehaviour.entry_size
        if size is None:
            return
        for i in range(n, len(self._replies)):
            r = self._replies[i]
            if r.get_type() == "LOG_ENTRY" and r.num_logs:
                self._replies[i] = mavlink.MAVLink_log_entry_message(
                    r.id, r.num_logs, r.last_log_num, r.time_utc, size)
                self.tampered += 1

    def _on_log_request_data(self, msg: mavlink.MAVLink_message) -> None:
        queue = self.logserver._requests  # a test tool may look inside the queue
        n = len(queue)
        super()._on_log_request_data(msg)
        if self.misbehaviour.shuffle_offsets and len(queue) > n:
            t = queue[-1]
            frames = list(t.frames())
            self._rng.shuffle(frames)
            self.tampered += 1
            t.frames = lambda frames=frames: iter(frames)  # type: ignore[method-assign]

    def _next_message(self) -> mavlink.MAVLink_message | None:
        msg = super()._next_message()
        if msg is None or msg.get_type() != "LOG_DATA":
            return msg
        self.log_data_sent += 1
        m, k = self.misbehaviour, self.log_data_sent
        if m.wrong_length_every and k % m.wrong_length_every == 0 and msg.count:
            count = msg.count - 1 if msg.count == profile.LOG_DATA_LEN else profile.LOG_DATA_LEN
            self.tampered += 1
            return mavlink.MAVLink_log_data_message(msg.id, msg.ofs, count, list(msg.data))
        if m.out_of_range_every and k % m.out_of_range_every == 0 and msg.count:
            size = len(self._logs().get(msg.id, b""))
            ofs = size + profile.LOG_DATA_LEN * self._rng.randrange(3) if k % 2 \
                else msg.ofs + 1 + self._rng.randrange(profile.LOG_DATA_LEN - 1)
            self._replies.append(mavlink.MAVLink_log_data_message(
                msg.id, ofs, msg.count, [self._rng.getrandbits(8) for _ in range(90)]))
            self.tampered += 1
        return msg

    # --- parameters
    def _on_param_set(self, msg: mavlink.MAVLink_message) -> None:
        echo = self.misbehaviour.echo
        try:
            name = profile.spec_name(profile.param_name_of(msg.param_id))
        except ProtocolError:
            name = None
        old = self.agent.params.get(name) if name is not None else None
        n = len(self._replies)
        super()._on_param_set(msg)
        if echo is None or name is None or len(self._replies) == n:
            return
        now = self.agent.params[name]
        if echo == "stale":
            shown = old
        elif echo == "other":
            shown = _another(name, now)
        else:  # "lie": echo what was asked, hold something else
            shown = now
            self.agent.set_param(name, _another(name, now))
            self.store.save(dict(self.agent.params))
        self._replies[-1] = profile.param_value(name, shown)
        self.tampered += 1


def _another(name: str, value: float) -> float:
    """A valid value of ``name`` that differs from ``value``."""
    p = spec(name)
    for candidate in (p.default, p.min, p.max, *(p.choices or ())):
        if candidate is not None and candidate != value:
            try:
                return p.check(candidate)
            except ProtocolError:
                continue
    raise ValueError(f"no other value for {name}")
