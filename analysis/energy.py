"""Motor energy E = ∫₀^t_end γ̇² dt (eq. 22).

The paper's γ is the motor angle. The logs hold the gear-wheel angle ``gamma_deg``
(the firmware's step counter times 0.01171875°); the motor turns ``GEAR_RATIO`` = 256
times as far. We take γ = 256 × gear angle, in radians: E is then in rad²/s, the
motor shaft's rotational energy up to its constant inertia/2 (eq. 22's argument).
``E_gear`` (γ = the gear angle in rad) is reported beside it, since E_motor = 256²·E_gear.

γ̇ is the forward difference over one log interval, (γ[k+1] − γ[k])/Δt — the step
counter changes within a control period and then rests, so the per-period increment is
the natural resolution — and E = Σ γ̇[k]² Δt. At the 40 Hz loop rate this is exact for
the stepper's per-loop motion; from 2 Hz records it underestimates E (motion inside a
0.5 s interval averages out), so ``rate_hz`` is part of the result.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from analysis.errors import SignalError
from analysis.trajectory import uniform

GEAR_RATIO = 256.0  # motor turns per gear-wheel turn (iplanet)


@dataclass(frozen=True)
class Energy:
    """E of eq. (22) for one trial."""

    e_motor_rad2_s: float  # γ = motor angle [rad]: the paper's definition
    e_gear_rad2_s: float  # γ = gear-wheel angle [rad]
    duration_s: float
    rate_hz: float
    travel_gear_deg: float  # total gear-wheel travel Σ|Δγ|


def integral_rate_squared(t_s: np.ndarray, angle: np.ndarray) -> float:
    """Σ ((a[k+1] − a[k])/Δt)² Δt over a uniform series: ∫ȧ² dt by forward differences."""
    t, a = uniform(t_s, angle, "gamma")
    dt = float(np.median(np.diff(t)))
    rate = np.diff(a) / dt
    return float(np.sum(rate**2) * dt)


def motor_energy(t_s: np.ndarray, gamma_gear_deg: np.ndarray) -> Energy:
    """E of eq. (22) from the logged gear angle [deg] (see module doc for γ)."""
    t = np.asarray(t_s, dtype=float)
    g = np.asarray(gamma_gear_deg, dtype=float)
    if t.size < 2:
        raise SignalError("gamma", f"only {t.size} samples")
    e_gear = integral_rate_squared(t, np.deg2rad(g))
    dt = float(np.median(np.diff(t)))
    return Energy(GEAR_RATIO**2 * e_gear, e_gear, float(t[-1] - t[0]), 1.0 / dt,
                  float(np.sum(np.abs(np.diff(g)))))
