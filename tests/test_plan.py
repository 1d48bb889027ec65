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


def test_sketch_constants_by_their_names_are_converted_phi_s_times_m(tmp_path):
    from ada_ground.sim.plan import load_plan

    p = tmp_path / "pub.toml"
    p.write_text('personality = "ada-affl-2017"\n[sketch]\nphi_s = 1.0\nPhi = 0.5\na = 0.03\n'
                 'maxoveralltime = 64000\nk = 0.0\n')
    plan = load_plan(p)
    assert plan.params["CTRL_PHI"] == pytest.approx(0.37577)  # CTRL_PHI = phi_s * m_K
    assert plan.params["CTRL_FUZZ_W"] == 0.5 and plan.params["CTRL_ALPHA"] == 0.03
    assert plan.params["DIVE_DURATION"] == 64.0
    p.write_text("[sketch]\nk = 0.5\n")
    with pytest.raises(PlanError, match="sketch.k: 0.5 differs from the build's 0"):
        load_plan(p)
    p.write_text("[sketch]\nphi = 1\n")
    with pytest.raises(PlanError, match="sketch.phi: not a constant of the published sketch"):
        load_plan(p)
    p.write_text("[gains]\nCTRL_ALPHA = 0.05\n[sketch]\na = 0.03\n")
    with pytest.raises(PlanError, match="set twice"):
        load_plan(p)


def test_the_published_start_plans_start_pressed_under_water():
    from ada_ground.sim.batch import simulate_plan
    from ada_ground.sim.plan import load_plan

    for name in ("hold-2017", "sine-2017"):
        plan = load_plan(name)
        assert plan.params["DIVE_START"] == 1 and plan.params["DIVE_START_P"] == 1050
        assert plan.plant["z0_m"] >= (105000 - 101325) / (998.2 * 9.81)  # P >= 1050 mbar
    res = simulate_plan(load_plan("hold-2017"), trials=1)
    from ada_ground.sim import firmware as F
    rec = res.records[0]
    assert rec[0, F.R_Z] == pytest.approx(0.40)  # released where it was held
    assert abs(rec[0, F.R_ZM]) < 2e-3  # depth is zeroed at the start point


def test_a_pressure_start_that_never_triggers_is_refused(tmp_path):
    p = tmp_path / "shallow.toml"
    p.write_text('[start]\nmode = "pressure"\npressure_mbar = 1050\nheld_depth_m = 0.2\n')
    with pytest.raises(PlanError, match=r"start.held_depth_m: .*never starts .* >= 0\.375 m"):
        load_plan(p)
