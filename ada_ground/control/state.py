"""Fresh controller state for one agent: the arrays the numba kernels update in place."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ada_ground.control.law import CS_SIZE, OUT_SIZE


@dataclass(frozen=True, slots=True)
class ControllerState:
    """Observer states and D (``cs64`` paper, ``cs32`` sketch), scratch Psi, last outputs."""

    cs64: np.ndarray
    cs32: np.ndarray
    psi64: np.ndarray
    psi32: np.ndarray
    out: np.ndarray

    @classmethod
    def new(cls) -> ControllerState:
        """All zeros, as the sketch's globals are at the start of a dive."""
        return cls(np.zeros(CS_SIZE), np.zeros(CS_SIZE, dtype=np.float32), np.zeros(15),
                   np.zeros(15, dtype=np.float32), np.zeros(OUT_SIZE))

    def reset(self) -> None:
        """Back to all zeros (a new dive)."""
        for a in (self.cs64, self.cs32, self.psi64, self.psi32, self.out):
            a[:] = 0
