"""The firmware's stepping rule and the step budget (firmware-facts.md "Stepper")."""

import numpy as np
import pytest

from ada_ground.control.hardware import STEP_DEG
from ada_ground.control.stepping import (
    apply_steps,
    gamma_of_count,
    step_budget,
    steps_2017,
    steps_paper,
)

f = np.float32


def test_budget_is_2500_steps_per_second() -> None:
    budgets = [step_budget(k, 2500.0, 0.025) for k in range(40)]
    assert set(budgets) == {62, 63}
    assert sum(budgets) == 2500  # one second


def test_sketch_rule_six_floor_plus_one() -> None:
    gamma = f(gamma_of_count(4900))
    # |alpha - gamma| = 0.5 deg -> 6 * floor(0.5 * 256 / 18) = 6 * 7 = 42, and i <= n -> 43
    assert steps_2017(gamma + f(0.5), gamma, 4900, 1000) == 43
    assert steps_2017(gamma - f(0.5), gamma, 4900, 1000) == -43
    # tiny difference: floor gives 0, still one step (the i <= n loop test)
    assert steps_2017(gamma + f(1e-4), gamma, 4900, 1000) == 1
    assert steps_2017(gamma, gamma, 4900, 1000) == 0
    assert steps_2017(gamma + f(30.0), gamma, 4900, 62) == 62  # time runs out


def test_sketch_end_switch() -> None:
    assert steps_2017(f(-57.5), f(gamma_of_count(100)), 100, 62) == -62
    assert steps_2017(f(-57.5), f(gamma_of_count(10)), 10, 62) == -10
    assert apply_steps(10, -12) == 0  # the switch holds the counter at 0


def test_paper_rule_rounds_without_extra_step() -> None:
    g = gamma_of_count(4900)
    assert steps_paper(g + 10 * STEP_DEG + 0.004, g, 4900, 1000) == 10
    assert steps_paper(g + 0.4 * STEP_DEG, g, 4900, 1000) == 0
    assert steps_paper(g - 200 * STEP_DEG, g, 4900, 62) == -62


def test_gamma_of_count() -> None:
    assert gamma_of_count(0) == -57.5
    assert gamma_of_count(4900) == pytest.approx(-0.078125)
    assert gamma_of_count(9000) == pytest.approx(47.96875)
