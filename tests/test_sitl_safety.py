"""Safety (SPEC.md "Safety"): each check on the SITL firmware, and on the Python agent
where the simulator can make the fault, with the same outcome in the same loop."""

from __future__ import annotations

import re

import pytest
from _sitl import dive, pair
from pymavlink.dialects.v20 import common as mavlink

from ada_ground.errors import AdaGroundError
from ada_ground.sim.agent import SimAgent
from ada_ground.sitl.agent import SitlAgent
from firmware_protocol import eeprom_v1, ramlog
from firmware_protocol.dive import DiveState


def texts(agent: SimAgent | SitlAgent) -> list[str]:
    """The safety STATUSTEXTs the agent sent (SITL: parsed from its serial bytes)."""
    if isinstance(agent, SimAgent):
        return agent.take_notices()
    mav = mavlink.MAVLink(None)
    out = []
    for b in agent.data_to_send():
        msg = mav.parse_char(bytes([b]))
        if msg is not None and msg.get_type() == "STATUSTEXT" and msg.text.startswith("SAFETY"):
            out.append(msg.text)
    return out


def run_both(params, personality="ada-affl-2017", seed=5):
    sim, sitl = pair(params, personality, seed)
    trace = [dive(a) for a in (sim, sitl)]
    return sim, sitl, trace


def test_maximum_depth_surfaces_at_once_on_both_agents():
    sim, sitl, (ta, tb) = run_both({"SAFE_DEPTH_MAX": 0.12})
    assert ta == tb
    (text,) = texts(sitl)
    assert texts(sim) == [text]
    assert text.startswith("SAFETY depth 12") and text.endswith("> max 120 mm: surfacing")
    assert len(text) <= 50
    assert sim.logs() == sitl.logs()
    z = ramlog.to_frame(ramlog.decode(sitl.logs()[2]))["z_m"]
    assert z.iloc[-1] > 0.12 and (z.iloc[:-1] <= 0.12).all()  # the loop past it is the last


def test_dive_timeout_ends_the_dive_by_the_clock():
    sim, sitl, (ta, tb) = run_both({"SAFE_TIMEOUT": 5.0})
    assert ta == tb and sim.logs() == sitl.logs()
    assert texts(sitl) == texts(sim) == ["SAFETY dive timeout 5 s: surfacing"]
    assert ramlog.decode(sitl.logs()[2]).n_records == 200  # 5 s at 40 Hz
    assert eeprom_v1.decode(sitl.logs()[1]).n_records == 10


def test_an_implausible_pressure_ends_the_dive_before_its_loop_is_logged():
    sim, sitl, (ta, tb) = run_both({"SAFE_P_MAX": 1020.0})  # ~7 cm below the surface
    assert ta == tb and sim.logs() == sitl.logs()
    (text,) = texts(sitl)
    assert texts(sim) == [text] and text.startswith("SAFETY pressure 102")
    assert text.endswith("mbar implausible: surfacing")
    assert sitl.state == DiveState.SURFACED


def test_an_implausible_pressure_refuses_the_dive():
    for agent in pair({"SAFE_P_MAX": 1000.0}, "paper", 1):  # the surface reads 1013 mbar
        agent.step()
        with pytest.raises(AdaGroundError, match="SAFETY pressure 1013 mbar implausible: no dive"):
            agent.arm()
        assert agent.state == DiveState.IDLE


def test_a_dead_sensor_while_armed_goes_back_to_idle():
    agent = SitlAgent(seed=2)
    agent.step()
    agent.arm()
    agent.step()
    agent.io.fault_adc_zero = 1  # every conversion reads 0
    agent.step()
    assert agent.state == DiveState.IDLE
    (text,) = texts(agent)  # counts of 0 compensate to some pressure; the counts are the fault
    assert re.fullmatch(r"SAFETY pressure -?\d+ mbar implausible: no dive", text)


def test_a_frozen_sensor_ends_the_dive():
    agent = SitlAgent({"SAFE_FROZEN_N": 10}, seed=2)
    agent.step()
    agent.arm()
    agent.start_dive()
    while agent.state != DiveState.DIVING:
        agent.step()
    for _ in range(40):
        agent.step()
    agent.sensor_override = (agent.io.d1, agent.io.d2)  # the sensor stops converting
    n = 0
    while agent.state == DiveState.DIVING:
        agent.step()
        n += 1
    assert n == 10  # the 10th identical pair in a row is the fault
    assert texts(agent) == ["SAFETY pressure frozen: surfacing"]
    # the loop that began the dive, 40 more, 9 frozen ones before the fault
    assert ramlog.decode(agent.logs()[2]).n_records == 1 + 40 + 9


def test_a_lost_end_switch_stops_homing_on_both_agents():
    """SAFE_HOME_STEPS below the way to the switch: both agents give up in the same loop."""
    sim, sitl = pair({"SAFE_HOME_STEPS": 100}, "paper", 1)
    seen = []
    for agent in (sim, sitl):
        agent.step()
        agent.arm()
        seen.append([(agent.step(), agent.state)[1] for _ in range(5)])
        assert texts(agent) == ["SAFETY end switch not found: motor stopped"]
    assert seen[0] == seen[1] == [DiveState.ARMED] * 2 + [DiveState.IDLE] * 3  # 62 + 63 >= 100


def test_a_broken_end_switch_wire_stops_the_motor():
    agent = SitlAgent(seed=1)
    agent.io.fault_end_switch = 1  # the switch never closes
    agent.step()
    agent.arm()
    for _ in range(400):
        agent.step()
    assert agent.state == DiveState.IDLE
    assert texts(agent) == ["SAFETY end switch not found: motor stopped"]
    count = agent.io.count
    for _ in range(40):
        agent.step()
    assert agent.io.count == count and agent.io.rack_pos == 0  # no more pulses
    agent.io.fault_end_switch = 0  # repaired: arming homes again
    agent.arm()
    for _ in range(400):
        agent.step()
    assert agent.state == DiveState.ARMED and agent.io.count == 4900


def test_the_defaults_never_act_in_a_tank_dive():
    sim, sitl, (ta, tb) = run_both({}, personality="paper", seed=1)
    assert texts(sim) == texts(sitl) == []
    assert ramlog.decode(sitl.logs()[2]).n_records == 2560
