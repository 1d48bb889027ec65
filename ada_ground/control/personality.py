"""The two arithmetic flavours of the control law and the published build's constants."""

from __future__ import annotations

from collections.abc import Mapping

from ada_ground.errors import UsageError
from firmware_protocol.params import complete

PAPER = 0  # the law as the paper writes it (eqs. 4, 6, 7, 11, 13), float64, EEPROM v2
AFFL_2017 = 1  # the published sketch's arithmetic (firmware-facts.md), float32, EEPROM v1

NAMES: dict[str, int] = {"paper": PAPER, "ada-affl-2017": AFFL_2017}

# The constants the published sketch was compiled with, as parameter overrides:
# pass these (with ada-affl-2017) to run exactly the published build (phi = 0: plain FL).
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
    "LOG_RATE": 2.0,
    "SENS_OSR": 256.0,  # the sketch converts D1 and D2 at OSR 256 (0.065 mbar RMS noise)
}


# A fresh ada-affl-2017 agent: the table's defaults (which serve ``paper``, from its sweep)
# with the sketch's actuator constant and fuzzy width, and phi from the ada-affl-2017 sweep
# (docs/validation.md), so that AFFL adapts; CTRL_PHI = 0 gives the published build.
FACTORY_2017: dict[str, float] = {"CTRL_ALPHA": 0.03, "CTRL_FUZZ_W": 0.5, "CTRL_PHI": 0.3,
                                  "SENS_OSR": 256.0}


def factory_params(name: str, params: Mapping[str, float] | None = None) -> dict[str, float]:
    """A full snapshot for a fresh agent of personality ``name`` with ``params`` on top.

    paper starts from the table's defaults; ada-affl-2017 from the table overlaid with
    :data:`FACTORY_2017` (the sketch's a = 0.03 and Phi = 0.5, swept phi).
    """
    base = dict(FACTORY_2017) if personality_code(name) == AFFL_2017 else {}
    base.update(dict(params or {}))
    return complete(base)


def personality_code(name: str) -> int:
    """``"paper"`` -> 0, ``"ada-affl-2017"`` -> 1; anything else is a UsageError."""
    try:
        return NAMES[name]
    except KeyError:
        raise UsageError(
            f"unknown personality {name!r} (allowed: {', '.join(NAMES)})") from None


def personality_name(code: int) -> str:
    """Inverse of :func:`personality_code`."""
    for name, c in NAMES.items():
        if c == code:
            return name
    raise UsageError(f"unknown personality code {code!r}")
