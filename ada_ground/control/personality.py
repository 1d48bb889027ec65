"""The two arithmetic flavours of the control law as the integer codes the kernels take.

Names, build names and the published constants live in :mod:`firmware_protocol.builds`.
"""

from __future__ import annotations

from firmware_protocol import builds

PAPER = 0  # the law as the paper writes it (eqs. 4, 6, 7, 11, 13), float64, EEPROM v2
AFFL_2017 = 1  # the published sketch's arithmetic (firmware-facts.md), float32, EEPROM v1

CODES: dict[str, int] = {builds.PAPER: PAPER, builds.AFFL_2017: AFFL_2017}
assert set(CODES) == set(builds.PERSONALITIES)


def personality_code(name: str) -> int:
    """``"paper"`` -> 0, ``"ada-affl-2017"`` -> 1; anything else is a ProtocolError."""
    return CODES[builds.check_personality(name)]
