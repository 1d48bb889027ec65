"""Helpers shared by the ground-station tests: a faulty wire around a real port, a dive."""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import serial

from ada_ground.station import dive as dive_ops
from ada_ground.station.link import Link
from firmware_protocol.dive import DiveState

FAST = "sim://?speed=40&baud=0&seed=1"
FIRMWARES = ("python", "sitl")  # the agents the ground-station suite runs against


def fast_url(firmware: str = "python", base: str = FAST) -> str:
    """``base`` (a sim:// URL) running the Python agent or the SITL firmware."""
    return base if firmware == "python" else f"{base}&firmware={firmware}"


def endpoint(firmware: str = "python", params=None, *, seed: int = 0,  # noqa: ANN001
             personality: str = "paper", flash=None, build: str = "paper", uid: int = 7):
    """An agent endpoint of either kind: a Responder around a SimAgent, or a SitlAgent."""
    if firmware == "sitl":
        from ada_ground.sitl.agent import SitlAgent

        return SitlAgent(params, personality=personality, seed=seed, flash=flash,
                         build=build, uid=uid)
    from ada_ground.link.responder import Responder
    from ada_ground.sim.agent import SimAgent

    agent = SimAgent(params, personality=personality, seed=seed)
    return Responder(agent, flash=flash, build=build, uid=uid)


def held(ep):  # noqa: ANN001, ANN201
    """What an endpoint holds (params, logs(), state): the SimAgent behind a Responder,
    or the SitlAgent itself."""
    return getattr(ep, "agent", ep)


class FilterWire(serial.SerialBase):
    """A byte pipe between the station and a real port that drops outgoing frames
    ``drop(frame) -> bool`` says to drop (a faulty wire, not a stand-in for our code)."""

    def __init__(self, inner: serial.SerialBase, drop: Callable[[bytes], bool]) -> None:
        self.inner = inner
        self.drop = drop
        self.dropped = 0
        self._pending = b""
        super().__init__()
        self.is_open = True
        self._port = inner.port

    def open(self) -> None:
        pass

    def close(self) -> None:
        self.inner.close()
        self.is_open = False

    @property
    def in_waiting(self) -> int:
        return self.inner.in_waiting

    def read(self, size: int = 1) -> bytes:
        return self.inner.read(size)

    def write(self, data: bytes) -> int:
        buf = self._pending + bytes(data)
        out = bytearray()
        i = 0
        while i + 2 <= len(buf) and buf[i] == 0xFD:
            n = buf[i + 1] + 12
            if i + n > len(buf):
                break
            f = buf[i:i + n]
            if self.drop(f):
                self.dropped += 1
            else:
                out += f
            i += n
        self._pending = buf[i:]
        self.inner.write(bytes(out))
        return len(data)

    def _reconfigure_port(self) -> None:
        pass


def agent_of(link: Link):
    """The agent behind a sim:// port (for comparing with what it holds): the SimAgent
    behind the Responder, or the SitlAgent."""
    port = link.port.inner if isinstance(link.port, FilterWire) else link.port
    return held(port.runner.responder)


def dive_and_surface(link: Link, duration_s: float = 6.0, timeout_s: float = 20.0) -> None:
    """Short dive, wait (wall clock) until the agent reports SURFACED."""
    from ada_ground.station import params

    params.set_one(link, "DIVE_DURATION", duration_s)
    dive_ops.start(link)
    dive_ops.wait_for_state(link, DiveState.SURFACED, timeout_s)


_DIVED: dict[tuple[str, float], object] = {}


def dived_agent(personality: str = "paper", duration_s: float = 20.0,
                firmware: str = "python"):
    """A SimAgent that has dived and surfaced (cores over SessionPair, simulated time);
    a fresh copy each call, so every run starts alike. ``firmware="sitl"``: a SitlAgent
    endpoint that dived the same way (built anew each call: it cannot be copied)."""
    import copy

    from ada_ground.link import ops
    from ada_ground.link.responder import Responder
    from ada_ground.link.session import Session
    from ada_ground.sim.agent import SimAgent
    from ada_ground.testing.pair import SessionPair
    from firmware_protocol.mavlink import Command

    if firmware == "sitl":
        from ada_ground.sitl.agent import SitlAgent

        sitl = SitlAgent({"DIVE_DURATION": duration_s}, personality=personality, seed=3,
                         build="paper", uid=7)
        pair = SessionPair(Session(), sitl)
        for c in ((Command.ARM_DISARM, 1), (Command.START_DIVE,)):
            assert pair.run_op(ops.CommandOp(pair.ground, *c)).done
        assert pair.run_until(lambda: pair.ground.state == DiveState.SURFACED,
                              duration_s + 30)
        return sitl
    key = (personality, duration_s)
    if key not in _DIVED:
        agent = SimAgent({"DIVE_DURATION": duration_s}, personality=personality, seed=3)
        pair = SessionPair(Session(), Responder(agent, build="paper", uid=7))
        for c in ((Command.ARM_DISARM, 1), (Command.START_DIVE,)):
            assert pair.run_op(ops.CommandOp(pair.ground, *c)).done
        assert pair.run_until(lambda: pair.ground.state == DiveState.SURFACED,
                              duration_s + 30)
        _DIVED[key] = agent
    return copy.deepcopy(_DIVED[key])


def cli(capsys, *args: str) -> tuple[int, str, str]:
    """Run ``ada-ground ARGS`` in this process; (exit code, stdout, stderr)."""
    from ada_ground.cli.main import main

    old = sys.argv
    sys.argv = ["ada-ground", *args]
    try:
        main()
        code = 0
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    finally:
        sys.argv = old
    out, err = capsys.readouterr()
    return code, out, err


@contextmanager
def served_dived_agent(seed: int, baud: int, dive_s: float, timeout_s: float,
                       firmware: str = "python") -> Iterator[tuple[str, object]]:
    """A simulated agent served on 127.0.0.1 (speed 40, paced at ``baud``; 0 = unpaced)
    that has dived for ``dive_s`` and surfaced: (its socket:// URL, its endpoint)."""
    from ada_ground.ports.endpoints import SimOptions, make_endpoint
    from ada_ground.ports.runner import AgentRunner
    from ada_ground.ports.serve import Server

    runner = AgentRunner(make_endpoint(SimOptions(seed=seed, firmware=firmware)), speed=40,
                         baud=baud)
    server = Server(runner, tcp=("127.0.0.1", 0)).start()
    try:
        host, port = server.tcp_address
        url = f"socket://{host}:{port}"
        with Link.open(url) as link:
            link.connect()
            dive_and_surface(link, dive_s, timeout_s)
        yield url, runner.responder
    finally:
        server.stop()


@contextmanager
def pty_sending(data: bytes, *, repeat: bool = False, start: bool = True,
                after_open: bool = False, chunk: int = 4096
                ) -> Iterator[tuple[str, Callable[[], None]]]:
    """A pseudo-terminal (raw mode) whose other end writes ``data`` once (or over and
    over), then stays open and silent: (the device path, a function that starts the
    writing when ``start`` is False). Opening a port flushes what arrived before, so
    ``after_open`` waits until a program has configured the port (its speed changes)."""
    import os
    import termios
    import threading
    import tty

    master, slave = os.openpty()
    tty.setraw(slave)
    os.set_blocking(master, False)  # a full pty must not keep the writer from stopping
    speed = termios.tcgetattr(slave)[4]
    stop, go = threading.Event(), threading.Event()

    def send() -> None:
        go.wait()
        while after_open and not stop.wait(0.005):
            if termios.tcgetattr(slave)[4] != speed:  # pyserial set its baud rate...
                stop.wait(0.1)  # ... and flushes the input right after
                break
        while not stop.is_set():
            view = memoryview(data)
            while view and not stop.is_set():
                try:
                    view = view[os.write(master, view[:chunk]):]
                except BlockingIOError:
                    stop.wait(0.001)
                except OSError:
                    return
            if not repeat:
                return

    thread = threading.Thread(target=send, daemon=True)
    thread.start()
    if start:
        go.set()
    try:
        yield os.ttyname(slave), go.set
    finally:
        stop.set()
        go.set()
        thread.join(timeout=2.0)
        os.close(master)
        os.close(slave)
