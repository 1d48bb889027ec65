"""Every decoder the project has, as fuzz targets: ``run(bytes)``, valid seeds, a CRC fixup.

Shared by the short hypothesis runs (tests/test_fuzz_decoders.py) and the long runs
(bench/fuzz.py, ``make fuzz``). A decoder that has not landed yet is listed with the
reason it is missing, so its tests skip instead of failing.

Contract checked for every input: the only exceptions are ours (``ALLOWED``), each
input finishes within ``max_s`` of CPU time, and the traced allocation peak stays
under ``max_mb`` (a header claiming 2**32 records must not allocate them).

Mutations are ``(kind, a, b)`` integer triples applied by :func:`mutate`, so hypothesis
can shrink them and the long runs can draw them from a seeded ``random.Random``.
"""

from __future__ import annotations

import importlib
import random
import signal
import struct
import tracemalloc
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass

from ada_ground.errors import AdaGroundError
from analysis.errors import AnalysisError
from firmware_protocol.errors import ProtocolError

ALLOWED: tuple[type[BaseException], ...] = (ProtocolError, AdaGroundError, AnalysisError)
MAX_S = 2.0  # CPU seconds per input (generous for CI; typical is < 5 ms)
MAX_MB = 64.0  # traced allocation peak per input

# 32-bit values that break length and count fields
INTERESTING = (0, 1, 0x7F, 0x80, 0xFF, 0x7FFF, 0x8000, 0xFFFF, 144_001, 2**31 - 1, 2**31,
               2**32 - 1, 2560, 2048, 128)


@dataclass(frozen=True)
class Target:
    """One decoder: ``run`` takes bytes; ``fixup`` repairs a checksum after a mutation."""

    name: str
    run: Callable[[bytes], object]
    seeds: tuple[bytes, ...]
    fixup: Callable[[bytes], bytes] | None = None
    slow: bool = False  # each input costs > 1 ms: fewer examples in the short run
    known: Callable[[bytes], str | None] | None = None  # input -> known finding it hits


@dataclass(frozen=True)
class Finding:
    """A foreign exception, hang or allocation found in someone's decoder (not fixed yet)."""

    target: str
    data: bytes  # minimal input
    reason: str


class Hang(Exception):
    """An input ran longer than its CPU-time bound."""


# -- mutations ---------------------------------------------------------------------------

N_KINDS = 8


def mutate(data: bytes, ops: Sequence[tuple[int, int, int]]) -> bytes:
    """Apply ``(kind, a, b)`` ops: bit flip, byte set, truncate, insert, delete, repeat,
    32-bit little/big-endian interesting value. Positions are taken modulo the length."""
    buf = bytearray(data)
    for kind, a, b in ops:
        n = len(buf)
        k = kind % N_KINDS
        pos = a % (n + 1)
        if k == 0 and n:
            buf[a % n] ^= 1 << (b % 8)
        elif k == 1 and n:
            buf[a % n] = b % 256
        elif k == 2:
            del buf[pos:]
        elif k == 3:
            buf[pos:pos] = random.Random(b).randbytes(1 + b % 16)
        elif k == 4:
            del buf[pos : pos + 1 + b % 64]
        elif k == 5:
            buf[pos:pos] = buf[pos : pos + 1 + b % 64] * (1 + b % 3)
        elif k in (6, 7) and n >= 4:
            at = a % (n - 3)
            value = INTERESTING[b % len(INTERESTING)]
            struct.pack_into("<I" if k == 6 else ">I", buf, at, value)
    return bytes(buf)


def random_ops(rnd: random.Random, max_ops: int = 6) -> list[tuple[int, int, int]]:
    """Mutation ops drawn from ``rnd`` (for the long runs)."""
    return [(rnd.randrange(N_KINDS), rnd.getrandbits(32), rnd.getrandbits(32))
            for _ in range(rnd.randint(1, max_ops))]


# -- the bounded run ---------------------------------------------------------------------


@contextmanager
def cpu_limit(seconds: float) -> Iterator[None]:
    """Raise Hang if the block uses more than ``seconds`` of CPU (SIGPROF; main thread)."""

    def _on_timer(signum: int, frame: object) -> None:
        raise Hang(f"more than {seconds:g} s of CPU for one input")

    old = signal.signal(signal.SIGPROF, _on_timer)
    signal.setitimer(signal.ITIMER_PROF, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_PROF, 0)
        signal.signal(signal.SIGPROF, old)


def check(target: Target, data: bytes, *, max_s: float = MAX_S, max_mb: float = MAX_MB,
          trace: bool = True) -> None:
    """Run ``target`` on ``data`` (and on its fixed-up version); our errors are fine.

    A foreign exception propagates; a Hang or an AssertionError reports the bounds."""
    inputs = [data]
    if target.fixup is not None:
        fixed = target.fixup(data)
        if fixed != data:
            inputs.append(fixed)
    tracing = tracemalloc.is_tracing()
    if trace and not tracing:
        tracemalloc.start()
    try:
        for blob in inputs:
            if target.known is not None and target.known(blob) is not None:
                continue  # tracked by a strict xfail in test_fuzz_decoders.py
            base = tracemalloc.get_traced_memory()[0]
            tracemalloc.reset_peak()
            with cpu_limit(max_s):
                try:
                    target.run(blob)
                except ALLOWED:
                    pass
            if not trace:
                continue
            peak_mb = (tracemalloc.get_traced_memory()[1] - base) / 2**20
            assert peak_mb <= max_mb, f"{target.name}: {peak_mb:.0f} MB for {len(blob)} bytes"
    finally:
        if trace and not tracing:
            tracemalloc.stop()


# -- the targets -------------------------------------------------------------------------


def _crc_fixup(crc_offset: int, header_size: int) -> Callable[[bytes], bytes]:
    """Recompute a CRC-32 field (zlib, over the image without the field) after a mutation."""
    from firmware_protocol._layout import crc32_without

    def fix(data: bytes) -> bytes:
        if len(data) < header_size:
            return data
        buf = bytearray(data)
        crc = crc32_without(data, crc_offset, crc_offset + 4)
        struct.pack_into("<I", buf, crc_offset, crc)
        return bytes(buf)

    return fix


def mavlink_fixup(data: bytes) -> bytes:
    """Re-seal every MAVLink 2 frame's checksum (pymavlink's x25crc + CRC_EXTRA), so a
    mutated payload reaches the session instead of stopping at the CRC check."""
    from pymavlink.dialects.v20 import common as mavlink

    buf = bytearray(data)
    pos = 0
    while pos + 10 <= len(buf):
        if buf[pos] != 0xFD:
            pos += 1
            continue
        n = buf[pos + 1]
        msgid = int.from_bytes(buf[pos + 7 : pos + 10], "little")
        end = pos + 10 + n
        entry = mavlink.mavlink_map.get(msgid)
        if entry is None or end + 2 > len(buf):
            pos += 1
            continue
        crc = mavlink.x25crc(bytes(buf[pos + 1 : end]))
        crc.accumulate(bytes([entry.crc_extra]))
        buf[end : end + 2] = crc.crc.to_bytes(2, "little")
        pos = end + 2 + (13 if buf[pos + 2] & 1 else 0)
    return bytes(buf)


def _eeprom_v1() -> Target:
    from firmware_protocol import eeprom_v1 as v1

    def run(data: bytes) -> None:
        v1.to_frame(v1.decode(data))

    rnd = random.Random(1)
    full = v1.from_values(*[[rnd.uniform(-5, 5) for _ in range(128)] for _ in range(4)])
    part = v1.from_values([0.1, 0.2, 0.3], [0.0] * 3, [1.0] * 3, [-57.5, 0.0, 47.97])
    return Target("eeprom-v1", run, (v1.encode(full), v1.encode(part), b"\xff" * 2048))


def _ramlog() -> Target:
    from firmware_protocol import ramlog

    def run(data: bytes) -> None:
        ramlog.to_frame(ramlog.decode(data))

    seeds = tuple(
        ramlog.encode(ramlog.from_values([0.01 * i for i in range(n)], [1.0] * n,
                                         dive_start_ms=n))
        for n in (0, 3, 40)
    )
    return Target("ram-log", run, seeds,
                  _crc_fixup(ramlog.CRC_OFFSET, ramlog.HEADER_SIZE))


def _eeprom_v2() -> Target:
    v2 = importlib.import_module("firmware_protocol.eeprom_v2")

    def run(data: bytes) -> None:
        v2.to_frame(v2.decode(data))

    seeds = tuple(v2.encode(log) for log in _v2_logs(v2))
    fix = None
    if hasattr(v2, "CRC_OFFSET") and hasattr(v2, "HEADER_SIZE"):
        fix = _crc_fixup(v2.CRC_OFFSET, v2.HEADER_SIZE)
    return Target("eeprom-v2", run, seeds, fix)


def _v2_logs(v2: object) -> list[object]:
    """A few v2 logs built through the module's own ``from_values`` (signature sniffed)."""
    import inspect

    build = v2.from_values  # type: ignore[attr-defined]
    names = [p.name for p in inspect.signature(build).parameters.values()
             if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    out = []
    for n in (0, 3, 50):
        out.append(build(*[[0.01 * i for i in range(n)] for _ in names]))
    return out


def _textdump() -> Target:
    td = importlib.import_module("firmware_protocol.textdump")

    def run(data: bytes) -> None:
        td.to_frame(td.decode(data))

    n = td.BLOCK_LINES
    block = td.render_block([0.3 * i / n for i in range(n)], [-57.5 + 0.04 * i for i in range(n)])
    seeds = (
        ("dummy\r\n" * 3 + "up, up, up you go\r\n").encode() + block[-1500:].encode(),
        block[-2000:].encode() + block[:2000].encode(),  # a capture across a separator
        block[-600:].encode() + block[:300].encode(),
    )
    return Target("text-dump", run, seeds, slow=True)


def _meta_json() -> Target:
    from firmware_protocol import logfolder as lf
    from firmware_protocol import params

    def run(data: bytes) -> None:
        lf.load_meta(data)

    meta = lf.build_meta(source="sim", personality="paper", controller="affl",
                         params=params.defaults(), plan={"name": "hold", "z_m": 0.5},
                         seed=3, firmware="sim 0.1.0",
                         files={lf.EEPROM_BIN: "0" * 64}, download={"retries": 2})
    return Target("meta-json", run, (lf.dump_meta(meta), b"{}", b"[]"))


def _sniff() -> Target:
    from firmware_protocol import images

    return Target("sniff", images.sniff, (b"ADAR" + bytes(28), b"0.1, 2.0\r\n" * 5, bytes(2048)))


def _ground_session() -> Target:
    from pymavlink.dialects.v20 import common as mavlink

    from ada_ground.link.session import Session
    from firmware_protocol import mavlink as profile
    from firmware_protocol.dive import DiveState

    def run(data: bytes) -> None:
        s = Session(record=True)
        half = len(data) // 2  # every input is also fed split in two
        s.receive_data(data[:half])
        s.receive_data(data[half:])
        s.events()
        _ = s.stats

    mav = mavlink.MAVLink(None, srcSystem=profile.AGENT_SYSID,
                          srcComponent=profile.AGENT_COMPID)
    msgs = [
        profile.agent_heartbeat(DiveState.DIVING),
        profile.param_value("CTRL_LAMBDA", 0.8) if _has_param("CTRL_LAMBDA") else None,
        profile.autopilot_version("sim 0.1.0", 42),
        mavlink.MAVLink_log_entry_message(1, 2, 2, 0, 2048),
        mavlink.MAVLink_log_data_message(1, 90, 90, bytes(range(90))),
        mavlink.MAVLink_command_ack_message(400, 0),
        mavlink.MAVLink_statustext_message(4, b"refused: diving"),
        mavlink.MAVLink_named_value_float_message(1000, b"SIGMA", 0.1),
        mavlink.MAVLink_global_position_int_message(1000, 0, 0, -500, -500, 0, 0, 3, 0xFFFF),
    ]
    frames = [bytes(m.pack(mav)) for m in msgs if m is not None]
    return Target("mavlink-ground", run, (b"".join(frames), frames[0], frames[3]),
                  mavlink_fixup, known=nonfinite_int_param)


def nonfinite_int_param(data: bytes) -> str | None:
    """Known finding F3: an INT32 PARAM_VALUE holding NaN or inf escapes as ValueError /
    OverflowError from firmware_protocol.mavlink.decode_param_value."""
    import math

    from pymavlink.dialects.v20 import common as mavlink

    parser = mavlink.MAVLink(None)
    parser.robust_parsing = True
    for msg in parser.parse_buffer(data) or []:
        if msg.get_type() == "PARAM_VALUE" and msg.param_type == mavlink.MAV_PARAM_TYPE_INT32 \
                and not math.isfinite(msg.param_value):
            return "F3"
    return None


# what the agent sends: the ground session must survive any field values in them
DEVICE_MESSAGES = ("HEARTBEAT", "PARAM_VALUE", "COMMAND_ACK", "LOG_ENTRY", "LOG_DATA",
                   "AUTOPILOT_VERSION", "STATUSTEXT", "NAMED_VALUE_FLOAT",
                   "GLOBAL_POSITION_INT", "VFR_HUD", "SCALED_PRESSURE2")


def device_classes() -> list[type]:
    """pymavlink message classes of DEVICE_MESSAGES, in that order."""
    from pymavlink.dialects.v20 import common as mavlink

    by_name = {c.msgname: c for c in mavlink.mavlink_map.values()}
    return [by_name[n] for n in DEVICE_MESSAGES]


def device_frames(records: Sequence[tuple[int, bytes]]) -> bytes:
    """MAVLink 2 frames from the agent (system 1, component 1) with the given raw
    payloads, ``(message index in DEVICE_MESSAGES, payload)``; checksums sealed by
    :func:`mavlink_fixup`, so every field value reaches the session's decoder."""
    classes = device_classes()
    out = bytearray()
    for seq, (index, payload) in enumerate(records):
        cls = classes[index % len(classes)]
        body = payload[: cls.unpacker.size] or b"\0"
        out += bytes([0xFD, len(body), 0, 0, seq % 256, 1, 1]) + cls.id.to_bytes(3, "little")
        out += body + b"\0\0"
    return mavlink_fixup(bytes(out))


def fields_to_frames(data: bytes) -> bytes:
    """Fuzz bytes as records ``index, length, payload...`` -> sealed device frames."""
    records, pos = [], 0
    while pos + 2 <= len(data):
        n = data[pos + 1]
        records.append((data[pos], data[pos + 2 : pos + 2 + n]))
        pos += 2 + n
    return device_frames(records)


def _device_fields() -> Target:
    """Any field values in the messages the agent sends, through session and log ops."""
    download = _log_download()
    classes = device_classes()

    def run(data: bytes) -> None:
        download.run(fields_to_frames(data))

    ids = {cls.id: i for i, cls in enumerate(classes)}
    seed = bytearray()
    stream = _ground_session().seeds[0]  # real frames packed by pymavlink
    pos = 0
    while pos + 12 <= len(stream):
        n = stream[pos + 1]
        msgid = int.from_bytes(stream[pos + 7 : pos + 10], "little")
        if msgid in ids:
            seed += bytes([ids[msgid], n]) + stream[pos + 10 : pos + 10 + n]
        pos += n + 12
    entry = ids[classes[DEVICE_MESSAGES.index("LOG_ENTRY")].id]
    small = bytes([entry, 14]) + bytes(4) + (200).to_bytes(4, "little") + bytes([1, 0, 1, 0, 1, 0])
    return Target("mavlink-fields", run, (bytes(seed), small), slow=True,
                  known=lambda d: nonfinite_int_param(fields_to_frames(d)))


def _has_param(name: str) -> bool:
    from firmware_protocol import params

    return any(p.name == name for p in params.PARAMS)


def _log_download() -> Target:
    """The device answers a log list + download: its LOG_ENTRY and LOG_DATA drive the ops."""
    from pymavlink.dialects.v20 import common as mavlink

    from ada_ground.link.events import LogEntryReceived
    from ada_ground.link.logops import LogDownload, LogList, LogTransfer
    from ada_ground.link.session import Session
    from firmware_protocol import mavlink as profile

    def run(data: bytes) -> None:
        s = Session()
        listing = LogList(s)
        listing.start(0.0)
        s.receive_data(data)
        downloads: list[LogDownload] = []
        for ev in s.events():
            listing.handle(ev)
            if isinstance(ev, LogEntryReceived) and ev.log_id > 0:
                op = LogDownload(s, LogTransfer(ev.log_id, ev.size_bytes))
                op.start(0.0)
                downloads.append(op)
            for op in downloads:
                op.handle(ev)
                op.tick(1.0)

    mav = mavlink.MAVLink(None, srcSystem=profile.AGENT_SYSID,
                          srcComponent=profile.AGENT_COMPID)
    frames = [mavlink.MAVLink_log_entry_message(1, 1, 1, 0, 200).pack(mav)]
    frames += [mavlink.MAVLink_log_data_message(1, ofs, min(90, 200 - ofs),
                                                bytes(90)).pack(mav) for ofs in (0, 90, 180)]
    return Target("mavlink-log-download", run, (b"".join(bytes(f) for f in frames),),
                  mavlink_fixup, known=nonfinite_int_param)


# LOG_ENTRY(id=1, num_logs=1, last_log_num=1, time_utc=0, size=2**32 - 1) from the agent
HUGE_LOG_ENTRY = bytes.fromhex("fd0d000000010176000000000000ffffffff010001000103d7")

# findings that were fixed: their minimal inputs stay in the tests as regressions
FIXED: tuple[Finding, ...] = (
    Finding("mavlink-log-download", HUGE_LOG_ENTRY,
            "ada_ground/link/ops.py: LogDownload.start on a LOG_ENTRY of size 2**32-1 built "
            "a 47.7-million-slot missing() list (> 60 s CPU, GBs); fixed in c68fe05"),
    Finding("mavlink-ground", bytes.fromhex(  # PARAM_VALUE CTRL_KIND = NaN, type INT32
        "fd1900000001011600000000c07f150000004354524c5f4b494e440000000000000006dc1c"),
        "firmware_protocol/mavlink.py decode_param_value: round(NaN) of an INT32 "
        "PARAM_VALUE from the device raised ValueError; now a rejected frame (bad_values)"),
    Finding("mavlink-ground", bytes.fromhex(  # PARAM_VALUE CTRL_KIND = inf, type INT32
        "fd1900000001011600000000807f150000004354524c5f4b494e440000000000000006aa7c"),
        "firmware_protocol/mavlink.py decode_param_value: round(inf) of an INT32 "
        "PARAM_VALUE from the device raised OverflowError; now a rejected frame"),
    Finding("plan-file", b"\x9e",
            "ada_ground/sim/plan.py: load_plan reads with read_text(encoding='utf-8') and "
            "let UnicodeDecodeError out for a file that is not UTF-8; now a PlanError"),
)

FINDINGS: tuple[Finding, ...] = ()


def _params_file(suffix: str, seeds: tuple[bytes, ...]) -> Callable[[], Target]:
    def build() -> Target:
        import tempfile
        from pathlib import Path

        from analysis.inputs import load_params_file

        path = Path(tempfile.mkdtemp(prefix="fuzz-params-")) / f"params{suffix}"

        def run(data: bytes) -> None:
            path.write_bytes(data)
            load_params_file(path)

        return Target(f"params{suffix.replace('.', '-')}", run, seeds, slow=True)

    return build


def _plan_file() -> Target:
    import tempfile
    from pathlib import Path

    plan = importlib.import_module("ada_ground.sim.plan")
    path = Path(tempfile.mkdtemp(prefix="fuzz-plan-")) / "plan.toml"

    def run(data: bytes) -> None:
        path.write_bytes(data)
        plan.load_plan(path)

    seeds = (
        b'name = "hold"\ntrials = 4\nseed = 1\nduration_s = 64.0\n'
        b'[profile]\nkind = "sine"\ndepth_m = 0.5\namplitude_m = 0.1\nperiod_s = 20.0\n'
        b'[controller]\nkind = "affl"\n[gains]\nCTRL_LAMBDA = 0.8\n'
        b'[disturbance]\nwave_height_m = 0.02\nwave_period_s = 2.0\n',
        b'name = "steps"\n[profile]\nkind = "steps"\n',
    )
    return Target("plan-file", run, seeds, slow=True, known=_not_utf8)


def _not_utf8(data: bytes) -> str | None:
    """Known finding: load_plan lets UnicodeDecodeError out for a non-UTF-8 file."""
    try:
        data.decode("utf-8")
    except UnicodeDecodeError:
        return "plan-not-utf8"
    return None


def _fault_spec() -> Target:
    from ada_ground.link.faultspec import parse_faults

    def run(data: bytes) -> None:
        parse_faults(data.decode("latin-1"))

    return Target("fault-spec", run, (b"corrupt=0.01,drop=0.001,burst=0.001:20,dup=0.01,"
                                      b"delay_ms=20,jitter_ms=5,disconnect_after=5000,seed=3",))


BUILDERS: dict[str, Callable[[], Target]] = {
    "eeprom-v1": _eeprom_v1,
    "eeprom-v2": _eeprom_v2,
    "ram-log": _ramlog,
    "text-dump": _textdump,
    "meta-json": _meta_json,
    "sniff": _sniff,
    "mavlink-ground": _ground_session,
    "mavlink-log-download": _log_download,
    "mavlink-fields": _device_fields,
    "params-json": _params_file(".json", (b'{"CTRL_LAMBDA": 0.8}',
                                           b'{"params": {"CTRL_PHI": 0.5, "CTRL_KIND": 1}}')),
    "params-toml": _params_file(".toml", (b"CTRL_LAMBDA = 0.8\n",
                                           b"[params]\nCTRL_PHI = 0.5\nCTRL_KIND = 1\n")),
    "plan-file": _plan_file,
    "fault-spec": _fault_spec,
}


def load(name: str) -> Target | str:
    """The target, or why it is not available yet (its module has not landed)."""
    try:
        return BUILDERS[name]()
    except ImportError as exc:
        return f"{name}: decoder not available yet ({exc})"
