"""The firmware builds ADA runs: personality names, build names, the published constants.

A *personality* is the arithmetic of the control law (SPEC.md "Parameters"):

- ``paper``: the law as the paper writes it (eqs. 4, 6, 7, 11, 13), EEPROM v2;
- ``ada-affl-2017``: the published sketch's arithmetic (shared/firmware-facts.md:
  float, un-normalised memberships, the units quirk, 1 mbar = 1 cm), EEPROM v1.

The *build name* is what AUTOPILOT_VERSION.flight_custom_version carries (8 ASCII
bytes), so the ground station knows which arithmetic produced a log.
"""

from __future__ import annotations

from collections.abc import Mapping

from firmware_protocol.errors import ProtocolError
from firmware_protocol.params import complete

PAPER = "paper"
AFFL_2017 = "ada-affl-2017"
PERSONALITIES: tuple[str, ...] = (PAPER, AFFL_2017)
BUILD_NAMES: dict[str, str] = {PAPER: "paper", AFFL_2017: "affl2017"}
_PERSONALITY_OF_BUILD = {build: pers for pers, build in BUILD_NAMES.items()}
for _build in BUILD_NAMES.values():
    assert len(_build) <= 8, _build

# The constants the published sketch was compiled with, as parameter overrides: with the
# ada-affl-2017 arithmetic they run exactly the published build (phi = 0: plain FL; the
# dive starts when pressed to P >= 1050 mbar; the sensor converts at OSR 256).
PUBLISHED_BUILD: dict[str, float] = {
    "CTRL_KIND": 1.0,
    "CTRL_LAMBDA": 0.8,
    "CTRL_PHI": 0.0,
    "CTRL_FUZZ_W": 0.5,
    "CTRL_FUZZ_N": 7.0,
    "CTRL_ALPHA": 0.03,
    "MODEL_MASS": 0.37577,
    "MODEL_RHO": 1000.0,
    "OBS_RHO": 10.0,
    "OBS_TAU": 0.2,
    "ACT_STEP_RATE": 2500.0,
    "PROF_KIND": 0.0,
    "PROF_DEPTH": 0.25,
    "DIVE_DURATION": 64.0,
    "DIVE_START": 1.0,
    "DIVE_START_P": 1050.0,
    "LOG_RATE": 2.0,
    "SENS_OSR": 256.0,
}
PUBLISHED_PERSONALITY = AFFL_2017

# A fresh ada-affl-2017 agent: the table's defaults (which serve ``paper``, from its sweep)
# with the sketch's actuator constant, fuzzy width and OSR, and phi from the ada-affl-2017
# sweep (docs/validation.md), so that AFFL adapts; CTRL_PHI = 0 gives the published build.
FACTORY_2017: dict[str, float] = {"CTRL_ALPHA": 0.03, "CTRL_FUZZ_W": 0.5, "CTRL_PHI": 0.3,
                                  "SENS_OSR": 256.0}


def check_personality(name: object) -> str:
    """``name`` if it is a personality, else :class:`ProtocolError` listing the allowed."""
    if name not in PERSONALITIES:
        raise ProtocolError(f"personality {name!r} is not one of {', '.join(PERSONALITIES)}")
    return str(name)


def build_name(personality: str) -> str:
    """The AUTOPILOT_VERSION build name of a personality (``ada-affl-2017`` -> ``affl2017``)."""
    return BUILD_NAMES[check_personality(personality)]


def personality_of_build(build: str) -> str | None:
    """The personality a build name stands for, None for a build we do not know."""
    return _PERSONALITY_OF_BUILD.get(build)


def factory_params(personality: str, params: Mapping[str, float] | None = None
                   ) -> dict[str, float]:
    """A full snapshot for a fresh agent of ``personality`` with ``params`` on top:
    ``paper`` starts from the table's defaults, ``ada-affl-2017`` from the table
    overlaid with :data:`FACTORY_2017`."""
    base = dict(FACTORY_2017) if check_personality(personality) == AFFL_2017 else {}
    base.update(dict(params or {}))
    return complete(base)
