"""Plan upload is all-or-nothing; start / abort / status over sim://."""

from __future__ import annotations

import pytest

from ada_ground.sim.plan import PlanError, load_plan
from ada_ground.station import dive, params
from ada_ground.station.errors import AgentBusyError, DiveUploadError
from ada_ground.station.link import Link
from firmware_protocol.dive import DiveState
from firmware_protocol.errors import ParamError
from tests._ground import FilterWire, agent_of, fast_url


def test_upload_sets_every_plan_parameter_and_reads_back(firmware):
    values = dict(load_plan("sine").params)
    with Link.open(fast_url(firmware)) as link:
        link.connect()
        result = dive.upload(link, values)
        assert result.changed  # the sine plan differs from the defaults
        held = agent_of(link).params
        assert all(held[n] == pytest.approx(v, rel=1e-6) for n, v in values.items())


def test_a_failed_upload_restores_what_was_written(firmware):
    before_plan = {"CTRL_LAMBDA": 1.5, "PROF_AMPL": 0.3, "PROF_DEPTH": 0.6}
    inner = Link.open(fast_url(firmware)).port
    wire = FilterWire(inner, lambda f: f[7] == 23 and b"PROF_DEPTH" in f)
    with Link(wire, name="faulty") as link:
        link.connect()
        before = params.fetch_all(link)
        with pytest.raises(DiveUploadError, match="restored to their previous values"):
            dive.upload(link, before_plan)
        after = params.fetch_all(link)
        assert agent_of(link).params["CTRL_LAMBDA"] == pytest.approx(0.8)
    assert after == before


def test_bad_values_and_bad_plans_are_refused_before_sending(tmp_path, firmware):
    bad = tmp_path / "bad.toml"
    bad.write_text('[profile]\nkind = "hold"\ndepth_m = 99\n')
    with pytest.raises(PlanError, match="profile.depth_m"):
        load_plan(bad)
    with Link.open(fast_url(firmware)) as link:
        link.connect()
        with pytest.raises(ParamError):
            dive.upload(link, {"CTRL_LAMBDA": 1.0, "LOG_RATE": 3.0})
        assert agent_of(link).params["CTRL_LAMBDA"] == pytest.approx(0.8)


def test_start_abort_status(firmware):
    with Link.open(fast_url(firmware)) as link:
        link.connect()
        st = dive.status(link)
        assert st.state == DiveState.IDLE and st.identity is not None
        dive.start(link, wait_diving_s=15.0)
        assert link.session.state == DiveState.DIVING
        with pytest.raises(AgentBusyError, match="diving"):
            dive.upload(link, {"CTRL_LAMBDA": 1.0})
        dive.abort(link)
        dive.wait_for_state(link, DiveState.SURFACED, 20.0)
        st = dive.status(link)
        assert st.telemetry["z_d_m"] == pytest.approx(0.25)
