"""Plan files (TOML): which dive to simulate, with what controller, gains, plant and waves.

Schema (every key optional unless marked; unknown keys are errors)::

    name = "hold"                  # label, also in meta.json
    description = "..."
    personality = "paper"          # or "ada-affl-2017" (the CLI may override)
    trials = 4                     # 1 .. 100000
    seed = 1                       # 0 .. 2**32 - 1
    duration_s = 64.0              # 1 .. 64 (the RAM log holds 64 s)
    [profile]  kind = "hold" | "sine" | "steps" | "isobar"; depth_m; amplitude_m; period_s
    [controller]  kind = "fl" | "affl"
    [gains]    any parameter-table name = value (CTRL_LAMBDA = 0.8, ...)
    [plant]    any PlantConfig field (trim_cm3, drag_coef, ...)
    [disturbance]  wave_height_m; wave_period_s; wave_start_s; trim_sd_cm3 (trim spread)

Every problem is a :class:`PlanError` naming the key (``gains.CTRL_LAMBDA``) and what is
allowed.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ada_ground.errors import UsageError
from ada_ground.shipped import plan_path
from ada_ground.sim.plant import RANGES
from firmware_protocol import builds
from firmware_protocol.builds import PERSONALITIES
from firmware_protocol.errors import ParamError
from firmware_protocol.params import (
    BY_NAME,
    Controller,
    Profile,
    check_value,
    controller_of,
    unknown_reason,
)

MAX_DURATION_S = 64.0
PROFILE_KINDS = {p.label: p for p in Profile}
CONTROLLERS = {c.label: c for c in Controller}
_TOP = {"name", "description", "personality", "trials", "seed", "duration_s", "profile",
        "controller", "gains", "plant", "disturbance"}
_PROFILE = {"kind": None, "depth_m": "PROF_DEPTH", "amplitude_m": "PROF_AMPL",
            "period_s": "PROF_PERIOD"}
_DISTURBANCE = {"wave_height_m", "wave_period_s", "wave_start_s", "trim_sd_cm3"}
TRIM_SD_MAX = 5.0


class PlanError(UsageError):
    """A plan file problem; ``key`` is the dotted key (or the file for syntax errors)."""

    def __init__(self, key: str, reason: str, source: str = "plan") -> None:
        self.key = key
        self.reason = reason
        super().__init__(f"{source}: {key}: {reason}")


@dataclass(frozen=True, slots=True)
class Plan:
    """A checked plan: parameter overrides, plant overrides and the run settings."""

    name: str = "plan"
    source: str = "plan"
    description: str = ""
    personality: str = builds.PAPER
    trials: int = 1
    seed: int = 0
    duration_s: float = 64.0
    params: Mapping[str, float] = field(default_factory=dict)
    plant: Mapping[str, float] = field(default_factory=dict)
    trim_sd_cm3: float = 0.0
    raw: Mapping[str, Any] = field(default_factory=dict)

    @property
    def controller(self) -> str:
        """``fl`` or ``affl``: what the plan's parameters run (firmware_protocol.params)."""
        return controller_of(self.params).label


def _table(doc: Mapping[str, Any], key: str, src: str) -> Mapping[str, Any]:
    v = doc.get(key, {})
    if not isinstance(v, Mapping):
        raise PlanError(key, "expected a table ([" + key + "])", src)
    return v


def _number(key: str, v: object, lo: float, hi: float, src: str, unit: str = "") -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise PlanError(key, f"{v!r} is not a number (allowed {lo:g} .. {hi:g}{unit})", src)
    if not lo <= float(v) <= hi:
        raise PlanError(key, f"{v!r} is out of range (allowed {lo:g} .. {hi:g}{unit})", src)
    return float(v)


def _unknown(key: str, extra: set[str], allowed: set[str] | Mapping[str, Any], src: str
             ) -> None:
    if extra:
        bad = sorted(extra)[0]
        raise PlanError(f"{key}{bad}", f"unknown key (allowed: {', '.join(sorted(allowed))})",
                        src)


def parse_plan(doc: Mapping[str, Any], source: str = "plan") -> Plan:
    """Check a parsed TOML document and build the :class:`Plan`."""
    _unknown("", set(doc) - _TOP, _TOP, source)
    params: dict[str, float] = {}
    name = str(doc.get("name", Path(source).stem if source != "plan" else "plan"))
    pers = doc.get("personality", builds.PAPER)
    if pers not in PERSONALITIES:
        raise PlanError("personality", f"{pers!r} (allowed: {', '.join(PERSONALITIES)})",
                        source)
    trials = int(_number("trials", doc.get("trials", 1), 1, 100000, source))
    seed = int(_number("seed", doc.get("seed", 0), 0, 2**32 - 1, source))
    duration = _number("duration_s", doc.get("duration_s", 64.0), 1.0, MAX_DURATION_S, source,
                       " s")
    params["DIVE_DURATION"] = duration
    prof = _table(doc, "profile", source)
    _unknown("profile.", set(prof) - set(_PROFILE), _PROFILE, source)
    if "kind" in prof:
        if prof["kind"] not in PROFILE_KINDS:
            raise PlanError("profile.kind", f"{prof['kind']!r} (allowed: "
                            f"{', '.join(PROFILE_KINDS)})", source)
        params["PROF_KIND"] = float(PROFILE_KINDS[prof["kind"]])
    for key, pname in _PROFILE.items():
        if pname and key in prof:
            params[pname] = _param(f"profile.{key}", pname, prof[key], source)
    ctl = _table(doc, "controller", source)
    _unknown("controller.", set(ctl) - {"kind"}, {"kind"}, source)
    if "kind" in ctl:
        if ctl["kind"] not in CONTROLLERS:
            raise PlanError("controller.kind", f"{ctl['kind']!r} (allowed: "
                            f"{', '.join(CONTROLLERS)})", source)
        params["CTRL_KIND"] = float(CONTROLLERS[ctl["kind"]])
    for pname, v in _table(doc, "gains", source).items():
        if pname not in BY_NAME:
            raise PlanError(f"gains.{pname}", unknown_reason(pname), source)
        params[pname] = _param(f"gains.{pname}", pname, v, source)
    plant: dict[str, float] = {}
    pl = _table(doc, "plant", source)
    _unknown("plant.", set(pl) - set(RANGES), RANGES, source)
    for key, v in pl.items():
        lo, hi, unit, _ = RANGES[key]
        plant[key] = _number(f"plant.{key}", v, lo, hi, source, f" {unit}" if unit else "")
    dist = _table(doc, "disturbance", source)
    _unknown("disturbance.", set(dist) - _DISTURBANCE, _DISTURBANCE, source)
    trim_sd = 0.0
    for key, v in dist.items():
        if key == "trim_sd_cm3":
            trim_sd = _number("disturbance.trim_sd_cm3", v, 0.0, TRIM_SD_MAX, source, " cm^3")
        else:
            lo, hi, unit, _ = RANGES[key]
            plant[key] = _number(f"disturbance.{key}", v, lo, hi, source, f" {unit}")
    return Plan(name=name, source=source, description=str(doc.get("description", "")),
                personality=pers, trials=trials, seed=seed, duration_s=duration, params=params,
                plant=plant,
                trim_sd_cm3=trim_sd, raw=dict(doc))


def _param(key: str, pname: str, v: object, source: str) -> float:
    try:
        return check_value(BY_NAME[pname], v)  # type: ignore[arg-type]
    except ParamError as exc:
        raise PlanError(key, exc.reason, source) from None


def load_plan(spec: str | Path) -> Plan:
    """Read and check a plan, given as a shipped name (``hold``) or a file; syntax
    errors name the file and line."""
    p = plan_path(spec)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise PlanError(str(p), f"cannot read: {exc.strerror or exc}", "plan") from None
    except UnicodeDecodeError as exc:
        raise PlanError("encoding", f"byte {exc.start} is not UTF-8 (a TOML plan is text)",
                        str(p)) from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise PlanError("syntax", str(exc), str(p)) from None
    return parse_plan(doc, str(p))
