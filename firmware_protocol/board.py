"""The board's fixed ranges that the log formats depend on (shared/firmware-facts.md).

Gear angle: the sketch derives it from its step counter, ``gamma = count * STEP_DEG -
ALPHA_MAX_DEG`` (0 at the end switch, MAX_COUNT at the upper stop); the commanded angle
alpha is clipped to +-ALPHA_MAX_DEG. Depth: ``z = (P - p0) / 100`` m from the MS5803-01BA,
whose full scale is SENSOR_MAX_MBAR. The observer's zdot is a low-pass of
``-rho * sat(...)`` and so never exceeds rho (10 1/s x 1 m boundary layer in the sketch).
``ada_ground.control.hardware`` imports these; nothing restates them.
"""

from __future__ import annotations

ALPHA_MAX_DEG = 57.5  # gear-wheel angle limit (alpha_max)
STEP_DEG = 18.0 / (256.0 * 6.0)  # gear angle per motor step, 0.01171875 deg (exact in binary)
MAX_COUNT = 9814  # mechanical upper stop: ceil(2 * 57.5 / STEP_DEG)
SENSOR_MAX_MBAR = 1300.0  # MS5803-01BA full scale (absolute)
DEPTH_PER_MBAR_M = 0.01  # the sketch's z = 10 (P - p0) / 1000: 1 mbar taken as 1 cm
SKETCH_OBS_RHO = 10.0  # the published sketch's observer gain: |zdot| <= 10 m/s
