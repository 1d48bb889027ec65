"""Turn a dive's loop records into what the device stores and what a log folder holds.

paper -> EEPROM v2 (layout 1 with sigma and d_hat) + RAM log; ada-affl-2017 -> EEPROM
v1 (the sketch's 2 Hz ``(z, zdot, alpha, gamma)`` truncated int32) + RAM log. The
EEPROM record i is loop ``i * decimation``; values are the firmware's float32 numbers.
Frames are decoded back from the images, so a folder's parquet equals its bytes.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from ada_ground.control.hardware import DT_S
from ada_ground.control.personality import AFFL_2017
from ada_ground.sim import firmware as fw
from firmware_protocol import eeprom_v1, eeprom_v2, ramlog
from firmware_protocol._layout import param_hash

ERASED_EEPROM = b"\xff" * eeprom_v1.IMAGE_SIZE


def capacity_loops(pers: int, decimation: int) -> int:
    """Loops one dive can log: the RAM log's 2560, and the EEPROM's records."""
    n_rec = eeprom_v1.N_RECORDS if pers == AFFL_2017 else eeprom_v2.capacity(1)
    return min(ramlog.FIRMWARE_RECORDS, n_rec * decimation)


def _f32(a: np.ndarray) -> np.ndarray:
    return np.asarray(a, dtype=np.float32).astype(np.float64)


def eeprom_image(pers: int, rec: np.ndarray, params: Mapping[str, float],
                 decimation: int, dive_start_ms: int = 0) -> bytes:
    """The EEPROM image after a dive with records ``rec`` (n_loops, REC_SIZE).

    ``dive_start_ms``: agent time of the dive start since boot (0 = unknown; v2 only)."""
    r = rec[::decimation]
    if pers == AFFL_2017:
        log = eeprom_v1.from_values(_f32(r[:, fw.R_ZM]), _f32(r[:, fw.R_ZDOT]),
                                    _f32(r[:, fw.R_ALPHA]), _f32(r[:, fw.R_GAMMA]))
        return eeprom_v1.encode(log)
    log = eeprom_v2.from_values(
        _f32(r[:, fw.R_ZM]), _f32(r[:, fw.R_ZDOT]), _f32(r[:, fw.R_ALPHA]), _f32(r[:, fw.R_GAMMA]),
        _f32(r[:, fw.R_SIGMA]), _f32(r[:, fw.R_DHAT]), period_ms=int(round(decimation * 25)),
        params=params, controller=int(params["CTRL_KIND"]), profile=int(params["PROF_KIND"]),
        dive_start_ms=dive_start_ms, clip=True)
    return eeprom_v2.encode(log)


def ram_image(rec: np.ndarray, params: Mapping[str, float], dive_start_ms: int = 0) -> bytes:
    """The 40 Hz RAM log ``(z, gamma)`` as float32, as log id 2."""
    return ramlog.encode(ramlog.from_values(rec[:, fw.R_ZM], rec[:, fw.R_GAMMA],
                                            dive_start_ms=dive_start_ms,
                                            param_hash=param_hash(params)))


def records_frame(pers: int, eeprom: bytes, rec: np.ndarray, decimation: int) -> pd.DataFrame:
    """2 Hz frame decoded from the image, plus sigma / d_hat the simulator knows."""
    if pers == AFFL_2017:
        frame = eeprom_v1.to_frame(eeprom_v1.decode(eeprom), period_s=decimation * DT_S)
        r = rec[::decimation][: len(frame)]
        frame["sigma_m_s2"] = r[:, fw.R_SIGMA]
        frame["d_hat_n_s"] = r[:, fw.R_DHAT]
        return frame
    return eeprom_v2.to_frame(eeprom_v2.decode(eeprom))


def samples_frame(ram: bytes) -> pd.DataFrame:
    """40 Hz frame decoded from the RAM image."""
    return ramlog.to_frame(ramlog.decode(ram))


def truth_frame(rec: np.ndarray, params: Mapping[str, float]) -> pd.DataFrame:
    """What the agent cannot measure. d is eq. 3's disturbance [N/s]:
    d = d/dt (m w' + rho g v), with the model's m and rho (the rest of eq. 1 is constant)."""
    m = float(params["MODEL_MASS"])
    rho = float(params["MODEL_RHO"])
    force = m * rec[:, fw.R_DW] + rho * 9.81 * rec[:, fw.R_VOL]
    d = np.gradient(force, DT_S) if len(force) > 1 else np.zeros_like(force)
    return pd.DataFrame({
        "t_s": np.arange(len(rec)) * DT_S,
        "z_true_m": rec[:, fw.R_Z],
        "w_true_m_s": rec[:, fw.R_W],
        "x_m": rec[:, fw.R_X],
        "u_m_s": rec[:, fw.R_U],
        "w_water_m_s": rec[:, fw.R_WF],
        "u_water_m_s": rec[:, fw.R_UF],
        "d_true_n_s": d,
        "pressure_pa": rec[:, fw.R_P],
        "volume_m3": rec[:, fw.R_VOL],
        "z_d_m": rec[:, fw.R_ZD],
        "gamma_deg": rec[:, fw.R_GAMMA],
    })
