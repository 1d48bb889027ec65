"""Parameters over a Link: list, get, set with echo check, and MAVProxy/QGC parameter files.

Files: what MAVProxy's ``param save`` writes (``NAME VALUE`` per line, ``#`` comments,
commas allowed as separators) is what we write and read; QGroundControl's
tab-separated ``SYS COMP NAME VALUE TYPE`` lines are read too. Values are written with
the fewest digits that read back as the same float32.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from ada_ground.link.ops import ParamFetch, ParamRead, ParamWrite
from ada_ground.station.errors import AgentBusyError, ParamFileError, ParamSetError
from ada_ground.station.link import Link
from firmware_protocol.dive import Action, allowed, refusal
from firmware_protocol.errors import ParamError
from firmware_protocol.mavlink import float32_equal, shortest
from firmware_protocol.params import INDEX, PARAMS, spec

LIST_TIMEOUT_S = 15.0


def nice(value: float) -> float:
    """A float32 value as the shortest decimal that reads back the same (0.8, not
    0.800000011920929): what we show, compare and store."""
    return float(shortest(value))


def fetch_all(link: Link, timeout_s: float = LIST_TIMEOUT_S) -> dict[str, float]:
    """Every parameter, in table order (missing indices are re-requested)."""
    op = link.run(ParamFetch(link.session), timeout_s)
    assert isinstance(op, ParamFetch)
    return {k: nice(v) for k, v in op.result().items()}


def get(link: Link, name: str) -> float:
    """One parameter (ParamError if the table does not know it)."""
    op = link.run(ParamRead(link.session, name), 5.0)
    assert isinstance(op, ParamRead) and op.value is not None
    return nice(op.value)


def require(link: Link, action: Action, what: str | None = None) -> None:
    """AgentBusyError if the last HEARTBEAT's dive state does not allow ``action``
    (firmware_protocol.dive's table): refused here before anything is sent."""
    state = link.session.state
    if state is not None and not allowed(action, state):
        reason = refusal(action, state)
        raise AgentBusyError(link.name, f"{what}: {reason}" if what else reason)


def set_one(link: Link, name: str, value: float, *, timeout_s: float = 1.0,
            attempts: int = 3) -> float:
    """Set, confirm by the echo (float32 compare, 3 sends of ~1 s), then read back: done
    only when the value read back equals ``value``, else ParamSetError. Returns the
    value. ParamError before anything is sent if the table refuses ``value``."""
    require(link, Action.PARAM_WRITE, f"setting {name}")
    op = ParamWrite(link.session, name, value, timeout_s=timeout_s, attempts=attempts)
    link.run(op, timeout_s * attempts + 2.0, error=ParamSetError)
    read = ParamRead(link.session, name, timeout_s=timeout_s, attempts=attempts)
    link.run(read, timeout_s * attempts + 2.0, error=ParamSetError)
    assert isinstance(read, ParamRead) and read.value is not None
    if not float32_equal(read.value, op.value):
        raise ParamSetError(link.name, f"parameter {name}: the agent echoed "
                            f"{shortest(op.value)} but reads back {shortest(read.value)}")
    return nice(op.value)


def set_many(link: Link, values: Mapping[str, float]) -> dict[str, float]:
    """Set each value in table order (checked against the table first, all of them)."""
    checked = {name: spec(name).check(v) for name, v in values.items()}
    return {name: set_one(link, name, checked[name])
            for name in sorted(checked, key=INDEX.__getitem__)}


# --- files ----------------------------------------------------------------------------
def read_file(path: str | Path) -> dict[str, float]:
    """Read a MAVProxy or QGroundControl parameter file; every value checked."""
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise ParamFileError(str(p), 0, f"cannot read: {exc.strerror or exc}") from None
    out: dict[str, float] = {}
    for lineno, raw in enumerate(text.splitlines(), 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        fields = line.split("\t") if "\t" in line else line.replace(",", " ").split()
        fields = [f.strip() for f in fields if f.strip()]
        if len(fields) == 5:  # QGroundControl: sys comp name value type
            fields = fields[2:4]
        if len(fields) != 2:
            raise ParamFileError(str(p), lineno, f"expected 'NAME VALUE', got {raw.strip()!r}")
        name, text_value = fields
        try:
            value = float(int(text_value, 16)) if text_value.lower().startswith("0x") \
                else float(text_value)
            out[name] = spec(name).check(value)
        except ValueError:
            raise ParamFileError(str(p), lineno, f"{text_value!r} is not a number") from None
        except ParamError as exc:
            raise ParamFileError(str(p), lineno, str(exc)) from None
    return out


def format_file(values: Mapping[str, float]) -> str:
    """MAVProxy's ``param save`` layout: name padded to 16, value (shortest float32)."""
    names = sorted(values, key=lambda n: INDEX.get(n, len(PARAMS)))
    return "".join(f"{n:<16.16s} {shortest(values[n])}\n" for n in names)


def write_file(path: str | Path, values: Mapping[str, float]) -> None:
    """Write ``values`` as a MAVProxy parameter file."""
    p = Path(path)
    try:
        p.write_text(format_file(values))
    except OSError as exc:
        raise ParamFileError(str(p), 0, f"cannot write: {exc.strerror or exc}") from None


@dataclass(frozen=True, slots=True)
class Difference:
    """One parameter that differs between the agent and a file."""

    name: str
    agent: float | None
    file: float | None


def diff(agent: Mapping[str, float], file: Mapping[str, float]) -> list[Difference]:
    """Parameters that differ (float32 compare), in table order."""
    out: list[Difference] = []
    for p in PARAMS:
        a, f = agent.get(p.name), file.get(p.name)
        if f is None:
            continue
        if a is None or not float32_equal(a, f):
            out.append(Difference(p.name, a, f))
    return out
