"""Plant files (TOML): the simulator's plant as ``analyse identify`` estimated it from dives.

    [plant]        PlantConfig fields (trim_cm3, drag_coef, added_mass_coef, noise_pa,
                   noise_corr_s, motor_noise_pa, z0_m, ...)
    [gains]        parameters the dive revealed (ACT_STEP_RATE: the effective step rate)
    [uncertainty]  one standard deviation of each estimate, same names (nan: not
                   identifiable from those dives)
    [identify]     what it was identified from (dives, personality, inputs, notes)

``sim run --plan P --plant plant.toml`` runs the plan on that plant; ``analyse report
--sim plant.toml`` simulates every measured dive on it. Only [plant] and [gains] act;
values are checked like a plan's (:class:`ada_ground.sim.plan.PlanError` naming the key).
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from ada_ground.sim.plan import Plan, PlanError
from ada_ground.sim.plant import RANGES, PlantConfig
from firmware_protocol.errors import ParamError
from firmware_protocol.params import BY_NAME, check_value

SECTIONS = ("plant", "gains", "uncertainty", "identify")
HEADER = ("# ada-ground plant file: the simulator's plant identified from dives "
          "(ada-ground analyse identify);\n# [uncertainty] holds one standard deviation, "
          "nan where the dives do not reveal it.\n")


@dataclass(frozen=True)
class PlantFile:
    """A checked plant file."""

    plant: dict[str, float]
    gains: dict[str, float]
    uncertainty: dict[str, float] = field(default_factory=dict)
    identify: dict[str, Any] = field(default_factory=dict)
    source: str = "plant file"


def check(doc: Mapping[str, Any], source: str = "plant file") -> PlantFile:
    """Check a parsed plant file; PlanError names the key."""
    extra = set(doc) - set(SECTIONS)
    if extra:
        raise PlanError(sorted(extra)[0], f"unknown section (allowed: {', '.join(SECTIONS)})",
                        source)
    plant: dict[str, float] = {}
    for key, v in dict(doc.get("plant", {})).items():
        if key not in RANGES:
            raise PlanError(f"plant.{key}", f"unknown key (allowed: {', '.join(RANGES)})",
                            source)
        lo, hi, unit, _ = RANGES[key]
        if isinstance(v, bool) or not isinstance(v, int | float) or not lo <= v <= hi:
            raise PlanError(f"plant.{key}", f"{v!r} is out of range (allowed {lo:g} .. "
                            f"{hi:g}{' ' + unit if unit else ''})", source)
        plant[key] = float(v)
    gains: dict[str, float] = {}
    for key, v in dict(doc.get("gains", {})).items():
        if key not in BY_NAME:
            raise PlanError(f"gains.{key}", "unknown parameter", source)
        try:
            gains[key] = check_value(BY_NAME[key], v)
        except ParamError as exc:
            raise PlanError(f"gains.{key}", exc.reason, source) from None
    unc = {str(k): float(v) for k, v in dict(doc.get("uncertainty", {})).items()
           if isinstance(v, int | float)}
    return PlantFile(plant, gains, unc, dict(doc.get("identify", {})), source)


def load(path: str | Path) -> PlantFile:
    """Read and check a plant file; syntax errors name the file."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise PlanError(str(p), f"cannot read: {exc.strerror or exc}", "plant file") from None
    except UnicodeDecodeError:
        raise PlanError(str(p), "not a UTF-8 TOML file", "plant file") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise PlanError("syntax", str(exc), str(p)) from None
    return check(doc, str(p))


def _value(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        f = v
        return "nan" if math.isnan(f) else ("inf" if f > 0 else "-inf") if math.isinf(f) \
            else repr(f)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return '"' + str(v).replace("\\", "\\\\").replace('"', '\\"') + '"'


def dumps(pf: PlantFile) -> str:
    """The TOML text of a plant file (the one writer; :func:`load` reads it back)."""
    out = [HEADER]
    for name in SECTIONS:
        table = getattr(pf, name)
        if not table:
            continue
        out.append(f"[{name}]")
        out += [f"{k} = {_value(v)}" for k, v in table.items()]
        out.append("")
    return "\n".join(out)


def clip_to_ranges(plant: Mapping[str, float]) -> tuple[dict[str, float], list[str]]:
    """Plant values clipped into the ranges a plan accepts, with a note per clipped one."""
    out, notes = {}, []
    for key, v in plant.items():
        lo, hi, _, _ = RANGES[key]
        c = min(max(float(v), lo), hi)
        if c != v:
            notes.append(f"{key}: estimate {v:.4g} clipped to {c:g}")
        out[key] = c
    return out, notes


def apply(plan: Plan, pf: PlantFile) -> Plan:
    """``plan`` on the plant of ``pf`` ([plant] over the plan's plant, [gains] over its
    parameters)."""
    names = {f.name for f in fields(PlantConfig)}
    plant = {**plan.plant, **{k: v for k, v in pf.plant.items() if k in names}}
    return replace(plan, plant=plant, params={**plan.params, **pf.gains})
