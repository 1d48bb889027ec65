"""Serve one simulated agent to other programs: a TCP server (like SITL on 5760) and/or a pty.

Every client sees the agent's whole byte stream; bytes from any client go to the agent
(one shared UART, as when two programs share a telemetry radio). The TCP server binds
127.0.0.1 unless told otherwise. The pty is put in raw mode; when nobody reads it,
the agent's bytes are dropped rather than blocking the simulation (a UART with no
listener); behind a USB-serial endpoint with flow control (the published sketch at baud
0) they wait for a slow reader instead, as USB makes the sender wait, and are dropped
only once nobody has read for ``USB_STALL_S`` (as the Teensy's USB serial gives up on a
host that does not read).
"""

from __future__ import annotations

import contextlib
import os
import selectors
import socket
import threading
import time
import tty

from ada_ground.ports.runner import AgentRunner

CHUNK = 4096
PTY_BACKLOG = 64 * 1024  # agent bytes kept for a pty reader before they are dropped
USB_STALL_S = 0.5  # flow control: a full backlog this long means nobody reads the pty


class Server:
    """Moves bytes between an AgentRunner and TCP clients and/or a pty, in a thread."""

    def __init__(self, runner: AgentRunner, *, tcp: tuple[str, int] | None = None,
                 pty: bool = False) -> None:
        self.runner = runner
        self._sel = selectors.DefaultSelector()
        self._clients: list[socket.socket] = []
        self._listener: socket.socket | None = None
        self._pty_master: int | None = None
        self._pty_slave: int | None = None
        self._pty_out = bytearray()
        self._full_since: float | None = None  # when a flow-controlled backlog filled up
        self.tcp_address: tuple[str, int] | None = None
        self.pty_path: str | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.error: BaseException | None = None
        if tcp is not None:
            self._listen(tcp)
        if pty:
            self._open_pty()

    def _listen(self, address: tuple[str, int]) -> None:
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind(address)
        s.listen(4)
        s.setblocking(False)
        self._listener = s
        self.tcp_address = s.getsockname()[:2]
        self._sel.register(s, selectors.EVENT_READ, "accept")

    def _open_pty(self) -> None:
        master, slave = os.openpty()
        tty.setraw(slave)  # no echo, no line editing: a byte pipe like a USB CDC port
        os.set_blocking(master, False)
        self._pty_master, self._pty_slave = master, slave
        self.pty_path = os.ttyname(slave)
        self._sel.register(master, selectors.EVENT_READ, "pty")

    def start(self) -> Server:
        """Start the agent and the byte pump."""
        if not self.runner.running:
            self.runner.start()
        self._thread = threading.Thread(target=self._run, name="ada-sim-serve", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop everything and close the sockets and the pty."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self.runner.stop()
        for c in self._clients:
            c.close()
        if self._listener is not None:
            self._listener.close()
        for fd in (self._pty_master, self._pty_slave):
            if fd is not None:
                with contextlib.suppress(OSError):
                    os.close(fd)

    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                for key, _ in self._sel.select(timeout=0.005):
                    self._readable(key)
                data = self.runner.read(CHUNK, 0) if self._room() else b""
                if data:
                    self._broadcast(data)
                else:
                    self._flush_pty()
                if self.runner.error is not None:
                    raise self.runner.error
        except BaseException as exc:  # kept for the CLI to report
            self.error = exc

    def _readable(self, key: selectors.SelectorKey) -> None:
        if key.data == "accept":
            assert self._listener is not None
            conn, _ = self._listener.accept()
            conn.settimeout(2.0)  # sendall waits for a slow reader, then gives it up
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            self._clients.append(conn)
            self._sel.register(conn, selectors.EVENT_READ, "client")
        elif key.data == "client":
            conn = key.fileobj
            assert isinstance(conn, socket.socket)
            try:
                data = conn.recv(CHUNK)
            except (BlockingIOError, InterruptedError, TimeoutError):
                return
            except OSError:
                data = b""
            if data:
                self.runner.write(data)
            else:
                self._drop(conn)
        elif key.data == "pty":
            assert self._pty_master is not None
            try:
                data = os.read(self._pty_master, CHUNK)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:  # EIO: no process has the slave open; keep serving
                return
            if data:
                self.runner.write(data)

    def _drop(self, conn: socket.socket) -> None:
        with contextlib.suppress(KeyError, ValueError):
            self._sel.unregister(conn)
        with contextlib.suppress(ValueError):
            self._clients.remove(conn)
        conn.close()

    def _broadcast(self, data: bytes) -> None:
        for conn in list(self._clients):
            try:
                conn.sendall(data)
            except OSError:  # includes a client that stopped reading for 2 s
                self._drop(conn)
        if self._pty_master is not None:
            self._pty_out += data
            if len(self._pty_out) > PTY_BACKLOG and not self.runner.flow_control:
                self._pty_out.clear()  # nobody reads the pty
        self._flush_pty()

    def _room(self) -> bool:
        """False while a flow-controlled pty reader is a backlog behind (for at most
        USB_STALL_S: then nobody reads, and the backlog is dropped)."""
        if not (self.runner.flow_control and len(self._pty_out) >= PTY_BACKLOG):
            self._full_since = None
            return True
        now = time.monotonic()
        if self._full_since is None:
            self._full_since = now
        elif now - self._full_since > USB_STALL_S:
            self._pty_out.clear()
            self._full_since = None
            return True
        return False

    def _flush_pty(self) -> None:
        if self._pty_master is None or not self._pty_out:
            return
        try:
            n = os.write(self._pty_master, self._pty_out)
        except (BlockingIOError, InterruptedError):
            return
        except OSError:
            self._pty_out.clear()
            return
        del self._pty_out[:n]


def parse_tcp(text: str) -> tuple[str, int]:
    """``HOST:PORT`` or ``PORT`` (host 127.0.0.1) -> address, also in MAVProxy's forms
    ``tcp:HOST:PORT`` and ``tcpin:HOST:PORT``; ValueError naming what is wrong."""
    for prefix in ("tcpin:", "tcp:"):
        if text.startswith(prefix):
            text = text[len(prefix):]
            break
    host, sep, port = text.rpartition(":")
    if not sep:
        host, port = "127.0.0.1", text
    if not port.strip().isdigit():
        raise ValueError(f"{port!r} is not a port number (HOST:PORT or PORT, e.g. "
                         "127.0.0.1:5760)")
    n = int(port)
    if not 0 <= n <= 65535:
        raise ValueError(f"not a TCP port: {port!r}")
    return host or "127.0.0.1", n
