"""ADA's fixed mechanics as compiled into the published sketch (shared/firmware-facts.md).

These are not parameters: they are the gear, the membrane and the loop period that
both the firmware emulation and the actuator model share. The gear's angle grid and
limits live in :mod:`firmware_protocol.board` (the log formats need them too).
"""

from __future__ import annotations

from firmware_protocol.board import ALPHA_MAX_DEG, MAX_COUNT, STEP_DEG  # noqa: F401 (re-exported)

DT_S = 0.025  # control period (iterationtime 25 ms, 40 Hz)
G_M_S2 = 9.81  # gravity as the sketch uses it
A_MEMBRANE_M2 = 4.91e-4  # membrane area (A_Membran)
H_MAX_M = 0.01  # membrane stroke each way (h_max)
V_STROKE_M3 = A_MEMBRANE_M2 * H_MAX_M  # volume at gamma = alpha_max, 4.91e-6 m^3
HOME_COUNT = 4900  # steps forward from the end switch after homing (gamma ~ -0.078 deg)
SURFACE_COUNT = 9000  # where the motor drives when the log is full (gamma ~ +47.97 deg)


def gamma_deg(count: int | float) -> float:
    """Gear angle from the step counter: ``count * 0.01171875 - 57.5`` degrees."""
    return count * STEP_DEG - ALPHA_MAX_DEG

