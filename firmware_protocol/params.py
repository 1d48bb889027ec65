"""The parameter table: every setpoint and gain ADA's firmware has, with its validation.

This table is the single source of truth for both sides of the link: the ground
station checks a value here before it sends it, the (simulated) firmware checks it
again before it accepts it. Names follow MAVLink's PARAM_VALUE rules (at most 16
characters, upper-case letters, digits and ``_``). Values are SI unless the unit says
otherwise. ``source`` says where each default comes from: ``firmware`` (the published
sketch, shared/firmware-facts.md), ``paper`` (Bessa et al. 2017), or ``ours``.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from enum import IntEnum

from firmware_protocol.errors import ParamError

REAL32 = "REAL32"
INT32 = "INT32"
NAME_RE = re.compile(r"^[A-Z][A-Z0-9_]{0,15}$")
LOOP_RATE_HZ = 40.0  # the depth loop, 25 ms (firmware: iterationtime)


class Controller(IntEnum):
    """CTRL_KIND values; ``label`` is the lower-case name meta.json and plans use."""

    FL = 0  # feedback linearisation, d_hat = 0 (eq. 4 with d_hat = 0)
    AFFL = 1  # adaptive fuzzy feedback linearisation (eqs. 4, 6, 7, 11, 13)

    @property
    def label(self) -> str:
        return self.name.lower()


class Profile(IntEnum):
    """PROF_KIND values: the desired depth trajectory z_d(t)."""

    HOLD = 0  # z_d = PROF_DEPTH
    SINE = 1  # z_d = PROF_DEPTH + PROF_AMPL * sin(2 pi t / PROF_PERIOD)
    STEPS = 2  # z_d alternates PROF_DEPTH, PROF_DEPTH + PROF_AMPL every PROF_PERIOD / 2
    ISOBAR = 3  # hold the pressure of PROF_DEPTH (same law as HOLD; waves move the isobar)

    @property
    def label(self) -> str:
        return self.name.lower()


class StartMode(IntEnum):
    """DIVE_START values."""

    COMMAND = 0  # start on MAV_CMD_MISSION_START
    PRESSURE = 1  # published firmware: start when P >= DIVE_START_P (agent pressed under water)


@dataclass(frozen=True, slots=True)
class ParamSpec:
    """One row of the table; ``choices`` restricts an INT32 to an enumeration."""

    name: str
    type: str
    default: float
    min: float
    max: float
    unit: str
    doc: str
    source: str
    choices: tuple[int, ...] | None = None

    def check(self, value: float) -> float:
        """Return ``value`` as this parameter stores it, or raise :class:`ParamError`."""
        return check_value(self, value)


def _p(name: str, typ: str, default: float, lo: float, hi: float, unit: str, doc: str,
       source: str, choices: tuple[int, ...] | None = None) -> ParamSpec:
    return ParamSpec(name, typ, default, lo, hi, unit, doc, source, choices)


PARAMS: tuple[ParamSpec, ...] = (
    # --- controller (eqs. 4, 6, 7, 11, 13)
    _p("CTRL_KIND", INT32, Controller.AFFL, 0, 1, "", "controller: 0 = FL (d_hat = 0), 1 = AFFL",
       "paper", tuple(Controller)),
    _p("CTRL_LAMBDA", REAL32, 0.8, 0.05, 5.0, "1/s", "control bandwidth lambda (eqs. 4, 7)",
       "firmware"),
    _p("CTRL_PHI", REAL32, 0.03, 0.0, 1000.0, "N/(s m/s^2)",
       "adaptation rate phi of eq. 11 (paper sweep; firmware builds 0.0, i.e. plain FL)",
       "ours"),
    _p("CTRL_FUZZ_W", REAL32, 0.05, 0.001, 10.0, "m/s^2",
       "fuzzy width Phi: the memberships span sigma in [-2 Phi, 2 Phi] (paper sweep; "
       "firmware 0.5)", "ours"),
    _p("CTRL_FUZZ_N", INT32, 7, 3, 15, "", "number of fuzzy sets n (odd)", "firmware",
       (3, 5, 7, 9, 11, 13, 15)),
    _p("CTRL_DELTA", REAL32, 0.1, 0.0, 100.0, "N/s",
       "projection bound delta on |D| (eq. 13; paper sweep); 0 disables projection", "ours"),
    _p("CTRL_ALPHA", REAL32, 40.0, 0.001, 100.0, "1/s",
       "actuator constant alpha of eq. 2 in the control law (paper sweep: the stepper "
       "reaches its target within one 25 ms loop; firmware 0.03)", "ours"),
    _p("MODEL_MASS", REAL32, 0.37577, 0.05, 5.0, "kg", "model mass m", "firmware"),
    _p("MODEL_RHO", REAL32, 1000.0, 900.0, 1100.0, "kg/m^3", "model water density rho",
       "firmware"),
    # --- sliding-mode observer for zdot and zddot (firmware: SMO)
    _p("OBS_RHO", REAL32, 10.0, 0.01, 1000.0, "1/s", "observer gain rho", "firmware"),
    _p("OBS_TAU", REAL32, 0.2, 0.001, 10.0, "s", "observer filter time constant tau",
       "firmware"),
    # --- actuator
    _p("ACT_STEP_RATE", REAL32, 2500.0, 10.0, 25000.0, "steps/s",
       "stepper rate (2500 = published firmware, ~21300 = paper's 0.46 s full swing)",
       "firmware"),
    # --- depth profile z_d(t)
    _p("PROF_KIND", INT32, Profile.HOLD, 0, 3, "", "profile: 0 hold, 1 sine, 2 steps, 3 isobar",
       "paper", tuple(Profile)),
    _p("PROF_DEPTH", REAL32, 0.25, 0.0, 10.0, "m", "profile depth (hold depth, sine centre)",
       "firmware"),
    _p("PROF_AMPL", REAL32, 0.2, 0.0, 5.0, "m", "sine amplitude or step height", "paper"),
    _p("PROF_PERIOD", REAL32, 30.0, 1.0, 3600.0, "s", "sine or step period", "paper"),
    # --- dive
    _p("DIVE_DURATION", REAL32, 64.0, 1.0, 3600.0, "s",
       "dive length; the agent surfaces after it or when its log is full", "firmware"),
    _p("DIVE_START", INT32, StartMode.COMMAND, 0, 1, "",
       "start: 0 on command, 1 when P >= DIVE_START_P (published firmware)", "ours",
       tuple(StartMode)),
    _p("DIVE_START_P", REAL32, 1050.0, 900.0, 2000.0, "mbar",
       "pressure that starts a dive when DIVE_START = 1", "firmware"),
    _p("LOG_RATE", REAL32, 2.0, 0.5, 40.0, "Hz",
       "EEPROM log rate; 40 / LOG_RATE must be a whole number", "firmware"),
    # --- sensor
    _p("SENS_OSR", INT32, 4096, 256, 4096, "", "MS5803 oversampling ratio",
       "ours", (256, 512, 1024, 2048, 4096)),
    # --- safety (SPEC.md "Safety"): each stops the dive or refuses it, with a STATUSTEXT;
    # the defaults never act in a dive of the tank the simulator models
    _p("SAFE_DEPTH_MAX", REAL32, 2.0, 0.05, 10.0, "m",
       "maximum depth: past it the dive ends and the agent surfaces at once", "ours"),
    _p("SAFE_TIMEOUT", REAL32, 120.0, 1.0, 7200.0, "s",
       "dive timeout by the clock (overrunning loops): the dive ends and the agent surfaces",
       "ours"),
    _p("SAFE_P_MIN", REAL32, 800.0, 0.0, 1300.0, "mbar",
       "lowest plausible pressure; below it the reading is a sensor fault", "ours"),
    _p("SAFE_P_MAX", REAL32, 1400.0, 900.0, 2000.0, "mbar",
       "highest plausible pressure; above it the reading is a sensor fault", "ours"),
    _p("SAFE_FROZEN_N", INT32, 20, 0, 400, "loops",
       "identical D1 and D2 counts this many loops in a row are a frozen sensor (0: off)",
       "ours"),
    _p("SAFE_HOME_STEPS", INT32, 10500, 100, 20000, "steps",
       "homing: steps down without the end switch closing before it counts as lost "
       "(full travel 9814)", "ours"),
    _p("SAFE_PROM_CRC", INT32, 1, 0, 1, "",
       "1: a PROM CRC-4 mismatch refuses every dive (0: ignored, as the published sketch)",
       "ours", (0, 1)),
)

BY_NAME: dict[str, ParamSpec] = {p.name: p for p in PARAMS}
INDEX: dict[str, int] = {p.name: i for i, p in enumerate(PARAMS)}

for _spec in PARAMS:  # the table itself obeys MAVLink's naming rules
    assert NAME_RE.match(_spec.name), _spec.name
    assert _spec.min <= _spec.default <= _spec.max, _spec.name


def spec(name: str) -> ParamSpec:
    """The row for ``name``, or :class:`ParamError` naming the unknown parameter."""
    try:
        return BY_NAME[name]
    except KeyError:
        raise ParamError(name, unknown_reason(name)) from None


def unknown_reason(name: str) -> str:
    """Why ``name`` is refused, with the closest names of the table, e.g. ``unknown
    parameter; did you mean CTRL_LAMBDA? (`ada-ground params list` shows all 21)``."""
    near = difflib.get_close_matches(str(name).upper(), BY_NAME, n=2, cutoff=0.8)
    hint = f"; did you mean {' or '.join(near)}?" if near else ""
    return f"unknown parameter{hint} (`ada-ground params list` shows all {len(PARAMS)})"


def allowed(p: ParamSpec) -> str:
    """Human-readable allowed range, e.g. ``0.05 .. 5 1/s`` or ``one of 3, 5, 7``."""
    if p.choices is not None:
        return "one of " + ", ".join(str(c) for c in p.choices)
    unit = f" {p.unit}" if p.unit else ""
    return f"{p.min:g} .. {p.max:g}{unit}"


def check_value(p: ParamSpec, value: float) -> float:
    """Validate one value against its row: a number (not a bool or a string), finite, in
    range, integral for INT32."""
    if isinstance(value, str | bytes):
        raise ParamError(p.name, f"{value!r} is text, not a number (allowed {allowed(p)}; "
                         "write it without quotes)")
    if isinstance(value, bool) or type(value).__name__ == "bool_":  # numpy's bool too
        raise ParamError(p.name, f"{str(value).lower()} is not a number (allowed "
                         f"{allowed(p)})")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParamError(p.name, f"{value!r} is not a number (allowed {allowed(p)})") from None
    if not math.isfinite(v):
        raise ParamError(p.name, f"{value!r} is not finite (allowed {allowed(p)})")
    if p.type == INT32:
        if v != int(v):
            raise ParamError(p.name, f"{value!r} is not a whole number (allowed {allowed(p)})")
        if p.choices is not None and int(v) not in p.choices:
            raise ParamError(p.name, f"{value!r} is not allowed (allowed {allowed(p)})")
    if not p.min <= v <= p.max:
        raise ParamError(p.name, f"{value!r} is out of range (allowed {allowed(p)})")
    if p.name == "LOG_RATE" and abs(LOOP_RATE_HZ / v - round(LOOP_RATE_HZ / v)) > 1e-6:
        raise ParamError(p.name, f"{value!r} does not divide the 40 Hz loop (e.g. 2, 4, 5, 8)")
    return float(int(v)) if p.type == INT32 else v


def defaults() -> dict[str, float]:
    """A fresh snapshot of every parameter at its default."""
    return {p.name: float(p.default) for p in PARAMS}


def validate(values: Mapping[str, float]) -> dict[str, float]:
    """Check every entry of ``values``; return them as stored. Unknown names are errors."""
    return {name: check_value(spec(name), v) for name, v in values.items()}


def complete(values: Mapping[str, float]) -> dict[str, float]:
    """Defaults overlaid with ``values`` (validated): a full snapshot."""
    out = defaults()
    out.update(validate(values))
    return out


def controller_of(values: Mapping[str, float]) -> Controller:
    """The controller a parameter snapshot really runs: AFFL only when CTRL_KIND = 1 and
    CTRL_PHI > 0. With phi = 0 the adaptive law (eq. 11) never moves D, so d_hat stays 0
    and the loop is plain FL (the published build: CTRL_KIND = 1, CTRL_PHI = 0)."""
    kind = int(values.get("CTRL_KIND", BY_NAME["CTRL_KIND"].default))
    phi = float(values.get("CTRL_PHI", BY_NAME["CTRL_PHI"].default))
    return Controller.AFFL if kind == Controller.AFFL and phi > 0 else Controller.FL


def profile_of(values: Mapping[str, float]) -> Profile:
    """The depth profile a snapshot selects (PROF_KIND)."""
    return Profile(int(values.get("PROF_KIND", BY_NAME["PROF_KIND"].default)))


def log_decimation(values: Mapping[str, float]) -> int:
    """How many 40 Hz loops make one EEPROM record (20 for the published 2 Hz)."""
    return round(LOOP_RATE_HZ / values.get("LOG_RATE", BY_NAME["LOG_RATE"].default))
