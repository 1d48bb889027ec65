"""SessionPair: a ground Session and an agent endpoint joined by an in-memory wire.

For tests (h11's ConnectionPair): time is simulated, one ``step()`` is one 40 Hz
loop of the agent, and an optional ``fault(direction, data, now_s) -> bytes`` hook
sits on the wire (``direction`` is ``"up"`` ground->agent or ``"down"``), so a
fault-injecting link can corrupt, drop or hold bytes between the two cores.
"""

from __future__ import annotations

from collections.abc import Callable

from ada_ground.link.events import Event
from ada_ground.link.ops import Op
from ada_ground.link.responder import Responder
from ada_ground.link.session import Session

Fault = Callable[[str, bytes, float], bytes]


class SessionPair:
    """Ground and agent cores over a simulated wire (no pacing, no threads)."""

    def __init__(self, ground: Session, agent: Responder, fault: Fault | None = None) -> None:
        self.ground = ground
        self.agent = agent
        self.fault = fault
        self.events: list[Event] = []
        self.wire_down = 0  # bytes agent -> ground
        self.wire_up = 0

    @property
    def now_s(self) -> float:
        """Simulated time (the agent's loop clock)."""
        return self.agent.now_s

    def _wire(self, direction: str, data: bytes) -> bytes:
        if self.fault is not None:
            data = self.fault(direction, data, self.now_s)
        return data

    def exchange(self) -> list[Event]:
        """Move all queued bytes both ways once; return the new ground events."""
        self.ground.tick(self.now_s)
        self.agent.tick(self.now_s)
        up = self.ground.data_to_send()
        self.wire_up += len(up)
        up = self._wire("up", up)
        if up:
            self.agent.receive_data(up)
        down = self.agent.data_to_send()
        self.wire_down += len(down)
        down = self._wire("down", down)
        if down:
            self.ground.receive_data(down)
        new = self.ground.events()
        self.events.extend(new)
        return new

    def step(self) -> list[Event]:
        """One agent loop, then an exchange."""
        self.agent.step()
        return self.exchange()

    def run(self, seconds: float) -> list[Event]:
        """Step for ``seconds`` of simulated time; return the ground events."""
        out: list[Event] = []
        for _ in range(max(1, round(seconds / self.agent.dt_s))):
            out += self.step()
        return out

    def run_until(self, predicate: Callable[[], bool], max_s: float = 60.0) -> bool:
        """Step until ``predicate()`` is true (or ``max_s`` of simulated time); its value."""
        t_end = self.now_s + max_s
        while not predicate() and self.now_s < t_end:
            self.step()
        return predicate()

    def run_op(self, op: Op, max_s: float = 30.0) -> Op:
        """Drive ``op`` to its end (or ``max_s`` of simulated time); return it."""
        op.start(self.now_s)
        t_end = self.now_s + max_s
        while not op.finished and self.now_s < t_end:
            for ev in self.step():
                op.handle(ev)
            op.tick(self.now_s)
        if not op.finished:
            op.error = f"{type(op).__name__} did not finish in {max_s:g} s"
        return op
