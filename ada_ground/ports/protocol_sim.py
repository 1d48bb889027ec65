"""pyserial URL handler ``sim://``: the simulated ADA in this process, as a serial port.

``sim://?plan=plans/hold.toml&speed=20&seed=1&personality=paper&baud=115200&flash=FILE``
(``&firmware=sitl``: the firmware core in SITL instead of the Python agent)

``sim://?build=published&speed=20&seed=1&press=0&join=30000&noise=1e-4&baud=0``: an ADA
running the published sketch (no MAVLink; its text on the wire): pressed under water
``press`` agent seconds after power-up (``never``: not at all), heard from ``join`` bytes
into its dump (default: from power-up), with a fraction ``noise`` of the dump's
characters corrupted. Its port is USB serial: ``baud=0`` (its default) is as fast as the
host reads; ``baud=9600`` a 9600-baud UART.

pyserial finds this module because :mod:`ada_ground.ports` adds itself to
``serial.protocol_handler_packages``; ``serial.serial_for_url("sim://...")`` then
imports ``ada_ground.ports.protocol_sim`` and uses its ``Serial``. Bytes move at
``baud / 10`` per second (8N1) unless ``baud=0``; the agent runs at 40 Hz x ``speed``
in a background thread. pyserial's own ``baudrate`` argument is ignored (a simulated
UART has no clock to mismatch).
"""

from __future__ import annotations

import urllib.parse

from serial.serialutil import PortNotOpenError, SerialBase, SerialException

from ada_ground.ports.endpoints import FIRMWARES, SimOptions, make_endpoint, warm_up
from ada_ground.ports.runner import AgentRunner

OPTIONS = ("plan", "speed", "seed", "personality", "baud", "flash", "firmware", "build",
           "press", "join", "noise")
PUBLISHED_ONLY = ("press", "join", "noise")


def parse_url(url: str) -> tuple[SimOptions, float, int]:
    """(agent options, speed, baud) from a ``sim://`` URL; SerialException if malformed."""
    parts = urllib.parse.urlsplit(url)
    if parts.scheme != "sim":
        raise SerialException(f"expected a sim:// URL, got {url!r}")
    try:
        q = {k: v[-1] for k, v in urllib.parse.parse_qs(parts.query, True).items()}
    except ValueError as exc:
        raise SerialException(f"sim://: bad query {parts.query!r}: {exc}") from None
    for key in q:
        if key not in OPTIONS:
            raise SerialException(f"sim://: unknown option {key!r} (known: {', '.join(OPTIONS)})")
    build = q.get("build") or None
    if build is None:
        for key in PUBLISHED_ONLY:
            if key in q:
                raise SerialException(f"sim://: {key} is an option of build=published")
    try:
        speed = float(q.get("speed", "1"))
        baud = int(q.get("baud", "115200" if build is None else "0"))
        seed = int(q["seed"]) if "seed" in q else None
        press = q.get("press", "0")
        press_s = None if press == "never" else float(press)
        join = int(q["join"]) if "join" in q else None
        noise = float(q.get("noise", "0"))
    except ValueError as exc:
        raise SerialException(f"sim://: {exc}") from None
    if not speed > 0:
        raise SerialException(f"sim://: speed must be > 0, not {speed!r}")
    if baud < 0:
        raise SerialException(f"sim://: not a valid baud rate: {baud!r}")
    firmware = q.get("firmware") or "python"
    if firmware not in FIRMWARES:
        raise SerialException(f"sim://: firmware must be one of {', '.join(FIRMWARES)}, "
                              f"not {firmware!r}")
    opts = SimOptions(plan=q.get("plan") or None, personality=q.get("personality") or None,
                      seed=seed, flash=q.get("flash") or None, firmware=firmware,
                      build=build, press_s=press_s, join_bytes=join, noise=noise)
    return opts, speed, baud


class Serial(SerialBase):
    """A serial port whose other end is a simulated ADA."""

    def __init__(self, *args, **kwargs) -> None:
        self.runner: AgentRunner | None = None
        super().__init__(*args, **kwargs)

    def open(self) -> None:
        if self.is_open:
            raise SerialException("Port is already open.")
        if self._port is None:
            raise SerialException("Port must be configured before it can be used.")
        opts, speed, baud = parse_url(self._port)
        responder = make_endpoint(opts)
        warm_up(responder.personality, opts.firmware)
        self.runner = AgentRunner(responder, speed=speed, baud=baud).start()
        self.is_open = True

    def close(self) -> None:
        if self.runner is not None:
            self.runner.stop()
            self.runner = None
        self.is_open = False

    def _reconfigure_port(self) -> None:
        """Nothing to configure on a simulated UART."""

    def _check(self) -> AgentRunner:
        if not self.is_open or self.runner is None:
            raise PortNotOpenError()
        if self.runner.error is not None:
            raise SerialException(f"sim://: the simulated agent stopped: {self.runner.error!r}")
        return self.runner

    @property
    def in_waiting(self) -> int:
        return self._check().in_waiting

    def read(self, size: int = 1) -> bytes:
        return self._check().read(size, self._timeout)

    def write(self, data: bytes) -> int | None:
        data = bytes(data)
        self._check().write(data)
        return len(data)

    def reset_input_buffer(self) -> None:
        self._check().reset_input()

    def reset_output_buffer(self) -> None:
        self._check()

    @property
    def out_waiting(self) -> int:
        return 0

    def _update_break_state(self) -> None:
        pass

    def _update_rts_state(self) -> None:
        pass

    def _update_dtr_state(self) -> None:
        pass

    @property
    def cts(self) -> bool:
        return True

    @property
    def dsr(self) -> bool:
        return True

    @property
    def ri(self) -> bool:
        return False

    @property
    def cd(self) -> bool:
        return True
