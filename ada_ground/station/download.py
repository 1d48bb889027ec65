"""download-logs: list, download (resumable), verify, write the log folder, then maybe erase.

Order of trust: nothing on the agent is erased until every log was downloaded, its
length and (where the format has one) CRC checked, the log folder written atomically
and read back equal from disk. A broken download leaves its 90-byte slots in
``DIR/.ada-download.partial.json`` (a hidden temporary name, never a final one);
``resume=True`` continues from it when the agent's log sizes still match.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from ada_ground.atomic import write_atomic
from ada_ground.errors import LogFolderExistsError
from ada_ground.link.logops import LogDownload, LogInfo, LogList, LogTransfer
from ada_ground.logfolder import read_log_folder, write_log_folder
from ada_ground.station.errors import DownloadError
from ada_ground.station.link import Link
from ada_ground.station.params import fetch_all, require
from firmware_protocol import builds
from firmware_protocol import logfolder as lf
from firmware_protocol.builds import personality_of_build
from firmware_protocol.dive import Action
from firmware_protocol.errors import ProtocolError
from firmware_protocol.images import decode_log
from firmware_protocol.params import controller_of

PARTIAL = ".ada-download.partial.json"
SAVE_EVERY_S = 0.5


@dataclass(frozen=True, slots=True)
class Progress:
    """Progress of one log: bytes held of ``size_bytes``, rate since this log started."""

    log_id: int
    received_bytes: int
    size_bytes: int
    bytes_per_s: float


@dataclass(frozen=True, slots=True)
class DownloadResult:
    """What a download produced."""

    out_dir: Path
    images: dict[int, bytes]
    stats: dict[str, Any]
    erased: bool


class PartialState:
    """Slots of an unfinished download, kept on disk under a hidden temporary name."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.uid: int | None = None  # AUTOPILOT_VERSION.uid of the agent
        self.logs: dict[int, LogTransfer] = {}

    @classmethod
    def load(cls, path: Path) -> PartialState:
        """State saved by an earlier run (an unreadable file counts as none)."""
        st = cls(path)
        try:
            raw = json.loads(path.read_text())
            st.uid = raw.get("uid")
            for key, entry in raw["logs"].items():
                t = LogTransfer(int(key), int(entry["size_bytes"]))
                t.slots = {int(i): bytes.fromhex(h) for i, h in entry["slots"].items()}
                st.logs[t.log_id] = t
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            st.logs, st.uid = {}, None
        return st

    def transfer_for(self, info: LogInfo) -> LogTransfer:
        """A transfer for ``info``, with the saved slots if the size still matches."""
        t = self.logs.get(info.log_id)
        if t is None or t.size_bytes != info.size_bytes:
            t = LogTransfer(info.log_id, info.size_bytes)
            self.logs[info.log_id] = t
        return t

    def save(self) -> None:
        """Write atomically (temporary file, fsync, rename)."""
        data = {"uid": self.uid, "logs": {str(k): {"size_bytes": t.size_bytes,
                                  "slots": {str(i): b.hex() for i, b in t.slots.items()}}
                         for k, t in self.logs.items()}}
        self.path.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(self.path, json.dumps(data).encode())

    def remove(self) -> None:
        """Forget the partial state (after success)."""
        self.path.unlink(missing_ok=True)


def _drive(link: Link, op: LogDownload, t: LogTransfer, state: PartialState,
           on_progress: Callable[[Progress], None] | None, timeout_s: float) -> None:
    start = time.monotonic()
    base = t.received_bytes()
    last_save = start
    op.start(start)
    deadline = start + timeout_s
    while not op.finished:
        for ev in link.pump():
            op.handle(ev)
        now = time.monotonic()
        op.tick(now)
        if on_progress is not None:
            got = t.received_bytes()
            on_progress(Progress(t.log_id, got, t.size_bytes,
                                 (got - base) / max(now - start, 1e-6)))
        if now - last_save > SAVE_EVERY_S:
            state.save()
            last_save = now
        if not op.finished and now > deadline:
            op.error = f"log {t.log_id}: not complete after {timeout_s:g} s"
    link.pump()  # LOG_REQUEST_END leaves
    if op.error is not None:
        raise DownloadError(link.name, op.error)


def check_destination(out_dir: str | os.PathLike[str]) -> Path:
    """``out_dir`` can become the log folder: absent, or a folder without a meta.json
    (DownloadError otherwise, before anything is transferred)."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise DownloadError(str(out), "is a file, not a folder: --out names the log folder "
                            "to create (choose another name)")
    if (out / lf.META).exists():
        raise DownloadError(str(out), "already holds a complete log folder; choose another "
                            "--out")
    return out


def partial_bytes(out_dir: str | os.PathLike[str]) -> int | None:
    """Bytes an interrupted download kept in ``out_dir`` (None: no partial state)."""
    path = Path(out_dir) / PARTIAL
    if not path.exists():
        return None
    return sum(t.received_bytes() for t in PartialState.load(path).logs.values())


def download_logs(link: Link, out_dir: str | os.PathLike[str], *, erase: bool = False,
                  resume: bool = False, on_progress: Callable[[Progress], None] | None = None,
                  timeout_per_log_s: float = 120.0) -> DownloadResult:
    """Download every log of a connected agent into the log folder ``out_dir``."""
    out = check_destination(out_dir)
    require(link, Action.LOG_READ)
    t0 = time.monotonic()
    params = fetch_all(link)
    listing = link.run(LogList(link.session), 10.0, error=DownloadError)
    assert isinstance(listing, LogList)
    infos = listing.result()
    if not infos:
        raise DownloadError(link.name, "the agent holds no logs")
    path = out / PARTIAL
    state = PartialState.load(path) if resume else PartialState(path)
    resumed = {i.log_id: state.transfer_for(i).received_bytes() for i in infos}
    images: dict[int, bytes] = {}
    ops_stats: dict[str, int] = {"frames": 0, "bad_frames": 0, "retries": 0}
    uid = link.session.identity.uid if link.session.identity is not None else None
    if state.uid is not None and state.uid != uid:  # another agent: start over
        state.logs = {}
        resumed = dict.fromkeys(resumed, 0)
    state.uid = uid
    try:
        for info in infos:
            t = state.transfer_for(info)
            # a resumed log must still be the same image: fetch its first and last slot
            # again and compare (EEPROM v1 has no CRC to catch a mix of two dives)
            probes = {i: t.slots.pop(i) for i in {0, t.n_slots - 1} if i in t.slots}
            for attempt in range(2):
                op = LogDownload(link.session, t)
                _drive(link, op, t, state, on_progress, timeout_per_log_s)
                ops_stats["frames"] += op.frames
                ops_stats["bad_frames"] += op.bad_frames
                ops_stats["retries"] += op.retries
                if attempt or all(t.slots.get(i) == b for i, b in probes.items()):
                    break
                resumed[info.log_id] = 0
                t.slots.clear()  # the agent holds a different log now
            images[info.log_id] = t.data()
    except BaseException:
        state.save()  # whatever arrived survives a broken link or Ctrl-C
        raise
    state.save()
    _same_listing(link, infos)
    elapsed = time.monotonic() - t0
    images_by_name, frames, formats = _verify(link, images, infos, params)
    st = link.session.stats
    total = sum(len(v) for v in images.values())
    stats = {"bytes": total, "seconds": round(elapsed, 3),
             "bytes_per_s": round(total / max(elapsed, 1e-6), 1),
             "resumed_bytes": sum(resumed.values()), "formats": formats, **ops_stats,
             "link": {"frames_received": st.frames_received, "crc_errors": st.crc_errors,
                      "seq_gaps": st.seq_gaps, "frames_lost": st.frames_lost,
                      "junk_bytes": st.junk_bytes, "bad_signatures": st.bad_signatures,
                      "unsigned_rejected": st.unsigned_rejected,
                      "retries": link.session.retries, "signed": link.session.signing}}
    meta = _meta(link, params, stats)
    try:
        write_log_folder(out, images_by_name, frames, meta)
    except LogFolderExistsError as exc:
        raise DownloadError(str(out), str(exc)) from None
    on_disk = read_log_folder(out).images  # verify what is on disk before any erase
    for name, data in images_by_name.items():
        if on_disk.get(name) != data:
            raise DownloadError(str(out), f"{name} on disk differs from the download")
    state.remove()
    erased = False
    if erase:
        erase_logs(link)
        erased = True
    return DownloadResult(out, images, stats, erased)


def _same_listing(link: Link, infos: list[LogInfo]) -> None:
    """List again: a log that changed size (or appeared, or went) during the download
    may have been spliced from two states, so it is refused (DownloadError)."""
    again = link.run(LogList(link.session), 10.0, error=DownloadError)
    assert isinstance(again, LogList)
    now = {i.log_id: i.size_bytes for i in again.result()}
    was = {i.log_id: i.size_bytes for i in infos}
    if now != was:
        changed = ", ".join(f"log {k}: {was.get(k, 'none')} -> {now.get(k, 'none')} bytes"
                            for k in sorted(set(now) | set(was)) if now.get(k) != was.get(k))
        raise DownloadError(link.name, f"the agent's logs changed during the download "
                            f"({changed}); download again")


def _verify(link: Link, images: dict[int, bytes], infos: list[LogInfo],
            params: dict[str, float]) -> tuple[dict[str, bytes], dict[str, pd.DataFrame],
                                              dict[str, str]]:
    names: dict[str, bytes] = {}
    frames: dict[str, pd.DataFrame] = {}
    formats: dict[str, str] = {}
    for info in infos:
        data = images[info.log_id]
        if len(data) != info.size_bytes:
            raise DownloadError(link.name, f"log {info.log_id}: {len(data)} bytes, "
                                f"LOG_ENTRY said {info.size_bytes}")
        name = lf.LOG_IDS.get(info.log_id)
        if name is None:
            raise DownloadError(link.name, f"log {info.log_id} is not a known log id")
        try:
            decoded = decode_log(info.log_id, data,
                                        v1_period_s=1.0 / params.get("LOG_RATE", 2.0))
        except ProtocolError as exc:
            raise DownloadError(link.name, f"log {info.log_id} does not verify: {exc}") from None
        names[name] = data
        formats[name] = decoded.fmt
        if decoded.records_2hz is not None:
            frames[lf.RECORDS_2HZ] = decoded.records_2hz
        if decoded.samples_40hz is not None:
            frames[lf.SAMPLES_40HZ] = decoded.samples_40hz
    return names, frames, formats


def _meta(link: Link, params: dict[str, float], stats: dict[str, Any]) -> dict[str, Any]:
    ident = link.session.identity
    personality = (ident and personality_of_build(ident.build)) or builds.PAPER
    return lf.build_meta(source="device", personality=personality,
                         controller=controller_of(params).label,
                         params=params, plan=None, seed=None,
                         firmware=ident.version_text if ident else "unknown",
                         download=stats)


def erase_logs(link: Link) -> None:
    """LOG_ERASE, confirmed by a listing that shows no logs."""
    require(link, Action.LOG_ERASE)
    for _ in range(3):
        link.session.log_erase()
        link.wait(0.2)
        listing = link.run(LogList(link.session), 10.0)
        assert isinstance(listing, LogList)
        if listing.num_logs == 0:
            return
    raise DownloadError(link.name, "LOG_ERASE sent 3 times but the agent still lists logs")
