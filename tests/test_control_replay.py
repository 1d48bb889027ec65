"""replay() runs the simulator's own kernels: over the logged 40 Hz depth it reproduces
the agent's d_hat and command exactly (ada-affl-2017 and paper alike)."""

import numpy as np
import pytest

from ada_ground.control.replay import COLUMNS, replay
from ada_ground.errors import UsageError
from ada_ground.sim import firmware as fw
from ada_ground.sim.agent import SimAgent
from firmware_protocol import DiveState, eeprom_v1, ramlog
from firmware_protocol.errors import ProtocolError


def _dive(personality: str, params: dict) -> SimAgent:
    agent = SimAgent(params, personality=personality, seed=7, plant={"trim_cm3": 0.4})
    agent.arm()
    agent.start_dive()
    for _ in range(4000):
        if agent.step().state == DiveState.SURFACING:
            break
    return agent


@pytest.fixture(scope="module", params=["paper", "ada-affl-2017"])
def dived(request: pytest.FixtureRequest) -> tuple[str, SimAgent]:
    params = {"DIVE_DURATION": 20.0, "CTRL_PHI": 0.3 if request.param != "paper" else 0.05}
    return request.param, _dive(request.param, params)


def test_replay_reproduces_logged_dhat_exactly(dived: tuple[str, SimAgent]) -> None:
    pers, agent = dived
    ram = ramlog.to_frame(ramlog.decode(agent.logs()[2]))
    out = replay(ram["t_s"].to_numpy(), ram["z_m"].to_numpy(), agent.params, pers)
    rec = agent.last_dive_records()
    assert tuple(out.columns) == COLUMNS
    assert len(out) == len(rec) == 800
    assert np.any(out["d_hat_n_s"].to_numpy() != 0)  # the adaptation ran
    np.testing.assert_array_equal(out["d_hat_n_s"].to_numpy(), rec[:, fw.R_DHAT])
    np.testing.assert_array_equal(out["alpha_cmd_deg"].to_numpy(), rec[:, fw.R_ALPHA])
    np.testing.assert_array_equal(out["sigma_m_s2"].to_numpy(), rec[:, fw.R_SIGMA])
    np.testing.assert_array_equal(out["zdot_m_s"].to_numpy(), rec[:, fw.R_ZDOT])


def test_replay_matches_the_eeprom_v1_alpha(dived: tuple[str, SimAgent]) -> None:
    pers, agent = dived
    if pers != "ada-affl-2017":
        pytest.skip("EEPROM v1 is the published personality's")
    ram = ramlog.to_frame(ramlog.decode(agent.logs()[2]))
    out = replay(ram["t_s"].to_numpy(), ram["z_m"].to_numpy(), agent.params, pers)
    v1 = eeprom_v1.decode(agent.logs()[1])
    want = eeprom_v1.truncate(out["alpha_cmd_deg"].to_numpy()[::20].astype(np.float32))
    np.testing.assert_array_equal(v1.counts[:, 2], want)


def test_replay_rejects_bad_input() -> None:
    with pytest.raises(UsageError, match="equal length"):
        replay(np.zeros(3), np.zeros(4), {}, "paper")
    with pytest.raises(UsageError, match="40 Hz"):
        replay(np.arange(5) * 0.1, np.zeros(5), {}, "paper")
    with pytest.raises(ProtocolError, match="personality"):
        replay(np.zeros(1), np.zeros(1), {}, "nope")
