"""A tiny counter-free RNG for the kernels: xorshift64* + Box-Muller, one state per trial.

Each trial owns its 64-bit state, so a batch gives the same numbers whatever the
thread schedule, and trial i of a batch equals the same trial run alone.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_MUL = np.uint64(0x2545F4914F6CDD1D)


def seed_state(seed: int, trial: int) -> np.uint64:
    """A non-zero state from (seed, trial) via splitmix64."""
    z = (seed * 0x9E3779B97F4A7C15 + (trial + 1) * 0xBF58476D1CE4E5B9) & (2**64 - 1)
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & (2**64 - 1)
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & (2**64 - 1)
    z ^= z >> 31
    return np.uint64(z or 1)


@njit(cache=True)
def uniform(state: np.ndarray) -> float:
    """Uniform in (0, 1); advances ``state[0]`` (uint64)."""
    x = state[0]
    x ^= x >> np.uint64(12)
    x ^= x << np.uint64(25)
    x ^= x >> np.uint64(27)
    state[0] = x
    r = (x * _MUL) >> np.uint64(11)
    return (float(r) + 0.5) / 9007199254740992.0


@njit(cache=True)
def normal(state: np.ndarray) -> float:
    """Standard normal (Box-Muller, one of the pair)."""
    u1 = uniform(state)
    u2 = uniform(state)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)
