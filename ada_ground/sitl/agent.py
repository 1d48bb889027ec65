"""SitlAgent: the firmware core (built for the host) in lockstep with the simulated plant.

Takes what :class:`ada_ground.sim.agent.SimAgent` takes (params, personality, plant, seed)
and is an agent endpoint (what a port adapter drives; docs/firmware.md "SITL")::

    dt_s, build, personality, now_s, receive_data(b), data_to_send(max_bytes), step(), tick(t)

Each :meth:`step` is one 40 Hz loop: the MS5803 counts of the plant now (the raw path of
SimAgent(raw_sensor=True), same generator and draws) go to the firmware, the firmware
runs its loop and the loop's 25 ms (its step pulses move the simulated rack), and the
plant advances with the rack's volume. Two compiled calls per loop, nothing else.
Serial bytes go through the simulated UART's buffers; the loop runs on agent time, the
link (heartbeat, telemetry rate, signing clock) on the clock :meth:`tick` gives.
"""

from __future__ import annotations

import ctypes
import zlib
from collections.abc import Mapping
from functools import lru_cache

import numpy as np

from ada_ground.control.hardware import DT_S
from ada_ground.control.personality import AFFL_2017, personality_code
from ada_ground.link.flash import Flash
from ada_ground.sim.agent import plant_config
from ada_ground.sim.ms5803 import PROM_DEFAULT, check_prom
from ada_ground.sitl import lockstep
from ada_ground.sitl.build import library_path
from ada_ground.sitl.errors import SitlError
from firmware_protocol.builds import build_name, factory_params
from firmware_protocol.dive import DiveState
from firmware_protocol.mavlink import Command
from firmware_protocol.params import PARAMS
from firmware_protocol.telemetry import Telemetry

STORE_BYTES = 1024  # the persistent area, 2 slots x 512 B (firmware/hal/hal.h)
EEPROM_BYTES = 2048
READ_CHUNK = 65536
MAV_RESULT_ACCEPTED = 0


class RefusedError(SitlError):
    """A command the firmware refused (its text is the STATUSTEXT it sent)."""


class SitlIo(ctypes.Structure):
    """firmware/sitl/sitl.h SitlIo."""

    _fields_ = [("d1", ctypes.c_uint32), ("d2", ctypes.c_uint32),
                ("fault_end_switch", ctypes.c_int32), ("fault_adc_zero", ctypes.c_int32),
                ("link_us", ctypes.c_uint64), ("t_us", ctypes.c_uint64)] + [
        (n, ctypes.c_int32) for n in ("state", "mode", "count", "rack_pos", "rack_pos_start",
                                      "osr", "faults", "p_pa", "temp_cdeg", "sens_osr")] + [
        (n, ctypes.c_float) for n in ("z_m", "zdot_m_s", "zddot_m_s2", "z_d_m", "sigma_m_s2",
                                      "d_hat_n_s", "alpha_cmd_deg", "gamma_deg")] + [
        (n, ctypes.c_uint32) for n in ("loops", "store_saves", "reboots", "conversions",
                                       "frames_ok", "crc_errors", "bad_signatures",
                                       "replies_dropped")] + [("signing", ctypes.c_int32)]


class SitlConfig(ctypes.Structure):
    """firmware/sitl/sitl.h SitlConfig."""

    _fields_ = [("personality", ctypes.c_int32), ("build", ctypes.c_char * 9),
                ("uid", ctypes.c_uint64), ("n_factory", ctypes.c_int32),
                ("factory", ctypes.c_float * 64), ("prom", ctypes.c_uint16 * 8),
                ("tx_buffer_bytes", ctypes.c_int32)]


@lru_cache(maxsize=1)
def library() -> ctypes.CDLL:
    """The SITL library (built on first use), with its C API typed."""
    lib = ctypes.CDLL(str(library_path()))
    vp, u8p = ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint8)
    sig = {"sitl_new": (vp, [ctypes.POINTER(SitlConfig), ctypes.POINTER(SitlIo)]),
           "sitl_free": (None, [vp]), "sitl_boot": (None, [vp]), "sitl_step": (None, [vp]),
           "sitl_write": (ctypes.c_int, [vp, ctypes.c_char_p, ctypes.c_int]),
           "sitl_read": (ctypes.c_int, [vp, u8p, ctypes.c_int]),
           "sitl_power_cycle": (None, [vp]),
           "sitl_command": (ctypes.c_int, [vp, ctypes.c_int, ctypes.c_float, ctypes.c_char_p]),
           "sitl_params": (None, [vp, ctypes.POINTER(ctypes.c_float)]),
           "sitl_n_params": (ctypes.c_int, []),
           "sitl_log": (ctypes.c_int, [vp, ctypes.c_int, u8p, ctypes.c_int]),
           "sitl_eeprom": (None, [vp, u8p]), "sitl_eeprom_load": (None, [vp, u8p]),
           "sitl_store": (None, [vp, u8p]),
           "sitl_store_load": (None, [vp, u8p]), "sitl_abi": (ctypes.c_int, [])}
    for name, (res, args) in sig.items():
        fn = getattr(lib, name)
        fn.restype, fn.argtypes = res, args
    want = ctypes.sizeof(SitlIo) * 1000 + ctypes.sizeof(SitlConfig)
    if lib.sitl_abi() != want or lib.sitl_n_params() != len(PARAMS):
        raise SitlError("the SITL library does not match ada_ground.sitl (rebuild it)")
    return lib


class SitlAgent:
    """The firmware core on the host, in lockstep with the plant (see the module doc)."""

    dt_s = DT_S

    def __init__(self, params: Mapping[str, float] | None = None, *,
                 personality: str = "paper", plant: Mapping[str, float] | None = None,
                 seed: int = 0, prom: tuple[int, ...] = PROM_DEFAULT,
                 flash: Flash | None = None, build: str | None = None,
                 uid: int | None = None, tx_buffer_bytes: int = 512) -> None:
        self._lib = library()
        self.personality = personality
        self._pers = personality_code(personality)
        self.build = build or build_name(personality)
        self.uid = zlib.crc32(f"{personality}/{seed}".encode()) if uid is None else uid
        self._cfg = plant_config(plant)
        self._pv = self._cfg.to_vector(0.0)
        self._prom = np.array(prom, dtype=np.int64)
        self._seed = int(seed)
        self._rng = np.random.default_rng([self._seed, 7])  # SimAgent's raw-sensor generator
        self._draws = np.zeros(0)
        self._next = 0
        self._noise = {int(o): (sp, st) for o, sp, st in lockstep.noise_table()}
        self._flash = flash
        cfg = SitlConfig()
        cfg.personality = 1 if self._pers == AFFL_2017 else 0
        cfg.build = self.build.encode("ascii", "replace")[:8]
        cfg.uid = self.uid & (2**64 - 1)
        full = factory_params(personality, params)
        cfg.n_factory = len(PARAMS)
        for i, p in enumerate(PARAMS):
            cfg.factory[i] = full[p.name]
        for i, w in enumerate(prom):
            cfg.prom[i] = int(w) & 0xFFFF
        cfg.tx_buffer_bytes = int(tx_buffer_bytes)
        self.config = cfg  # what the firmware was made with (a loop-cost trace replays it)
        self.io = SitlIo()
        self._h = self._lib.sitl_new(ctypes.byref(cfg), ctypes.byref(self.io))
        if not self._h:
            raise SitlError("the SITL firmware could not be created")
        if self._flash is not None:
            raw = self._flash.read()
            if len(raw) == STORE_BYTES:  # anything else (empty, another agent's) is blank
                self._lib.sitl_store_load(self._h, (ctypes.c_uint8 * STORE_BYTES)(*raw))
        self._buf = (ctypes.c_uint8 * READ_CHUNK)()
        self._loops = 0
        self._saves = 0
        self._x = np.zeros(4)
        self._t_s = 0.0
        self._lib.sitl_boot(self._h)
        self._after_call()

    def __del__(self) -> None:
        h = getattr(self, "_h", None)
        if h:
            self._lib.sitl_free(h)
            self._h = None

    # --- the agent endpoint ------------------------------------------------------------------
    @property
    def now_s(self) -> float:
        """Agent time: loops run x 25 ms (not reset by a reboot, like the Responder's)."""
        return self._loops * DT_S

    def tick(self, now_s: float) -> None:
        """The link's clock (wall time behind a port): the firmware's heartbeat, telemetry
        rate and signing clock follow it (HAL link_micros), its loop keeps agent time."""
        self.io.link_us = max(1, int(now_s * 1e6))

    def receive_data(self, data: bytes) -> None:
        """Bytes from the ground into the firmware's UART."""
        if data:
            self._lib.sitl_write(self._h, bytes(data), len(data))
            self._after_call()

    def data_to_send(self, max_bytes: int | None = None) -> bytes:
        """Bytes the firmware sends, at most ``max_bytes`` (None: all it has now)."""
        out = bytearray()
        want = READ_CHUNK if max_bytes is None else min(int(max_bytes), READ_CHUNK)
        while want > 0:
            n = self._lib.sitl_read(self._h, self._buf, want)
            out += bytes(self._buf[:n])
            if n < want or max_bytes is not None:
                break
        self._after_call()
        return bytes(out)

    def step(self) -> DiveState:
        """One 40 Hz loop of firmware and plant in lockstep; returns the dive state."""
        io = self.io
        i = self._next
        if i >= self._draws.shape[0]:
            self._draws = self._rng.standard_normal(2 * lockstep.NOISE_BLOCK)
            i = 0
        self._next = i + 2
        sp, st = self._noise[io.sens_osr]
        io.d1, io.d2 = lockstep.sensor(self._t_s, self._x, self._pv, self._cfg.temperature_c,
                                       sp, st, self._draws[i], self._draws[i + 1], self._prom)
        if self.sensor_override is not None:  # a stuck or test sensor
            io.d1, io.d2 = self.sensor_override
        state = io.state
        self._lib.sitl_step(self._h)
        self._loops += 1
        self._t_s = lockstep.advance(self._t_s, self._x, self._pv, io.mode, io.rack_pos_start,
                                     io.rack_pos)
        if io.reboots != self._reboots or (io.state == DiveState.IDLE != state):
            self._after_call()
        elif io.store_saves != self._saves:
            self._persist()
        return DiveState(io.state)

    # --- SimAgent's interface, for tests -------------------------------------------------
    def _command(self, cmd: int, p1: float, what: str) -> None:
        why = ctypes.create_string_buffer(64)
        result = self._lib.sitl_command(self._h, int(cmd), float(p1), why)
        self._after_call()
        if result != MAV_RESULT_ACCEPTED:
            raise RefusedError(why.value.decode("ascii", "replace") or f"{what} refused")

    def arm(self) -> None:
        self._command(Command.ARM_DISARM, 1.0, "arm")

    def disarm(self) -> None:
        self._command(Command.ARM_DISARM, 0.0, "disarm")

    def start_dive(self) -> None:
        self._command(Command.START_DIVE, 0.0, "start a dive")

    def abort(self) -> None:
        self._command(Command.ABORT, 0.0, "abort")

    def reboot(self) -> None:
        """The reboot command (refused while diving)."""
        self._command(Command.REBOOT, 1.0, "reboot")

    def power_cycle(self) -> None:
        """Power off and on, whatever the state: RAM lost, EEPROM and store kept."""
        self._lib.sitl_power_cycle(self._h)
        self._after_call()

    @property
    def state(self) -> DiveState:
        return DiveState(self.io.state)

    @property
    def signing(self) -> bool:
        """True once a key is installed (SETUP_SIGNING)."""
        return bool(self.io.signing)

    @property
    def params(self) -> dict[str, float]:
        """The values the firmware holds (float32, as it stores them)."""
        vals = (ctypes.c_float * len(PARAMS))()
        self._lib.sitl_params(self._h, vals)
        return {p.name: float(vals[i]) for i, p in enumerate(PARAMS)}

    def logs(self) -> dict[int, bytes]:
        """Log id -> image as the firmware holds it: 1 the EEPROM's 2048 bytes, 2 the RAM
        log when there is one (as SimAgent.logs)."""
        ee = (ctypes.c_uint8 * EEPROM_BYTES)()
        self._lib.sitl_eeprom(self._h, ee)
        out = {1: bytes(ee)}
        size = self._lib.sitl_log(self._h, 2, None, 0)
        if size:
            buf = (ctypes.c_uint8 * size)()
            self._lib.sitl_log(self._h, 2, buf, size)
            out[2] = bytes(buf)
        return out

    @property
    def telemetry(self) -> Telemetry:
        """The latest loop, as SimAgent reports it."""
        io = self.io
        return Telemetry(io.t_us / 1e6, DiveState(io.state), io.z_m, io.zdot_m_s, io.zddot_m_s2,
                         io.z_d_m, io.sigma_m_s2, io.d_hat_n_s, io.alpha_cmd_deg, io.gamma_deg,
                         float(io.p_pa), io.temp_cdeg / 100.0)

    @property
    def truth(self) -> dict[str, float]:
        """True depth, velocity and horizontal position now."""
        x = self._x
        return {"z_m": float(x[0]), "w_m_s": float(x[1]), "x_m": float(x[2]),
                "u_m_s": float(x[3])}

    def load_eeprom(self, image: bytes) -> None:
        """Replace the EEPROM's 2048 bytes (what a torn write or another board left)."""
        if len(image) != EEPROM_BYTES:
            raise SitlError(f"an EEPROM image is {EEPROM_BYTES} bytes, not {len(image)}")
        self._lib.sitl_eeprom_load(self._h, (ctypes.c_uint8 * EEPROM_BYTES)(*image))

    def store_image(self) -> bytes:
        """The persistent area (parameters and signing state) as the board holds it."""
        buf = (ctypes.c_uint8 * STORE_BYTES)()
        self._lib.sitl_store(self._h, buf)
        return bytes(buf)

    # --- bookkeeping -------------------------------------------------------------------------
    sensor_override: tuple[int, int] | None = None  # (D1, D2) answered instead of the plant's
    _reboots = 0
    _state = DiveState.IDLE

    def _after_call(self) -> None:
        """Follow the firmware: a reboot or a return to IDLE puts the agent back at z0
        (the experimenter picks it up), as SimAgent.reboot/disarm do; store writes reach
        the flash file."""
        io = self.io
        if io.reboots != self._reboots:
            self._reboots = io.reboots
            self._t_s = 0.0
            self._x[:] = (self._cfg.z0_m, 0.0, 0.0, 0.0)
        if io.state == DiveState.IDLE and self._state != DiveState.IDLE:
            self._x[:] = (self._cfg.z0_m, 0.0, 0.0, 0.0)
        self._state = DiveState(io.state)
        if io.store_saves != self._saves:
            self._persist()

    def _persist(self) -> None:
        self._saves = self.io.store_saves
        if self._flash is not None:
            self._flash.write(self.store_image())


def check_prom_words(prom: tuple[int, ...]) -> tuple[int, ...]:
    """The PROM as the simulated sensor holds it (a bad CRC is allowed: the firmware checks)."""
    return tuple(int(w) & 0xFFFF for w in prom) if len(prom) == 8 else check_prom(prom)
