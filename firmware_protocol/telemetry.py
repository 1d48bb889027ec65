"""Telemetry: which MAVLink messages carry which signal, in which unit (SPEC.md, "Telemetry").

z points down (depth positive). Where ArduSub already shows a signal in MAVProxy and
QGroundControl we use the same field: depth in ``VFR_HUD.alt`` and
``GLOBAL_POSITION_INT.relative_alt`` as *minus* depth, pressure and water
temperature in ``SCALED_PRESSURE2``. What has no common home is a NAMED_VALUE_FLOAT
(names at most 10 characters). One set of messages goes out at TELEMETRY_RATE_HZ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from firmware_protocol.dive import DiveState

# NAMED_VALUE_FLOAT name -> snapshot key (SI, units in the key)
NAMED_VALUES: dict[str, str] = {
    "Z_D": "z_d_m",  # depth setpoint, m (down)
    "ZDDOT": "zddot_m_s2",  # observer acceleration, m/s^2 (down)
    "SIGMA": "sigma_m_s2",  # sliding variable sigma of eq. 7, m/s^2
    "D_HAT": "d_hat_n_s",  # the paper's d_hat of eq. 6, N/s
    "ALPHA_CMD": "alpha_cmd_deg",  # commanded membrane (gear) angle, deg
    "GAMMA": "gamma_deg",  # actual membrane (gear) angle, deg
}
for _name in NAMED_VALUES:
    assert len(_name) <= 10, _name

@dataclass(frozen=True, slots=True)
class Telemetry:
    """One 40 Hz loop as the agent reports it (units in the names; d_hat in the paper's
    N/s; z down, from the agent's depth zero)."""

    t_s: float
    state: DiveState
    z_m: float
    zdot_m_s: float
    zddot_m_s2: float
    z_d_m: float
    sigma_m_s2: float
    d_hat_n_s: float
    alpha_cmd_deg: float
    gamma_deg: float
    pressure_pa: float
    temperature_c: float


# every key a snapshot can hold, in display order
SNAPSHOT_KEYS: tuple[str, ...] = tuple(f.name for f in fields(Telemetry))


def _num(value: float) -> float:
    """NaN stays NaN (a signal the firmware does not have), everything else float."""
    return float(value)


def encode(t: Any) -> list[mavlink.MAVLink_message]:
    """One telemetry set from ``t`` (anything with the Telemetry attributes of
    docs/architecture.md), GLOBAL_POSITION_INT (it carries the time stamp) first."""
    ms = int(round(t.t_s * 1000.0)) & 0xFFFFFFFF
    z = float(t.z_m)
    zdot = float(t.zdot_m_s)
    temp_cdeg = int(round(t.temperature_c * 100.0)) if math.isfinite(t.temperature_c) else 0
    out: list[mavlink.MAVLink_message] = [
        mavlink.MAVLink_global_position_int_message(
            ms, 0, 0, _mm(-z), _mm(-z), 0, 0, _cm(zdot), 0xFFFF),
        mavlink.MAVLink_vfr_hud_message(0.0, 0.0, 0, 0, -z, -zdot),
        mavlink.MAVLink_scaled_pressure2_message(
            ms, float(t.pressure_pa) / 100.0, 0.0, max(-32768, min(32767, temp_cdeg)), 0),
    ]
    for name, key in NAMED_VALUES.items():
        out.append(mavlink.MAVLink_named_value_float_message(
            ms, name.encode("ascii"), _num(getattr(t, key))))
    return out


def _mm(x_m: float) -> int:
    return int(round(x_m * 1000.0)) if math.isfinite(x_m) else 0


def _cm(x_m_s: float) -> int:
    v = int(round(x_m_s * 100.0)) if math.isfinite(x_m_s) else 0
    return max(-32768, min(32767, v))


@dataclass(frozen=True, slots=True)
class Sample:
    """One decoded telemetry value: agent time, snapshot key, SI value."""

    t_s: float
    key: str
    value: float


def decode(msg: mavlink.MAVLink_message) -> list[Sample]:
    """The telemetry samples ``msg`` carries (empty if it carries none)."""
    kind = msg.get_type()
    if kind == "VFR_HUD":
        return [Sample(math.nan, "z_m", -msg.alt), Sample(math.nan, "zdot_m_s", -msg.climb)]
    if kind == "GLOBAL_POSITION_INT":
        # VFR_HUD has the float depth; here only the time stamp is new
        return [Sample(msg.time_boot_ms / 1000.0, "t_s", msg.time_boot_ms / 1000.0)]
    if kind == "SCALED_PRESSURE2":
        t_s = msg.time_boot_ms / 1000.0
        return [Sample(t_s, "pressure_pa", msg.press_abs * 100.0),
                Sample(t_s, "temperature_c", msg.temperature / 100.0)]
    if kind == "NAMED_VALUE_FLOAT":
        name = msg.name.decode("ascii", "replace") if isinstance(msg.name, bytes) else msg.name
        key = NAMED_VALUES.get(name.rstrip("\0"))
        if key is not None:
            return [Sample(msg.time_boot_ms / 1000.0, key, float(msg.value))]
    return []
