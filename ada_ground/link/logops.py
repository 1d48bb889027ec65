"""Log operations over a ground :class:`Session`: the listing and the resumable download.

Built on :class:`ada_ground.link.ops.Stream` (see that module for the retry rule). A log
is fetched in 90-byte *slots* (one LOG_DATA each); :class:`LogTransfer` holds the slots
received so far and survives a broken link (the station saves it for ``--resume``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ada_ground.link.errors import RemoteProtocolError
from ada_ground.link.events import Event, LogDataReceived, LogEntryReceived
from ada_ground.link.ops import Stream
from ada_ground.link.session import Session
from firmware_protocol import mavlink as profile

SLOT = profile.LOG_DATA_LEN
MAX_LOG_BYTES = 4 * 2**20  # the largest real image (RAM log) is about 1.1 MiB


@dataclass(frozen=True, slots=True)
class LogInfo:
    """One LOG_ENTRY."""

    log_id: int
    size_bytes: int
    time_utc: int


class LogList(Stream):
    """LOG_REQUEST_LIST until every LOG_ENTRY arrived (asked again after a silence)."""

    def __init__(self, session: Session, *, silence_s: float = 0.5,
                 max_retries: int = 10) -> None:
        super().__init__(session, silence_s=silence_s, max_retries=max_retries)
        self.entries: dict[int, LogInfo] = {}
        self.num_logs: int | None = None

    def start(self, now_s: float) -> None:
        super().start(now_s)
        self.session.request_log_list()

    def handle(self, event: Event) -> None:
        super().handle(event)
        if not isinstance(event, LogEntryReceived) or self.finished:
            return
        self.num_logs = event.num_logs
        new = False
        if event.num_logs > 0 and event.log_id > 0:
            if event.size_bytes > MAX_LOG_BYTES:
                self._fail(f"log {event.log_id} claims {event.size_bytes} bytes "
                           f"(at most {MAX_LOG_BYTES} allowed)")
                return
            new = event.log_id not in self.entries
            self.entries[event.log_id] = LogInfo(event.log_id, event.size_bytes,
                                                 event.time_utc)
        self.received(new)
        if len(self.entries) >= event.num_logs:
            self.done = True

    def ask_again(self) -> None:
        self.session.request_log_list()

    def gave_up(self) -> str:
        return f"log list: no complete answer after {self.retries} retries"

    def result(self) -> list[LogInfo]:
        """The logs by id."""
        return [self.entries[k] for k in sorted(self.entries)]


@dataclass
class LogTransfer:
    """What is known of one log being downloaded (resumable: slots are 90-byte pieces).
    A size above MAX_LOG_BYTES is a RemoteProtocolError: nothing is allocated for it."""

    log_id: int
    size_bytes: int
    slots: dict[int, bytes] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not 0 <= self.size_bytes <= MAX_LOG_BYTES:
            raise RemoteProtocolError(f"log {self.log_id} claims {self.size_bytes} bytes "
                                      f"(at most {MAX_LOG_BYTES} allowed)")

    @property
    def n_slots(self) -> int:
        """Number of 90-byte slots in the log."""
        return -(-self.size_bytes // SLOT)

    @property
    def complete(self) -> bool:
        """Every slot held."""
        return len(self.slots) >= self.n_slots

    def missing(self, limit: int | None = None) -> list[int]:
        """Slot numbers not received yet (the first ``limit`` of them)."""
        out: list[int] = []
        for i in range(self.n_slots):
            if i not in self.slots:
                out.append(i)
                if limit is not None and len(out) >= limit:
                    break
        return out

    def missing_runs(self, max_runs: int) -> list[tuple[int, int]]:
        """The first ``max_runs`` runs of consecutive missing slots as (first, count)."""
        runs: list[tuple[int, int]] = []
        start = None
        for i in range(self.n_slots + 1):
            held = i == self.n_slots or i in self.slots
            if not held and start is None:
                start = i
            elif held and start is not None:
                runs.append((start, i - start))
                start = None
                if len(runs) >= max_runs:
                    break
        return runs

    def received_bytes(self) -> int:
        """Bytes held so far."""
        return sum(len(b) for b in self.slots.values())

    def data(self) -> bytes:
        """The whole image (only once nothing is missing)."""
        return b"".join(self.slots[i] for i in range(self.n_slots))


class LogDownload(Stream):
    """LOG_REQUEST_DATA for a whole log; after ``silence_s`` without LOG_DATA, ask again
    for the missing slots: the first ``max_ranges`` runs, one request each, and when
    they hold fewer than ``max_ranges`` slots the same runs again up to ``max_ranges``
    requests (the last few slots of a bad link get several chances a round);
    LOG_REQUEST_END at the end."""

    def __init__(self, session: Session, transfer: LogTransfer, *, silence_s: float = 0.3,
                 max_retries: int = 20, max_ranges: int = 8) -> None:
        super().__init__(session, silence_s=silence_s, max_retries=max_retries)
        self.t = transfer
        self.max_ranges = max_ranges
        self.frames = 0
        self.bad_frames = 0

    def start(self, now_s: float) -> None:
        super().start(now_s)
        if self.t.complete:
            self._finish()
            return
        self.ask_again()

    def ask_again(self) -> None:
        runs = self.t.missing_runs(self.max_ranges)
        if runs and sum(c for _, c in runs) < self.max_ranges:
            runs = [runs[i % len(runs)] for i in range(self.max_ranges)]
        for first, count in runs:
            ofs = first * SLOT
            n = min(count * SLOT, self.t.size_bytes - ofs)
            self.session.request_log_data(self.t.log_id, ofs, n)

    def handle(self, event: Event) -> None:
        super().handle(event)
        if not isinstance(event, LogDataReceived) or event.log_id != self.t.log_id \
                or self.finished:
            return
        self.frames += 1
        slot, rem = divmod(event.ofs, SLOT)
        want = min(SLOT, self.t.size_bytes - event.ofs)
        if not event.data and 0 <= event.ofs < self.t.size_bytes and not rem:
            self.session.log_request_end()  # the agent says the log ends here
            self._fail(f"log {self.t.log_id} ends at byte {event.ofs}, before the "
                       f"{self.t.size_bytes} bytes LOG_ENTRY gave (did it change during "
                       "the download?)")
            return
        if rem or want <= 0 or len(event.data) != want:
            self.bad_frames += 1  # not on a slot boundary, past the end, or short
            self.received(False)
            return
        self.received(slot not in self.t.slots)
        self.t.slots[slot] = event.data
        if self.t.complete:
            self._finish()

    def _finish(self) -> None:
        self.session.log_request_end()
        self.done = True

    def gave_up(self) -> str:
        self.session.log_request_end()
        bad = (f"; {self.bad_frames} LOG_DATA had a wrong length or offset"
               if self.bad_frames else "")
        return (f"log {self.t.log_id}: {self.t.n_slots - len(self.t.slots)} of "
                f"{self.t.n_slots} slots missing after {self.stalls} re-requests "
                f"without a new slot{bad}")
