"""Pack the parameter table into the flat vector the numba kernels read.

Index constants name the slots; :func:`pack` validates through
``firmware_protocol.params.complete`` so the kernels never see an unchecked value.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from firmware_protocol.params import complete

KIND = 0
LAMBDA = 1
PHI = 2
FUZZ_W = 3
FUZZ_N = 4
DELTA = 5
ALPHA = 6
MASS = 7
RHO = 8
OBS_RHO = 9
OBS_TAU = 10
STEP_RATE = 11
PROF_KIND = 12
PROF_DEPTH = 13
PROF_AMPL = 14
PROF_PERIOD = 15
DURATION = 16
LOG_DECIM = 17
SIZE = 18

_NAMES = {
    KIND: "CTRL_KIND", LAMBDA: "CTRL_LAMBDA", PHI: "CTRL_PHI", FUZZ_W: "CTRL_FUZZ_W",
    FUZZ_N: "CTRL_FUZZ_N", DELTA: "CTRL_DELTA", ALPHA: "CTRL_ALPHA", MASS: "MODEL_MASS",
    RHO: "MODEL_RHO", OBS_RHO: "OBS_RHO", OBS_TAU: "OBS_TAU", STEP_RATE: "ACT_STEP_RATE",
    PROF_KIND: "PROF_KIND", PROF_DEPTH: "PROF_DEPTH", PROF_AMPL: "PROF_AMPL",
    PROF_PERIOD: "PROF_PERIOD", DURATION: "DIVE_DURATION",
}


def pack(params: Mapping[str, float] | None) -> np.ndarray:
    """Full float64 vector (length SIZE) from a (partial) parameter mapping."""
    full = complete(dict(params or {}))
    vec = np.zeros(SIZE, dtype=np.float64)
    for idx, name in _NAMES.items():
        vec[idx] = full[name]
    vec[LOG_DECIM] = round(40.0 / full["LOG_RATE"])
    return vec
