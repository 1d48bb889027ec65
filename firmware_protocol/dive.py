"""The dive state machine's states, as reported in telemetry (see SPEC.md)."""

from __future__ import annotations

from enum import IntEnum


class DiveState(IntEnum):
    """idle -> armed -> diving -> surfacing -> surfaced (-> idle on disarm)."""

    IDLE = 0
    ARMED = 1
    DIVING = 2
    SURFACING = 3
    SURFACED = 4
