"""The stepper through the gear: step size, rate limit (travel time), end stops, homing;
the step response of the 'lag' actuator is a rate-limited ramp that stops on the step."""

import numpy as np
import pytest

from ada_ground.control.hardware import (
    HOME_COUNT,
    MAX_COUNT,
    STEP_DEG,
    SURFACE_COUNT,
    V_STROKE_M3,
)
from ada_ground.control.stepping import gamma_of_count, step_budget, steps_paper
from ada_ground.sim.actuator import (
    COUNT,
    HOMING,
    POS,
    homing_steps,
    move,
    new_actuator,
    surfacing_steps,
    volume_of_pos,
)


def test_step_is_one_cubic_millimetre() -> None:
    assert STEP_DEG == 0.01171875
    dv = volume_of_pos(5001) - volume_of_pos(5000)
    assert dv == pytest.approx(V_STROKE_M3 * STEP_DEG / 57.5)
    assert dv == pytest.approx(1.0e-9, rel=0.01)
    assert volume_of_pos(HOME_COUNT) == pytest.approx(-V_STROKE_M3 * 0.078125 / 57.5)


@pytest.mark.parametrize("rate,seconds", [(2500.0, 3.93), (21300.0, 0.46)])
def test_full_travel_time(rate: float, seconds: float) -> None:
    """Full stroke -57.5 .. +57.5 deg: 3.9 s at the sketch's 2500 steps/s, 0.46 s at the
    paper's rate (firmware-facts: 'full travel ~3.9 s'; paper: 'takes 0.46 s')."""
    act = new_actuator(0)
    k = 0
    while act[POS] < MAX_COUNT:
        g = gamma_of_count(int(act[COUNT]))
        move(act, steps_paper(57.6, g, int(act[COUNT]), step_budget(k, rate, 0.025)))
        k += 1
    assert k * 0.025 == pytest.approx(seconds, abs=0.03)


def test_step_response_is_a_ramp_that_stops_on_target() -> None:
    act = new_actuator(HOME_COUNT)
    target = gamma_of_count(HOME_COUNT) + 10.0  # 853.3 steps
    trace = []
    for k in range(40):
        g = gamma_of_count(int(act[COUNT]))
        move(act, steps_paper(target, g, int(act[COUNT]), step_budget(k, 2500.0, 0.025)))
        trace.append(gamma_of_count(int(act[COUNT])))
    trace = np.array(trace)
    rate = np.diff(trace[:10]) / 0.025
    assert np.all(np.abs(rate - 2500 * STEP_DEG) < 63 * STEP_DEG / 0.025 - 2500 * STEP_DEG + 1e-9)
    assert abs(trace[-1] - target) <= STEP_DEG / 2  # quantised to one step
    assert np.argmax(trace >= target - STEP_DEG) == pytest.approx(853 / 62.5, abs=1)


def test_end_stops_and_switch() -> None:
    act = new_actuator(MAX_COUNT - 5)
    move(act, 20)
    assert act[POS] == MAX_COUNT and act[COUNT] == MAX_COUNT + 15  # steps lost at the stop
    act = new_actuator(30)
    move(act, -50)
    assert act[POS] == 0 and act[COUNT] == 0  # the switch zeroes the counter


def test_homing_then_surfacing() -> None:
    act = new_actuator(7000)
    act[HOMING] = 0
    k = 0
    while act[HOMING] < 2:
        move(act, homing_steps(act, step_budget(k, 2500.0, 0.025)))
        k += 1
    assert act[COUNT] == HOME_COUNT == act[POS]
    assert gamma_of_count(HOME_COUNT) == pytest.approx(-0.078125)
    assert k * 0.025 == pytest.approx((7000 + 4900) / 2500, abs=0.1)
    while act[COUNT] != SURFACE_COUNT:
        move(act, surfacing_steps(act, 62))
    assert gamma_of_count(SURFACE_COUNT) == pytest.approx(47.96875)
