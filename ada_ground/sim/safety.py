"""The safety checks of the dive (SPEC.md "Safety"), as the firmware core makes them.

The SimAgent and the firmware (firmware/core/dive.cpp) apply the same rules with the
same parameters, so both agents stop the same dive in the same loop with the same text:

- a reading outside SAFE_P_MIN .. SAFE_P_MAX mbar (or a D1/D2 count of 0 or full scale)
  or the same D1 and D2 SAFE_FROZEN_N loops in a row is a sensor fault: it refuses a
  dive (an armed agent goes back to idle) and ends a dive in progress;
- a depth past SAFE_DEPTH_MAX, or a dive older than SAFE_TIMEOUT, ends the dive;
- SAFE_HOME_STEPS down steps while homing without reaching the end switch stop the motor.

Each is told once by a STATUSTEXT (:attr:`Safety.notices`, drained by the responder).
"""

from __future__ import annotations

from collections.abc import Mapping

from ada_ground.errors import AdaGroundError

ADC_MAX = (1 << 24) - 1
PRESSURE, FROZEN = "pressure", "frozen"


class SafetyRefusal(AdaGroundError):
    """A command refused by a safety check (the text is the STATUSTEXT the agent sends)."""


def depth_text(z_m: float, max_m: float) -> str:
    return f"SAFETY depth {round(z_m * 1000)} mm > max {round(max_m * 1000)} mm: surfacing"


def timeout_text(timeout_s: float) -> str:
    return f"SAFETY dive timeout {round(timeout_s)} s: surfacing"


HOMING_TEXT = "SAFETY end switch not found: motor stopped"


class Safety:
    """Sensor-fault state of one agent, and the notices not yet sent."""

    def __init__(self) -> None:
        self.notices: list[str] = []
        self.faults: frozenset[str] = frozenset()
        self._told: set[str] = set()
        self._prev: tuple[float, ...] | None = None
        self._same = 0
        self._p_pa = 0.0

    def reading(self, params: Mapping[str, float], p_pa: float,
                raw: tuple[int, int] | None, first: bool) -> None:
        """Check one loop's reading; ``raw`` are its (D1, D2) counts when known (the
        frozen check then uses them, else the pressure value)."""
        bad = not params["SAFE_P_MIN"] <= p_pa / 100.0 <= params["SAFE_P_MAX"]
        if raw is not None:
            bad |= any(c == 0 or c >= ADC_MAX for c in raw)
        key = tuple(raw) if raw is not None else (p_pa,)
        self._same = self._same + 1 if (not first and key == self._prev) else 0
        self._prev = key
        n = int(params["SAFE_FROZEN_N"])
        faults = {PRESSURE} if bad else set()
        if n > 0 and self._same >= n:
            faults.add(FROZEN)
        self.faults = frozenset(faults)
        self._p_pa = p_pa
        if not faults:
            self._told -= {PRESSURE, FROZEN}

    def sensor_text(self, action: str) -> str:
        if FROZEN in self.faults:
            return f"SAFETY pressure frozen: {action}"
        return f"SAFETY pressure {int(self._p_pa / 100)} mbar implausible: {action}"

    def tell_sensor(self, action: str) -> None:
        """Queue the sensor-fault notice once per onset."""
        if not self.faults <= self._told:
            self._told |= self.faults
            self.notices.append(self.sensor_text(action))

    def take(self) -> list[str]:
        """The notices not yet sent (and forget them)."""
        out, self.notices = self.notices, []
        return out
