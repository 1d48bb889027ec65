"""SimAgent as docs/architecture.md promises it: the state machine, parameters, and the raw
log images the device stores (EEPROM v2 + RAM log for paper, EEPROM v1 + RAM log for
ada-affl-2017), decoded by firmware_protocol."""

import dataclasses

import numpy as np
import pytest

from ada_ground.sim.agent import AgentBusyError, SimAgent, Telemetry
from firmware_protocol import DiveState, ParamError, eeprom_v1, eeprom_v2, ramlog


def _run_until(agent: SimAgent, state: DiveState, limit: int = 6000) -> Telemetry:
    for _ in range(limit):
        tel = agent.step()
        if tel.state == state:
            return tel
    raise AssertionError(f"never reached {state.name}")


@pytest.fixture(scope="module", params=["paper", "ada-affl-2017"])
def finished(request: pytest.FixtureRequest) -> SimAgent:
    agent = SimAgent({"DIVE_DURATION": 10.0}, personality=request.param, seed=2)
    agent.arm()
    agent.start_dive()
    _run_until(agent, DiveState.SURFACED)
    return agent


def test_state_machine_and_telemetry() -> None:
    agent = SimAgent({"DIVE_DURATION": 5.0}, seed=1)
    assert agent.dt_s == 0.025 and agent.state == DiveState.IDLE
    tel = agent.step()
    assert isinstance(tel, Telemetry) and dataclasses.is_dataclass(tel)
    assert tel.pressure_pa > 100_000 and tel.temperature_c == 20.0
    with pytest.raises(AgentBusyError):
        agent.start_dive()  # not armed
    agent.arm()
    assert agent.state == DiveState.ARMED
    agent.start_dive()
    tel = _run_until(agent, DiveState.DIVING)
    assert tel.gamma_deg == pytest.approx(-0.078125, abs=1.0)  # homed, then the law
    with pytest.raises(AgentBusyError, match="diving"):
        agent.set_param("CTRL_LAMBDA", 0.5)
    with pytest.raises(AgentBusyError):
        agent.erase_logs()
    tel = _run_until(agent, DiveState.SURFACING)
    assert tel.z_m > 0.05  # it went down
    _run_until(agent, DiveState.SURFACED)
    agent.disarm()
    assert agent.state == DiveState.IDLE


def test_params_are_validated() -> None:
    agent = SimAgent()
    assert agent.set_param("CTRL_LAMBDA", 0.5) == 0.5
    assert agent.params["CTRL_LAMBDA"] == 0.5
    with pytest.raises(ParamError, match="0.05 .. 5"):
        agent.set_param("CTRL_LAMBDA", 9.0)
    with pytest.raises(ParamError, match="unknown"):
        agent.set_param("NOPE", 1.0)
    assert SimAgent(personality="ada-affl-2017").params["CTRL_ALPHA"] == 0.03


def test_logs_decode(finished: SimAgent) -> None:
    logs = finished.logs()
    assert set(logs) == {1, 2}
    assert len(logs[1]) == 2048
    ram = ramlog.decode(logs[2])
    assert ram.n_records == 400  # 10 s at 40 Hz
    rec = finished.last_dive_records()
    np.testing.assert_array_equal(ram.samples[:, 0], rec[:, 8].astype(np.float32))
    if finished.personality == "paper":
        v2 = eeprom_v2.decode(logs[1])
        assert v2.n_records == 20 and v2.layout == 1
        frame = eeprom_v2.to_frame(v2)
        assert "d_hat_n_s" in frame.columns
    else:
        v1 = eeprom_v1.decode(logs[1])
        assert v1.n_records == 20
        np.testing.assert_array_equal(v1.counts[:, 0],
                                      eeprom_v1.truncate(rec[::20, 8].astype(np.float32)))
    assert np.all(rec[:, 1] >= 0)  # true depth: it cannot fly


def test_erase_and_reboot(finished: SimAgent) -> None:
    agent = SimAgent({"DIVE_DURATION": 2.0}, personality=finished.personality, seed=4)
    assert set(agent.logs()) == {1} and agent.logs()[1] == b"\xff" * 2048
    agent.arm()
    agent.start_dive()
    _run_until(agent, DiveState.SURFACING)
    eeprom = agent.logs()[1]
    agent.reboot()
    assert agent.state == DiveState.IDLE
    assert agent.logs() == {1: eeprom}  # RAM log lost, EEPROM kept
    agent.erase_logs()
    assert agent.logs()[1] == b"\xff" * 2048


def test_abort_stores_partial_log() -> None:
    agent = SimAgent(personality="ada-affl-2017", seed=5)
    agent.arm()
    agent.start_dive()
    _run_until(agent, DiveState.DIVING)
    for _ in range(100):
        agent.step()
    agent.abort()
    assert agent.state == DiveState.SURFACING
    assert eeprom_v1.decode(agent.logs()[1]).n_records == 6  # loops 0, 20, ..., 100


def test_published_start_condition() -> None:
    """DIVE_START = 1: the dive starts by itself once P >= DIVE_START_P (held at 0.5 m)."""
    agent = SimAgent({"DIVE_START": 1, "DIVE_DURATION": 2.0}, personality="ada-affl-2017",
                     plant={"z0_m": 0.5})
    agent.arm()
    tel = _run_until(agent, DiveState.DIVING, limit=400)
    assert tel.pressure_pa >= 105_000
    assert abs(tel.z_m) < 0.01  # depth 0 is the start point in the published firmware
    shallow = SimAgent({"DIVE_START": 1}, personality="ada-affl-2017")
    shallow.arm()
    for _ in range(400):
        assert shallow.step().state == DiveState.ARMED


def test_raw_sensor_path() -> None:
    """raw_sensor=True: every loop's pressure comes from D1/D2 counts through the PROM."""
    from ada_ground.sim import ms5803

    agent = SimAgent({"DIVE_DURATION": 1.0}, raw_sensor=True, plant={"z0_m": 0.3})
    tel = agent.step()
    d1, d2 = agent.last_raw_counts
    p, t = ms5803.compensate(d1, d2)
    assert float(p) == tel.pressure_pa
    assert abs(tel.pressure_pa - (101325 + 998.2 * 9.81 * 0.3)) < 10  # 0.1 mbar
