"""EEPROM v2 written record by record (SPEC.md): a reset mid-dive keeps what was logged."""

from __future__ import annotations

import struct

from _sitl import dive, pair

from ada_ground.sim.agent import SimAgent
from ada_ground.sitl.agent import SitlAgent
from firmware_protocol import eeprom_v1, eeprom_v2
from firmware_protocol.dive import DiveState


def into_dive(agent: SimAgent | SitlAgent, loops: int) -> None:
    agent.step()
    agent.arm()
    agent.start_dive()
    while agent.state != DiveState.DIVING:
        agent.step()
    for _ in range(loops - 1):
        agent.step()


def test_while_diving_the_eeprom_holds_the_records_so_far_on_both_agents():
    agents = pair({"DIVE_DURATION": 20.0}, "paper", seed=1)
    for agent in agents:
        into_dive(agent, 400)  # 10 s: records of loops 0, 20, ..., 380
        log = eeprom_v2.decode(agent.logs()[1])
        assert log.n_records == 20
    assert agents[0].logs()[1] == agents[1].logs()[1]


def test_a_reset_mid_dive_keeps_every_record_logged():
    sim, sitl = pair({"DIVE_DURATION": 20.0}, "paper", seed=1)
    for agent in (sim, sitl):
        into_dive(agent, 241)
    sitl.power_cycle()
    sim.reboot()  # the simulated agent's power cycle
    for agent in (sim, sitl):
        assert agent.state == DiveState.IDLE and set(agent.logs()) == {1}  # RAM log lost
        assert eeprom_v2.decode(agent.logs()[1]).n_records == 13  # loops 0 .. 240
    assert sim.logs() == sitl.logs()


def test_v1_is_written_once_at_the_end_as_the_published_sketch():
    sim, sitl = pair({"DIVE_DURATION": 3.0}, "ada-affl-2017", seed=2)
    for agent in (sim, sitl):
        dive(agent)
        first = agent.logs()[1]
        assert eeprom_v1.decode(first).n_records == 6
        agent.disarm()
        into_dive(agent, 30)
        assert agent.logs()[1] == first  # the old image stays until the dive ends
    sitl.power_cycle()
    sim.reboot()
    assert sim.logs() == sitl.logs() == {1: first}


def _sealed(n_records: int = 5) -> bytes:
    agent = SitlAgent({"DIVE_DURATION": n_records * 0.5}, seed=4)
    dive(agent)
    image = agent.logs()[1]
    assert eeprom_v2.decode(image).n_records == n_records
    return image


def test_a_record_torn_from_its_crc_is_counted_in_at_boot():
    image = bytearray(_sealed(5))
    rec = bytes(eeprom_v2.decode(bytes(image)).counts[-1].astype("<i2").tobytes())
    image[64 + 5 * 12: 64 + 6 * 12] = rec  # the 6th record landed, count and CRC did not
    agent = SitlAgent(seed=4)
    agent.load_eeprom(bytes(image))
    agent.power_cycle()
    log = eeprom_v2.decode(agent.logs()[1])
    assert log.n_records == 6 and bytes(log.counts[5].astype("<i2").tobytes()) == rec


def test_a_count_torn_from_its_crc_is_resealed_at_boot():
    image = bytearray(_sealed(5))
    struct.pack_into("<H", image, 10, 4)  # a count that disagrees with the CRC
    agent = SitlAgent(seed=4)
    agent.load_eeprom(bytes(image))
    agent.power_cycle()
    assert eeprom_v2.decode(agent.logs()[1]).n_records == 5  # record 5 is written: in
