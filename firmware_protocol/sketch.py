"""The published sketch's constants under their own names, converted to the parameter table.

A dive of the published firmware (ADA_AFFL.ino) is described by the sketch's own
constants (shared/firmware-facts.md); plan files (``[sketch]``) and ``--params`` files
(``[sketch]`` / ``{"sketch": {...}}``) accept them by these names and convert here, the
one place the conversion lives:

* ``phi_s`` [1/s²] is the sketch's adaptation rate: its D is the paper's −D/m, so
  ``CTRL_PHI = phi_s · m_K`` [kg/s²] (eq. 11: Ḋ [N/s²] = φ σ [m/s²] Ψ). A replay of a
  published φ_s = 1 dive matches the sketch's own d̂ with CTRL_PHI = 0.37577, not 1.
* ``maxoveralltime`` [ms] is DIVE_DURATION [s]; the rest map one to one.
* Constants the build fixes (``iterationtime``, ``k`` …) are accepted only at their
  compiled value: our firmware has no parameter for them.
"""

from __future__ import annotations

from collections.abc import Mapping

from firmware_protocol.errors import ParamError
from firmware_protocol.params import BY_NAME, validate

# sketch name -> parameter-table name (one to one)
DIRECT: dict[str, str] = {
    "lambda": "CTRL_LAMBDA", "Phi": "CTRL_FUZZ_W", "nFuzzy": "CTRL_FUZZ_N",
    "a": "CTRL_ALPHA", "m_K": "MODEL_MASS", "rho_W": "MODEL_RHO", "rho": "OBS_RHO",
    "tau": "OBS_TAU", "Schrittfrequenz": "ACT_STEP_RATE", "z_ziel": "PROF_DEPTH",
}
# constants compiled into the build, with their value (accepted only unchanged)
FIXED: dict[str, float] = {"iterationtime": 25.0, "k": 0.0, "zppp_des": 0.0, "g": 9.81,
                           "A_Membran": 4.91e-4, "h_max": 0.01, "alpha_max": 57.5,
                           "V_0": 3.663654e-4, "iplanet": 256.0, "schrittwinkel": 18.0}
CONVERTED = ("phi_s", "maxoveralltime")
NAMES = (*DIRECT, *CONVERTED, *FIXED)
M_K_DEFAULT = BY_NAME["MODEL_MASS"].default  # m_K when a [sketch] gives phi_s alone


def from_sketch(values: Mapping[str, float]) -> dict[str, float]:
    """Parameter-table values for the sketch's constants ``values`` (module doc);
    ParamError names the unknown or out-of-range constant."""
    out: dict[str, float] = {}
    for name, raw in values.items():
        if name not in NAMES:
            raise ParamError(name, "not a constant of the published sketch (known: "
                             f"{', '.join(NAMES)})")
        try:
            v = float(raw)
        except (TypeError, ValueError):
            raise ParamError(name, f"{raw!r} is not a number") from None
        if name in FIXED:
            if abs(v - FIXED[name]) > 1e-9 * max(1.0, abs(FIXED[name])):
                raise ParamError(name, f"{v:g} differs from the build's {FIXED[name]:g}, "
                                 "which our firmware does not make a parameter")
            continue
        if name in DIRECT:
            out[DIRECT[name]] = v
        elif name == "maxoveralltime":
            out["DIVE_DURATION"] = v / 1000.0
    if "phi_s" in values:
        mass = float(values.get("m_K", M_K_DEFAULT))
        out["CTRL_PHI"] = float(values["phi_s"]) * mass
    try:
        return validate(out)
    except ParamError as exc:
        back = {v: k for k, v in DIRECT.items()} | {"CTRL_PHI": "phi_s",
                                                   "DIVE_DURATION": "maxoveralltime"}
        raise ParamError(f"{back.get(exc.name, exc.name)} (= {exc.name})", exc.reason) from None
