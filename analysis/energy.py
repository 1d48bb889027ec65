"""Motor energy E = ∫₀^t_end γ̇² dt (eq. 22), one number per dive whichever log it is read from.

The paper's γ is the motor angle. The logs hold the gear-wheel angle ``gamma_deg``
(the firmware's step counter times 0.01171875°); the motor turns ``GEAR_RATIO`` = 256
times as far. We take γ = 256 × gear angle, **in radians**: E is in rad²/s, the motor
shaft's rotational energy up to its constant inertia/2 (eq. 22's argument).

**One rate.** E depends on the rate γ is sampled at: the stepper moves within a 25 ms
loop and then rests, and back-and-forth motion inside a longer interval cancels, so a
2 Hz and a 40 Hz record of the same dive give energies 20× or more apart. The headline
``e_motor_rad2_s`` is therefore always computed at ``COMMON_RATE_HZ`` = 2 Hz — the
EEPROM's log rate, which every log of the firmware has: 40 Hz samples are taken at the
EEPROM instants (every 20th loop from the dive start, where the 2 Hz record of that loop
holds the same γ), so an EEPROM image, its serial capture and a log folder of one dive
give the same E (up to the EEPROM's 10⁻⁴° truncation of γ). With 40 Hz samples the
every-loop figure ``e_loop_motor_rad2_s`` (every step shows) is reported beside it
under its own name; it is never compared with a 2 Hz figure.

γ̇ is the forward difference over one interval, (γ[k+1] − γ[k])/Δt, and E = Σ γ̇² Δt.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from analysis.errors import SignalError
from analysis.trajectory import sample_interval_s, uniform
from firmware_protocol.params import LOOP_RATE_HZ

GEAR_RATIO = 256.0  # motor turns per gear-wheel turn (iplanet)
COMMON_RATE_HZ = 2.0  # the EEPROM log rate: every log has it
ANGLE_UNIT = "rad (motor angle = 256 × gear angle)"


@dataclass(frozen=True)
class Energy:
    """E of eq. (22) for one trial."""

    e_motor_rad2_s: float  # γ = motor angle [rad], at rate_hz (the common 2 Hz)
    e_gear_rad2_s: float  # γ = gear-wheel angle [rad], same rate
    duration_s: float
    rate_hz: float  # the rate E is computed at (COMMON_RATE_HZ unless the log is slower)
    travel_gear_deg: float  # total gear-wheel travel Σ|Δγ| at the log's own rate
    e_loop_motor_rad2_s: float = math.nan  # every 25 ms loop (40 Hz logs only)
    source_rate_hz: float = math.nan  # the rate of the γ record it was computed from


def integral_rate_squared(t_s: np.ndarray, angle: np.ndarray) -> float:
    """Σ ((a[k+1] − a[k])/Δt)² Δt over a uniform series: ∫ȧ² dt by forward differences."""
    t, a = uniform(t_s, angle, "gamma")
    dt = sample_interval_s(t)
    rate = np.diff(a) / dt
    return float(np.sum(rate**2) * dt)


def at_rate(t_s: np.ndarray, x: np.ndarray, rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """The samples at the instants k/rate_hz since the dive start (t = 0), from a uniform
    record whose rate is a whole multiple of ``rate_hz``; unchanged if it is not."""
    t, v = uniform(t_s, x, "gamma")
    dt = sample_interval_s(t)
    ratio = 1.0 / (dt * rate_hz)
    if ratio < 1.0 - 1e-6 or abs(ratio - round(ratio)) > 1e-3:
        return t, v
    step = int(round(ratio))
    loops = np.rint(t / dt).astype(np.int64)
    keep = loops % step == 0
    return t[keep], v[keep]


def motor_energy(t_s: np.ndarray, gamma_gear_deg: np.ndarray) -> Energy:
    """E of eq. (22) from the logged gear angle [deg] (see module doc for γ and the rate)."""
    t = np.asarray(t_s, dtype=float)
    g = np.asarray(gamma_gear_deg, dtype=float)
    if t.size < 2:
        raise SignalError("gamma", f"only {t.size} samples")
    src_rate = round(1.0 / sample_interval_s(t), 9)
    tc, gc = at_rate(t, g, COMMON_RATE_HZ)
    if tc.size < 2:
        raise SignalError("gamma", f"only {tc.size} samples at {COMMON_RATE_HZ:g} Hz")
    e_gear = integral_rate_squared(tc, np.deg2rad(gc))
    rate = round(1.0 / sample_interval_s(tc), 9)
    e_loop = math.nan
    if abs(src_rate - LOOP_RATE_HZ) < 1e-3 * LOOP_RATE_HZ:
        e_loop = GEAR_RATIO**2 * integral_rate_squared(t, np.deg2rad(g))
    return Energy(GEAR_RATIO**2 * e_gear, e_gear, float(t[-1] - t[0]), rate,
                  float(np.sum(np.abs(np.diff(g)))), e_loop, src_rate)


def rate_limited_share(t_s: np.ndarray, gamma_gear_deg: np.ndarray,
                       step_rate_steps_s: float) -> float:
    """Share of the 25 ms loops in which the motor made its whole step budget
    (floor(rate·dt) steps or more): the loop is at the stepper's rate limit there.
    Needs the 40 Hz record (NaN otherwise); steps are Δγ / 0.01171875°."""
    from ada_ground.control.hardware import DT_S, STEP_DEG

    t = np.asarray(t_s, dtype=float)
    if t.size < 3 or abs(sample_interval_s(t) - DT_S) > 1e-3 * DT_S:
        return math.nan
    steps = np.rint(np.diff(np.asarray(gamma_gear_deg, dtype=float)) / STEP_DEG)
    full = math.floor(step_rate_steps_s * DT_S)
    return float(np.mean(np.abs(steps) >= full)) if full > 0 else math.nan
