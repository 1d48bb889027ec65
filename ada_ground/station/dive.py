"""Dives over a Link: upload a plan's parameters all-or-nothing, start, abort, status.

MAVLink has no multi-parameter transaction, so upload is a write with rollback:
1. every value is checked against the table before anything is sent;
2. the whole table is read (the "before" snapshot);
3. only the values that differ are written, one by one, each confirmed by its echo;
4. the whole table is read back and compared (float32) with the plan;
5. if any step fails, every parameter touched so far is written back to its
   "before" value and read back. The error then says "restored"; if even that
   fails, it names the parameters that may hold plan values.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ada_ground.link.ops import CommandOp
from ada_ground.station.errors import AgentBusyError, DiveUploadError, LinkError
from ada_ground.station.link import Link
from ada_ground.station.params import fetch_all, require, set_one
from firmware_protocol.dive import Action, DiveState
from firmware_protocol.mavlink import Command, Identity, float32_equal
from firmware_protocol.params import INDEX, validate


@dataclass(frozen=True, slots=True)
class UploadResult:
    """What an upload changed: name -> (before, after)."""

    changed: dict[str, tuple[float, float]]
    unchanged: int


def upload(link: Link, values: Mapping[str, float]) -> UploadResult:
    """Write ``values`` so that all of them end up set, or none (see module docstring)."""
    checked = validate(values)  # ParamError naming the first bad one, nothing sent yet
    require(link, Action.PARAM_WRITE, "plan upload")
    before = fetch_all(link)
    todo = [n for n in sorted(checked, key=INDEX.__getitem__)
            if not float32_equal(before[n], checked[n])]
    touched: list[str] = []
    try:
        for name in todo:
            touched.append(name)
            set_one(link, name, checked[name])
        after = fetch_all(link)
        wrong = [n for n in checked if not float32_equal(after[n], checked[n])]
        if wrong:
            raise DiveUploadError(link.name, "read back differs for " + ", ".join(wrong))
    except LinkError as exc:
        raise _rolled_back(link, before, touched, exc) from None
    return UploadResult({n: (before[n], checked[n]) for n in todo}, len(checked) - len(todo))


def _rolled_back(link: Link, before: Mapping[str, float], touched: list[str],
                 cause: LinkError) -> DiveUploadError:
    reason = cause.reason
    if not touched:
        return DiveUploadError(link.name, f"upload failed, nothing was changed: {reason}")
    failed: list[str] = []
    try:  # write back only what really changed (a write that never arrived did not)
        now = fetch_all(link)
        touched = [n for n in touched if not float32_equal(now[n], before[n])]
    except LinkError:
        pass
    for name in touched:
        try:
            set_one(link, name, before[name])
        except LinkError:
            failed.append(name)
    if not touched:
        return DiveUploadError(link.name, f"upload failed, nothing was changed: {reason}")
    if not failed:
        try:
            now = fetch_all(link)
            failed = [n for n in touched if not float32_equal(now[n], before[n])]
        except LinkError:
            failed = list(touched)
    if failed:
        return DiveUploadError(link.name, f"upload failed ({reason}) and restoring failed: "
                               f"{', '.join(failed)} may hold plan values; check with "
                               "`ada-ground params diff`")
    return DiveUploadError(link.name, f"upload failed ({reason}); the {len(touched)} "
                           "parameter(s) already written were restored to their previous "
                           "values")


def _command(link: Link, command: int, *params: float) -> None:
    op = CommandOp(link.session, command, *params)
    try:
        link.run(op, 5.0)
    except LinkError:
        if op.result is not None:  # answered, but refused
            raise AgentBusyError(link.name, op.error or "refused") from None
        raise


def start(link: Link, *, wait_diving_s: float = 0.0) -> None:
    """Arm (disarming a surfaced agent first) and start the dive. With ``wait_diving_s``,
    wait (wall clock) until the heartbeat says the dive began (homing takes a few
    seconds; a sped-up agent may already have surfaced)."""
    state = link.session.state
    if state in (DiveState.DIVING, DiveState.SURFACING):
        raise AgentBusyError(link.name, f"already {state.name.lower()}")
    if state == DiveState.SURFACED:
        _command(link, Command.ARM_DISARM, 0)
        state = DiveState.IDLE
    if state != DiveState.ARMED:
        _command(link, Command.ARM_DISARM, 1)
    _command(link, Command.START_DIVE)
    end = time.monotonic() + wait_diving_s
    started = (DiveState.DIVING, DiveState.SURFACING, DiveState.SURFACED)
    while wait_diving_s and link.session.state not in started:
        if time.monotonic() > end:
            raise LinkError(link.name, f"dive did not start within {wait_diving_s:g} s")
        link.pump()


def abort(link: Link) -> None:
    """Surface now (MAV_CMD_NAV_RETURN_TO_LAUNCH)."""
    _command(link, Command.ABORT)


def wait_for_state(link: Link, state: DiveState, timeout_s: float) -> None:
    """Pump until the heartbeat reports ``state`` (wall-clock timeout)."""
    end = time.monotonic() + timeout_s
    while link.session.state != state:
        if time.monotonic() > end:
            cur = link.session.state.name if link.session.state is not None else "unknown"
            raise LinkError(link.name, f"agent still {cur.lower()} after {timeout_s:g} s "
                            f"(waiting for {state.name.lower()})")
        link.pump()


@dataclass(frozen=True, slots=True)
class Status:
    """A snapshot: dive state, identity, the latest telemetry values, link figures."""

    state: DiveState | None
    armed: bool
    identity: Identity | None
    telemetry: dict[str, float]
    stats: dict[str, Any]


def status(link: Link, listen_s: float = 0.6) -> Status:
    """Listen for ``listen_s`` and report what the agent says."""
    link.wait(listen_s)
    s = link.session
    st = s.stats
    return Status(s.state, s.armed, s.identity, dict(s.telemetry),
                  {"frames_received": st.frames_received, "crc_errors": st.crc_errors,
                   "seq_gaps": st.seq_gaps})
