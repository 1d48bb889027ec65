"""Plan files: the shipped plans load; unknown keys and out-of-range values are one clear
error naming the key and what is allowed."""

from pathlib import Path

import pytest

from ada_ground.errors import UsageError
from ada_ground.sim.plan import PlanError, load_plan, parse_plan

PLANS = Path(__file__).resolve().parent.parent / "plans"


def test_shipped_plans() -> None:
    hold = load_plan(PLANS / "hold.toml")
    assert hold.params["PROF_KIND"] == 0 and hold.params["PROF_DEPTH"] == 0.25
    assert hold.trials == 4 and hold.controller == "affl"
    sine = load_plan(PLANS / "sine.toml")
    assert sine.params["PROF_AMPL"] == 0.2 and sine.params["PROF_PERIOD"] == 30.0
    waves = load_plan(PLANS / "waves.toml")
    assert waves.params["PROF_KIND"] == 3
    assert waves.plant["wave_height_m"] == 0.2 and waves.plant["wave_period_s"] == 1.5


@pytest.mark.parametrize("doc,needle", [
    ({"nope": 1}, "nope: unknown key (allowed:"),
    ({"gains": {"CTRL_LAMBDA": 9.0}}, "gains.CTRL_LAMBDA: 9.0 is out of range (allowed 0.05 .. 5"),
    ({"gains": {"XYZ": 1}}, "gains.XYZ: unknown parameter"),
    ({"plant": {"drag_coef": 5}}, "plant.drag_coef: 5 is out of range (allowed 0 .. 2"),
    ({"plant": {"cd": 1}}, "plant.cd: unknown key"),
    ({"profile": {"kind": "zigzag"}}, "profile.kind: 'zigzag' (allowed: hold, sine"),
    ({"profile": {"depth_m": 20}}, "profile.depth_m: 20 is out of range (allowed 0 .. 10 m"),
    ({"controller": {"kind": "pid"}}, "controller.kind: 'pid' (allowed: fl, affl)"),
    ({"duration_s": 100}, "duration_s: 100 is out of range (allowed 1 .. 64 s"),
    ({"disturbance": {"wave_height_m": 2}}, "disturbance.wave_height_m: 2 is out of range"),
    ({"trials": "many"}, "trials: 'many' is not a number"),
    ({"personality": "x"}, "personality: 'x' (allowed: paper, ada-affl-2017)"),
])
def test_errors_name_key_and_range(doc: dict, needle: str) -> None:
    with pytest.raises(PlanError) as info:
        parse_plan(doc, "p.toml")
    assert needle in str(info.value)
    assert isinstance(info.value, UsageError)


def test_syntax_error_names_file(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("trials = = 3\n")
    with pytest.raises(PlanError, match="bad.toml"):
        load_plan(bad)
