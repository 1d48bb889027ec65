"""SimAgent: the simulated ADA stepped one 40 Hz loop at a time (docs/architecture.md).

The link layer drives :meth:`SimAgent.step` at 40 Hz x speed. Every loop runs the same
kernel as the batch (:func:`ada_ground.sim.firmware.tick`); this class only holds the
dive state machine (firmware_protocol.DiveState) and the stored logs:

    IDLE --arm--> ARMED (homing: end switch, then 4900 steps; held at z0)
    ARMED --start_dive (or P >= DIVE_START_P with DIVE_START = 1), once homed--> DIVING
    DIVING --log full / DIVE_DURATION / abort--> SURFACING (EEPROM written; motor to 9000)
    SURFACING --motor at 9000--> SURFACED --disarm--> IDLE

Depth zero: ada-affl-2017 takes p0 when the dive starts (the start point); paper takes
it at ``arm`` (the agent is at the surface then). Until the dive starts the
experimenter holds the agent at the plant's z0. A fresh agent's parameters are
``factory_params(personality, params)`` (ada_ground.control.personality).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

import numpy as np

from ada_ground.control import gains
from ada_ground.control.hardware import DT_S, HOME_COUNT, SURFACE_COUNT
from ada_ground.control.personality import AFFL_2017, personality_code
from ada_ground.control.state import ControllerState
from ada_ground.errors import AdaGroundError, UsageError
from ada_ground.sim import firmware as fw
from ada_ground.sim import logs as device_logs
from ada_ground.sim import ms5803
from ada_ground.sim import plant as plant_model
from ada_ground.sim.actuator import COUNT, HOMING, POS, new_actuator
from ada_ground.sim.noise import seed_state
from ada_ground.sim.plant import RANGES, PlantConfig
from ada_ground.sim.safety import HOMING_TEXT, Safety, SafetyRefusal, depth_text, timeout_text
from ada_ground.sim.sensor_fast import noise_pa, read_pressure_pa
from firmware_protocol import builds
from firmware_protocol.builds import factory_params
from firmware_protocol.dive import Action, DiveState, allowed, refusal
from firmware_protocol.params import StartMode, check_value, log_decimation, spec
from firmware_protocol.telemetry import Telemetry

WAIT_AFTER_HOMING_LOOPS = 40  # the sketch waits 1 s after homing before taking p0


class AgentBusyError(AdaGroundError):
    """The agent refuses a request in its current state (firmware_protocol.dive's table)."""

    def __init__(self, action: Action, state: DiveState) -> None:
        self.action = action
        self.state = state
        super().__init__(refusal(action, state))


def _require(action: Action, state: DiveState) -> None:
    if not allowed(action, state):
        raise AgentBusyError(action, state)


def plant_config(plant: Mapping[str, float] | None) -> PlantConfig:
    """PlantConfig from overrides; unknown keys and out-of-range values are UsageErrors."""
    cfg = PlantConfig()
    over = dict(plant or {})
    for key, value in over.items():
        if key not in RANGES:
            raise UsageError(f"plant: unknown key {key!r} (allowed: {', '.join(RANGES)})")
        lo, hi, unit, _ = RANGES[key]
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise UsageError(f"plant.{key}: {value!r} is not a number") from None
        if not lo <= v <= hi:
            raise UsageError(f"plant.{key}: {v!r} is out of range (allowed {lo:g} .. {hi:g}"
                             f"{' ' + unit if unit else ''})")
    return replace(cfg, **{k: float(v) for k, v in over.items()})


class SimAgent:
    """One simulated ADA; see the module docstring for the state machine."""

    dt_s = DT_S

    def __init__(self, params: Mapping[str, float] | None = None, *,
                 personality: str = builds.PAPER, plant: Mapping[str, float] | None = None,
                 seed: int = 0, raw_sensor: bool = False) -> None:
        """``raw_sensor``: read the MS5803 through its D1/D2 counts and PROM every loop
        (ada_ground.sim.ms5803, slower); otherwise the kernels' equivalent fast path."""
        self._pers = personality_code(personality)
        self.personality = personality
        self._params = factory_params(personality, params)
        self._cfg = plant_config(plant)
        self._seed = int(seed)
        self._temp_c = round(self._cfg.temperature_c, 2)
        self._raw = bool(raw_sensor)
        self._raw_rng = np.random.default_rng([self._seed, 7])
        self.last_raw_counts: tuple[int, int] | None = None
        self._eeprom = device_logs.ERASED_EEPROM
        self._boots = 0
        self._state = DiveState.IDLE
        self.reboot()

    # --- state ------------------------------------------------------------------------
    def reboot(self) -> None:
        """Power cycle: IDLE, motor homed, RAM log lost; EEPROM and parameters kept.
        An EEPROM v2 being written record by record keeps the records of a dive cut short."""
        if self._state == DiveState.DIVING and self._pers != AFFL_2017:
            self._eeprom = self._partial_eeprom()
        self._state = DiveState.IDLE
        self._t_s = 0.0
        self._k = 0
        self._dive_k = 0
        self._x = np.array([self._cfg.z0_m, 0.0, 0.0, 0.0])
        self._act = new_actuator(HOME_COUNT)
        self._ctl = ControllerState.new()
        self._rng = np.array([seed_state(self._seed, 1000 + self._boots)], dtype=np.uint64)
        self._boots += 1
        self._rec = np.zeros(fw.REC_SIZE)
        self._dive_rec: list[np.ndarray] = []
        self._ram: bytes | None = None
        self._start_requested = False
        self._wait = 0
        self._start_ms = 0
        self._p0_pa = self._cfg.p_atm_pa + self._cfg.rho_water * self._cfg.g_m_s2 * max(
            self._cfg.z0_m, 0.0)
        self._p0_pending = self._raw  # raw path: depth 0 is the first reading, as firmware
        self._safety = Safety()
        self._home_down = 0
        self._repack()
        self._last: Telemetry | None = None

    def _repack(self) -> None:
        self._p64 = gains.pack(self._params)
        self._p32 = self._p64.astype(np.float32)
        self._pv = self._cfg.to_vector(noise_pa(int(self._params["SENS_OSR"])))
        self._n_dive = min(int(round(self._params["DIVE_DURATION"] / DT_S)),
                           device_logs.capacity_loops(self._pers, log_decimation(self._params)))

    @property
    def state(self) -> DiveState:
        return self._state

    @property
    def params(self) -> dict[str, float]:
        return dict(self._params)

    def set_param(self, name: str, value: float) -> float:
        """Validate and store one parameter (ParamError if bad); refused while diving."""
        _require(Action.PARAM_WRITE, self._state)
        stored = check_value(spec(name), value)
        self._params[name] = stored
        self._repack()
        return stored

    def arm(self) -> None:
        """IDLE -> ARMED: start homing; the paper personality takes p0 now."""
        _require(Action.ARM, self._state)
        if self._safety.faults:
            raise SafetyRefusal(self._safety.sensor_text("no dive"))
        self._state = DiveState.ARMED
        self._home_down = 0
        self._act[HOMING] = 0
        self._wait = 0
        self._start_requested = False
        if self._pers != AFFL_2017:
            if self._raw:
                self._p0_pending = True  # the next loop's reading, as the firmware
            else:
                self._p0_pa = self._read_pressure()

    def disarm(self) -> None:
        """ARMED or SURFACED -> IDLE (the agent is picked up and held at z0 again)."""
        _require(Action.DISARM, self._state)
        self._state = DiveState.IDLE
        self._x[:] = (self._cfg.z0_m, 0.0, 0.0, 0.0)

    def start_dive(self) -> None:
        """Request the dive; it begins once homing and the 1 s wait are done."""
        _require(Action.START, self._state)
        self._start_requested = True

    def abort(self) -> None:
        """DIVING -> SURFACING with the records so far stored; ARMED -> IDLE."""
        if self._state == DiveState.DIVING:
            self._end_dive()
        elif self._state == DiveState.ARMED:
            self._state = DiveState.IDLE

    def logs(self) -> dict[int, bytes]:
        """Log id -> raw image as the device stores it (1 EEPROM, 2 RAM log if any).
        While diving, an EEPROM v2 holds the records so far (written one by one)."""
        if self._state == DiveState.DIVING and self._pers != AFFL_2017:
            return {1: self._partial_eeprom()}
        out = {1: self._eeprom}
        if self._ram is not None:
            out[2] = self._ram
        return out

    def erase_logs(self) -> None:
        """EEPROM back to erased (0xFF), RAM log dropped; refused while diving."""
        _require(Action.LOG_ERASE, self._state)
        self._eeprom = device_logs.ERASED_EEPROM
        self._ram = None

    # --- the loop -----------------------------------------------------------------------
    def _read_pressure(self) -> float:
        pg = plant_model.gauge_pressure_pa(self._t_s, self._x[0], self._x[2], self._pv)
        return read_pressure_pa(self._pv[plant_model.P_ATM] + pg,
                                self._pv[plant_model.NOISE_PA], self._rng)

    def _raw_read(self) -> float:
        """One MS5803 read through D1/D2 and the PROM (second-order compensation)."""
        pg = plant_model.gauge_pressure_pa(self._t_s, self._x[0], self._x[2], self._pv)
        reading = ms5803.read(self._pv[plant_model.P_ATM] + pg, self._cfg.temperature_c,
                              int(self._params["SENS_OSR"]), self._raw_rng)
        self.last_raw_counts = (int(reading.d1), int(reading.d2))
        return float(reading.pressure_pa)

    def take_notices(self) -> list[str]:
        """Safety notices (STATUSTEXT texts) since the last call."""
        return self._safety.take()

    def _partial_eeprom(self) -> bytes:
        rec = np.array(self._dive_rec) if self._dive_rec else np.zeros((0, fw.REC_SIZE))
        return device_logs.eeprom_image(self._pers, rec, self._params, log_decimation(self._params),
                              self._start_ms)

    def _mode(self) -> int:
        st = self._state
        if st == DiveState.ARMED:
            if (self._act[HOMING] == 0 and self._act[POS] != 0
                    and self._home_down >= self._params["SAFE_HOME_STEPS"]):
                self._safety.notices.append(HOMING_TEXT)
                self._state = DiveState.IDLE
                return fw.M_HELD
            if self._act[HOMING] < 2:
                return fw.M_HOMING
            if self._start_requested or (
                    self._params["DIVE_START"] == StartMode.PRESSURE
                    and self._rec[fw.R_P] >= 100.0 * self._params["DIVE_START_P"]):
                self._start_requested = True
                self._wait += 1
                if self._wait >= WAIT_AFTER_HOMING_LOOPS:
                    self._begin_dive()
                    return fw.M_DIVING
            return fw.M_HELD
        if st == DiveState.DIVING:
            return fw.M_DIVING
        if st == DiveState.SURFACING:
            return fw.M_SURFACING
        if st == DiveState.SURFACED:
            return fw.M_FREE
        return fw.M_HELD

    def _sensor_faults(self, mode: int) -> int:
        """A sensor fault in this loop's reading: no dive starts, a dive ends."""
        if not self._safety.faults:
            return mode
        if self._state == DiveState.ARMED:
            self._safety.tell_sensor("no dive")
            self._state = DiveState.IDLE
            return fw.M_HELD
        if self._state == DiveState.DIVING:
            self._safety.tell_sensor("surfacing")
            self._end_dive()
            return fw.M_SURFACING
        return mode

    def _begin_dive(self) -> None:
        if self._pers == AFFL_2017:
            if self._raw:
                self._p0_pending = True
            else:
                self._p0_pa = self._read_pressure()
        self._state = DiveState.DIVING
        self._start_ms = int(round(self._t_s * 1000.0))
        self._dive_k = 0
        self._dive_rec = []
        self._ram = None  # the RAM log is written anew
        self._ctl.reset()

    def _end_dive(self) -> None:
        rec = np.array(self._dive_rec) if self._dive_rec else np.zeros((0, fw.REC_SIZE))
        dec = log_decimation(self._params)
        self._eeprom = device_logs.eeprom_image(self._pers, rec, self._params, dec, self._start_ms)
        self._ram = device_logs.ram_image(rec, self._params, self._start_ms)
        self._last_dive = rec
        self._state = DiveState.SURFACING

    def step(self) -> Telemetry:
        """Advance one 25 ms loop (plant + sensor + firmware) and report it."""
        mode = self._mode()
        p_read = self._raw_read() if self._raw else self._read_pressure()
        raw = self.last_raw_counts if self._raw else None
        self._safety.reading(self._params, p_read, raw, self._k == 0)
        mode = self._sensor_faults(mode)
        if self._p0_pending:
            self._p0_pa = p_read
            self._p0_pending = False
        k = self._dive_k if mode == fw.M_DIVING else self._k
        c = self._ctl
        fw.tick(mode, self._pers, k, self._t_s, self._x, self._act, c.cs64, c.cs32, c.psi64,
               c.psi32, c.out, self._p64, self._p32, self._pv, self._rng, self._p0_pa,
               self._rec, p_read)
        rec = self._rec
        r = rec.tolist()  # Python floats: one conversion instead of twelve
        if mode == fw.M_HOMING and r[fw.R_STEPS] < 0:
            self._home_down += -int(r[fw.R_STEPS])
        if mode == fw.M_DIVING:
            self._dive_rec.append(rec.copy())
            self._dive_k += 1
            z_m = r[fw.R_ZM]
            prm = self._params
            if z_m > prm["SAFE_DEPTH_MAX"]:
                self._safety.notices.append(depth_text(z_m, prm["SAFE_DEPTH_MAX"]))
                self._end_dive()
            elif self._dive_k * 25000 >= round(prm["SAFE_TIMEOUT"] * 1e6):
                self._safety.notices.append(timeout_text(prm["SAFE_TIMEOUT"]))
                self._end_dive()
            elif self._dive_k >= self._n_dive:
                self._end_dive()
        else:
            z_m = fw.depth_from_pressure(self._pers, r[fw.R_P], self._p0_pa, self._p64)
            if mode == fw.M_SURFACING and self._act[COUNT] == SURFACE_COUNT:
                self._state = DiveState.SURFACED
        self._k += 1
        self._t_s += DT_S
        tel = Telemetry(self._t_s, self._state, z_m, r[fw.R_ZDOT], r[fw.R_ZDDOT], r[fw.R_ZD],
                        r[fw.R_SIGMA], r[fw.R_DHAT], r[fw.R_ALPHA], r[fw.R_GAMMA], r[fw.R_P],
                        self._temp_c)
        self._last = tel
        return tel

    # --- for tests and the batch: what the agent cannot measure ----------------------
    @property
    def truth(self) -> dict[str, float]:
        """True depth, velocity and horizontal position now."""
        return {"z_m": float(self._x[0]), "w_m_s": float(self._x[1]),
                "x_m": float(self._x[2]), "u_m_s": float(self._x[3])}

    def last_dive_records(self) -> np.ndarray:
        """(n, REC_SIZE) loop records of the last finished dive (firmware.R_* columns)."""
        return getattr(self, "_last_dive", np.zeros((0, fw.REC_SIZE)))
