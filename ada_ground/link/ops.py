"""Sans-I/O operations over a ground :class:`Session`: parameter list, set, commands, logs.

Each operation is a small state machine with the same three calls:
``start(now_s)`` queues its first request, ``handle(event)`` takes every session event,
``tick(now_s)`` re-requests what is missing or gives up. ``done`` says it finished,
``error`` (a one-line reason) that it failed. Two retry rules, each in one base class
that owns its deadline and its count:

- :class:`Request` (one answer: ParamWrite, ParamRead, CommandOp): sent again after
  ``timeout_s`` without the answer, at most ``attempts`` sends in all;
- :class:`Stream` (many frames: ParamFetch, LogList, LogDownload): asks again for what
  is missing after ``silence_s`` without a frame, and gives up after ``max_retries``
  rounds in a row that brought nothing new (``stalls``), so a slow but working link is
  never cut off while a dead one is given up in bounded time.

The caller's timeout bounds the total.
Whoever pumps the bytes (the station over a pyserial port, or
:class:`ada_ground.testing.pair.SessionPair` in tests) drives them; the clock is the caller's.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink

from ada_ground.link.events import (
    CommandAcked,
    Event,
    ParamReceived,
    StatusTextReceived,
)
from ada_ground.link.session import Session
from firmware_protocol import mavlink as profile
from firmware_protocol.params import PARAMS, spec


class Op:
    """Base: ``done``/``error`` and the ``start``/``handle``/``tick`` protocol."""

    def __init__(self, session: Session) -> None:
        self.session = session
        self.done = False
        self.error: str | None = None
        self.retries = 0  # requests sent again
        self.last_status: str | None = None

    @property
    def finished(self) -> bool:
        """Done or failed."""
        return self.done or self.error is not None

    def start(self, now_s: float) -> None:
        """Queue the first request."""

    def handle(self, event: Event) -> None:
        """Take one session event."""
        if isinstance(event, StatusTextReceived):
            self.last_status = event.text

    def tick(self, now_s: float) -> None:
        """Re-request or give up."""

    def _retried(self) -> None:
        self.retries += 1
        self.session.retries += 1

    def _fail(self, reason: str) -> None:
        if self.last_status:
            reason = f"{reason} (agent said: {self.last_status})"
        self.error = reason


class Request(Op):
    """One request, one answer: sent again after ``timeout_s`` without it, at most
    ``attempts`` sends. Subclasses say what to send and what they got."""

    def __init__(self, session: Session, *, timeout_s: float = 1.0, attempts: int = 3) -> None:
        super().__init__(session)
        self.timeout_s = timeout_s
        self.attempts = attempts
        self.sent = 0
        self._deadline_s = 0.0

    def send(self) -> None:
        """Queue the request (the ``sent``-th time: 0 on the first)."""
        raise NotImplementedError

    def gave_up(self) -> str:
        """The reason given when every attempt went unanswered."""
        raise NotImplementedError

    def start(self, now_s: float) -> None:
        self._send(now_s)

    def _send(self, now_s: float) -> None:
        self.send()
        self.sent += 1
        self._deadline_s = now_s + self.timeout_s

    def tick(self, now_s: float) -> None:
        if self.finished or now_s < self._deadline_s:
            return
        if self.sent >= self.attempts:
            self._fail(self.gave_up())
            return
        self._retried()
        self._send(now_s)


class Stream(Op):
    """Many frames: after ``silence_s`` without one, :meth:`ask_again` for what is
    missing; give up after ``max_retries`` rounds in a row without progress."""

    def __init__(self, session: Session, *, silence_s: float, max_retries: int) -> None:
        super().__init__(session)
        self.silence_s = silence_s
        self.max_retries = max_retries
        self.stalls = 0  # re-request rounds in a row that brought nothing new
        self._last_rx_s = 0.0
        self._now_s = 0.0

    def ask_again(self) -> None:
        """Queue the re-requests of one round."""
        raise NotImplementedError

    def gave_up(self) -> str:
        """The reason given after ``max_retries`` rounds without progress."""
        raise NotImplementedError

    def start(self, now_s: float) -> None:
        self._now_s = self._last_rx_s = now_s

    def received(self, progress: bool) -> None:
        """A frame of this stream arrived (``progress``: something new)."""
        self._last_rx_s = self._now_s
        if progress:
            self.stalls = 0

    def tick(self, now_s: float) -> None:
        self._now_s = now_s
        if self.finished or now_s - self._last_rx_s < self.silence_s:
            return
        if self.stalls >= self.max_retries:
            self._fail(self.gave_up())
            return
        self._retried()
        self.stalls += 1
        self._last_rx_s = now_s
        self.ask_again()


class ParamFetch(Stream):
    """Read the whole table: PARAM_REQUEST_LIST, then PARAM_REQUEST_READ of missing indices."""

    def __init__(self, session: Session, *, silence_s: float = 0.25, max_retries: int = 10,
                 batch: int = 8) -> None:
        super().__init__(session, silence_s=silence_s, max_retries=max_retries)
        self.batch = batch
        self.count: int | None = None
        self.values: dict[int, tuple[str, float]] = {}

    def start(self, now_s: float) -> None:
        super().start(now_s)
        self.session.request_param_list()

    def handle(self, event: Event) -> None:
        super().handle(event)
        if not isinstance(event, ParamReceived) or event.index < 0:
            return
        self.count = event.count
        new = 0 <= event.index < event.count and event.index not in self.values
        if new:
            self.values[event.index] = (event.name, event.value)
        self.received(new)
        if len(self.values) == self.count:
            self.done = True

    def missing(self) -> list[int]:
        """Indices not received yet (all of them while the count is unknown)."""
        n = self.count if self.count is not None else len(PARAMS)
        return [i for i in range(n) if i not in self.values]

    def ask_again(self) -> None:
        if self.count is None:
            self.session.request_param_list()
        else:
            for i in self.missing()[: self.batch]:
                self.session.request_param(index=i)

    def gave_up(self) -> str:
        return (f"parameter list incomplete: {len(self.missing())} missing after "
                f"{self.stalls} re-requests without an answer")

    def result(self) -> dict[str, float]:
        """name -> value in index order."""
        return {name: v for _, (name, v) in sorted(self.values.items())}


class ParamWrite(Request):
    """PARAM_SET with the echo check: wait ``timeout_s`` for the echoed PARAM_VALUE,
    up to ``attempts`` sends, compare as float32 (the MAVProxy/QGroundControl rule)."""

    def __init__(self, session: Session, name: str, value: float, *, timeout_s: float = 1.0,
                 attempts: int = 3) -> None:
        super().__init__(session, timeout_s=timeout_s, attempts=attempts)
        self.name = name
        self.value = spec(name).check(value)  # ParamError before anything is sent
        self.echo: float | None = None

    def send(self) -> None:
        self.session.set_param(self.name, self.value)

    def handle(self, event: Event) -> None:
        super().handle(event)
        if isinstance(event, ParamReceived) and event.name == self.name and not self.finished:
            self.echo = event.value
            if profile.float32_equal(event.value, self.value):
                self.done = True

    def gave_up(self) -> str:
        got = "no echo" if self.echo is None else f"agent echoed {self.echo:g}"
        return (f"parameter {self.name}: set to {self.value:g} not confirmed after "
                f"{self.sent} sends ({got})")


class ParamRead(Request):
    """PARAM_REQUEST_READ by name until its PARAM_VALUE (``attempts`` sends)."""

    def __init__(self, session: Session, name: str, *, timeout_s: float = 1.0,
                 attempts: int = 3) -> None:
        super().__init__(session, timeout_s=timeout_s, attempts=attempts)
        self.name = spec(name).name  # ParamError for an unknown name, before sending
        self.value: float | None = None

    def send(self) -> None:
        self.session.request_param(self.name)

    def handle(self, event: Event) -> None:
        super().handle(event)
        if isinstance(event, ParamReceived) and event.name == self.name and not self.finished:
            self.value = event.value
            self.done = True

    def gave_up(self) -> str:
        return f"parameter {self.name}: no PARAM_VALUE after {self.sent} requests"


class CommandOp(Request):
    """COMMAND_LONG until its COMMAND_ACK (resent with rising confirmation)."""

    def __init__(self, session: Session, command: int, *params: float,
                 timeout_s: float = 1.0, attempts: int = 3) -> None:
        super().__init__(session, timeout_s=timeout_s, attempts=attempts)
        self.command = int(command)
        self.params = tuple(float(p) for p in params) + (0.0,) * (7 - len(params))
        self.result: int | None = None

    def send(self) -> None:
        self.session.command(self.command, *self.params, confirmation=self.sent)

    def handle(self, event: Event) -> None:
        super().handle(event)
        if isinstance(event, CommandAcked) and event.command == self.command \
                and not self.finished:
            self.result = event.result
            if event.result == mavlink.MAV_RESULT_ACCEPTED:
                self.done = True
            elif event.result != mavlink.MAV_RESULT_IN_PROGRESS:
                self._fail(f"command {command_name(self.command)} refused: "
                           f"{result_name(event.result)}")

    def gave_up(self) -> str:
        return f"command {command_name(self.command)}: no COMMAND_ACK after {self.sent} sends"


def command_name(command: int) -> str:
    """``MAV_CMD_MISSION_START`` for 300."""
    entry = mavlink.enums["MAV_CMD"].get(command)
    return entry.name if entry is not None else str(command)


def result_name(result: int) -> str:
    """``TEMPORARILY_REJECTED`` for 1."""
    entry = mavlink.enums["MAV_RESULT"].get(result)
    return entry.name.removeprefix("MAV_RESULT_") if entry is not None else str(result)
