"""The dive state machine: its states (HEARTBEAT.custom_mode) and what each state allows.

    IDLE --arm--> ARMED (homing) --start (command, or pressure)--> DIVING
    DIVING --log full / DIVE_DURATION / abort / a safety limit--> SURFACING
    SURFACING --motor at the surface count--> SURFACED --disarm--> IDLE
    ARMED --disarm or abort--> IDLE

Rules (SPEC.md "Commands"), one table for every agent and the ground station:
an action is accepted in the states :data:`ALLOWED` lists and refused in all others
with :func:`refusal` as its reason. Abort is a safety command: accepted in every state
(a no-op where there is nothing to abort). Parameters, logs, reboots and signing stay
untouched while the agent is in the water under way (DIVING, SURFACING), so a log's
parameter snapshot is the one it dived with and a download never splices two dives.
"""

from __future__ import annotations

from enum import Enum, IntEnum


class DiveState(IntEnum):
    """idle -> armed -> diving -> surfacing -> surfaced (-> idle on disarm)."""

    IDLE = 0
    ARMED = 1
    DIVING = 2
    SURFACING = 3
    SURFACED = 4


#: What the agent is doing in each state, for a ground station to show beside its name.
MEANING = {
    DiveState.IDLE: "at rest, ready to arm",
    DiveState.ARMED: "homing the membrane, then waiting for the start",
    DiveState.DIVING: "depth control running",
    DiveState.SURFACING: "membrane moving out to the surface count",
    DiveState.SURFACED: "membrane out: ADA rises or floats; disarm to end",
}


class Action(Enum):
    """What the ground can ask of the agent; the value is how a refusal names it."""

    ARM = "arm"
    DISARM = "disarm"
    START = "dive start"
    ABORT = "abort"
    REBOOT = "reboot"
    PARAM_WRITE = "parameter write"
    LOG_READ = "log download"
    LOG_ERASE = "log erase"
    SIGNING_SETUP = "signing set-up"


_ALL = frozenset(DiveState)
_ASHORE = frozenset({DiveState.IDLE, DiveState.ARMED, DiveState.SURFACED})
ALLOWED: dict[Action, frozenset[DiveState]] = {
    Action.ARM: frozenset({DiveState.IDLE}),
    Action.DISARM: _ASHORE,
    Action.START: frozenset({DiveState.ARMED}),
    Action.ABORT: _ALL,
    Action.REBOOT: _ASHORE,
    Action.PARAM_WRITE: _ASHORE,
    Action.LOG_READ: _ASHORE,
    Action.LOG_ERASE: _ASHORE,
    Action.SIGNING_SETUP: frozenset({DiveState.IDLE, DiveState.SURFACED}),
}
assert set(ALLOWED) == set(Action)

UNDER_WAY = frozenset({DiveState.DIVING, DiveState.SURFACING})  # in the water, moving


def allowed(action: Action, state: DiveState) -> bool:
    """True when ``state`` accepts ``action``."""
    return state in ALLOWED[action]


def refusal(action: Action, state: DiveState) -> str:
    """The one-line reason an agent gives for refusing ``action`` in ``state``."""
    return f"{action.value} refused while {state.name.lower()}"
