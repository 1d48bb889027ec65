"""Station parameter operations over sim://: list, get, set with echo check, files."""

from __future__ import annotations

import pytest

from ada_ground.station import params
from ada_ground.station.errors import AgentBusyError, ParamFileError, ParamSetError
from ada_ground.station.link import Link
from firmware_protocol.errors import ParamError
from firmware_protocol.params import PARAMS, defaults
from tests._ground import FilterWire, agent_of, fast_url


@pytest.fixture()
def link(firmware):
    with Link.open(fast_url(firmware)) as lk:
        lk.connect()
        yield lk


def test_list_gives_the_whole_table_in_order(link):
    values = params.fetch_all(link)
    assert list(values) == [p.name for p in PARAMS]
    assert values == defaults()  # shortest float32 text reads back as the table's value


def test_get_and_set_confirmed_by_echo(link):
    assert params.get(link, "CTRL_LAMBDA") == 0.8
    assert params.set_one(link, "CTRL_LAMBDA", 1.25) == 1.25
    assert agent_of(link).params["CTRL_LAMBDA"] == pytest.approx(1.25)
    assert params.get(link, "CTRL_LAMBDA") == 1.25


def test_values_are_checked_before_anything_is_sent(link):
    sent = link.session.stats.frames_sent
    with pytest.raises(ParamError, match=r"out of range \(allowed 0\.05 \.\. 5 1/s\)"):
        params.set_one(link, "CTRL_LAMBDA", 50)
    with pytest.raises(ParamError, match="unknown parameter"):
        params.set_one(link, "NO_SUCH", 1)
    with pytest.raises(ParamError, match="one of 3, 5, 7"):
        params.set_many(link, {"CTRL_LAMBDA": 1.0, "CTRL_FUZZ_N": 4})
    assert link.session.stats.frames_sent - sent <= 1  # at most a heartbeat


def test_set_without_echo_fails_after_three_sends(firmware):
    inner = Link.open(fast_url(firmware)).port
    wire = FilterWire(inner, lambda f: f[7] == 23)  # every PARAM_SET is lost
    with Link(wire, name="faulty") as lk:
        lk.connect()
        with pytest.raises(ParamSetError, match="not confirmed after 3 sends"):
            params.set_one(lk, "CTRL_LAMBDA", 1.0, timeout_s=0.3)
        assert wire.dropped == 3


def test_set_refused_while_diving(link):
    from ada_ground.station import dive
    from firmware_protocol.dive import DiveState

    dive.start(link)
    dive.wait_for_state(link, DiveState.DIVING, 15.0)
    with pytest.raises(AgentBusyError, match="diving"):
        params.set_one(link, "CTRL_LAMBDA", 1.0)


def test_file_round_trip_in_mavproxy_format(link, tmp_path):
    values = params.fetch_all(link)
    path = tmp_path / "ada.parm"
    params.write_file(path, values)
    text = path.read_text().splitlines()
    assert text[0] == "CTRL_KIND        1" and "CTRL_LAMBDA      0.8" in text
    assert params.read_file(path) == values


def test_qgroundcontrol_files_and_bad_lines(tmp_path):
    qgc = tmp_path / "qgc.params"
    qgc.write_text("# Onboard parameters for Vehicle 1\n#\n# Vehicle-Id Component-Id Name "
                   "Value Type\n1\t1\tCTRL_LAMBDA\t1.5\t9\n1\t1\tSENS_OSR\t1024\t6\n")
    assert params.read_file(qgc) == {"CTRL_LAMBDA": 1.5, "SENS_OSR": 1024.0}
    bad = tmp_path / "bad.parm"
    bad.write_text("CTRL_LAMBDA 0.9\nPROF_DEPTH 99\n")
    with pytest.raises(ParamFileError, match=r"bad.parm:2: parameter PROF_DEPTH: .*0 \.\. 10 m"):
        params.read_file(bad)


def test_diff_names_what_differs(link, tmp_path):
    path = tmp_path / "f.parm"
    path.write_text("CTRL_LAMBDA 0.8\nPROF_DEPTH 0.5\n")
    diffs = params.diff(params.fetch_all(link), params.read_file(path))
    assert [(d.name, d.agent, d.file) for d in diffs] == [("PROF_DEPTH", 0.25, 0.5)]
