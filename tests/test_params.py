"""The parameter table: names, defaults, validation messages."""

import math

import pytest

from firmware_protocol import ParamError
from firmware_protocol.params import BY_NAME, NAME_RE, PARAMS, complete, log_decimation, spec


def test_names_are_mavlink_param_ids() -> None:
    assert len({p.name for p in PARAMS}) == len(PARAMS)
    for p in PARAMS:
        assert len(p.name) <= 16 and NAME_RE.match(p.name)


def test_published_firmware_constants_are_defaults() -> None:
    assert BY_NAME["CTRL_LAMBDA"].default == 0.8
    assert BY_NAME["MODEL_MASS"].default == 0.37577
    assert BY_NAME["ACT_STEP_RATE"].default == 2500
    assert log_decimation(complete({})) == 20


@pytest.mark.parametrize("name,value,needle", [
    ("CTRL_LAMBDA", 9.0, "0.05 .. 5 1/s"),
    ("CTRL_LAMBDA", math.nan, "not finite"),
    ("CTRL_FUZZ_N", 4, "one of 3, 5, 7"),
    ("CTRL_KIND", 0.5, "whole number"),
    ("LOG_RATE", 3.0, "divide the 40 Hz loop"),
    ("NOPE", 1.0, "unknown parameter"),
])
def test_bad_values_name_parameter_and_range(name: str, value: float, needle: str) -> None:
    with pytest.raises(ParamError) as info:
        spec(name).check(value) if name in BY_NAME else spec(name)
    assert name in str(info.value) and needle in str(info.value)
