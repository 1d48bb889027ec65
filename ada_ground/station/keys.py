"""MAVLink 2 signing keys: the key file, the signing clock, installing a key on the agent.

A key file holds the 32 key bytes and nothing else, mode 0600 (a file that others may
read is refused, as ssh refuses such a private key). The key is never printed, logged
or put in an error message; errors name the file only. SPEC.md "Signing" is the
contract; pymavlink signs and checks (see :mod:`ada_ground.link.codec`).
"""

from __future__ import annotations

import contextlib
import os
import secrets
import stat
from pathlib import Path

from ada_ground.errors import UsageError
from ada_ground.link.ops import ParamRead, ParamWrite
from ada_ground.station.errors import AgentBusyError, LinkError
from ada_ground.station.link import Link, signing_timestamp_now
from firmware_protocol.dive import DiveState

KEY_BYTES = 32
NO_KEY = "none"
VERIFY_PARAM = "CTRL_LAMBDA"


class KeyFileError(UsageError):
    """A key file that cannot be created or used; names the file, never the key."""

    def __init__(self, path: str | os.PathLike[str], reason: str) -> None:
        self.path = str(path)
        super().__init__(f"key file {path}: {reason}")


class KeyInstallError(LinkError):
    """SETUP_SIGNING was sent but the agent does not answer signed requests with the key."""


def default_key_path() -> Path:
    """``$XDG_CONFIG_HOME/ada-ground/signing.key`` (default ``~/.config/...``)."""
    base = os.environ.get("XDG_CONFIG_HOME") or os.path.expanduser("~/.config")
    return Path(base) / "ada-ground" / "signing.key"


def generate_key_file(path: str | os.PathLike[str] | None = None) -> Path:
    """Write a new random key to ``path`` (default :func:`default_key_path`). The file
    is created 0600 before any byte is written, filled and fsynced under a temporary
    name, then linked to ``path``, which is never overwritten (KeyFileError if it exists)."""
    target = Path(path) if path is not None else default_key_path()
    if target.exists() or target.is_symlink():
        raise KeyFileError(target, "already exists; not overwritten (remove it first)")
    try:
        target.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
    except OSError as exc:
        raise KeyFileError(target, f"cannot create its folder: {exc.strerror or exc}") from None
    tmp = target.with_name(f".{target.name}.tmp-{os.getpid()}")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        try:
            os.fchmod(fd, 0o600)  # whatever the umask
            os.write(fd, secrets.token_bytes(KEY_BYTES))
            os.fsync(fd)
        finally:
            os.close(fd)
        os.link(tmp, target)  # atomic, and fails if the target appeared meanwhile
    except FileExistsError:
        raise KeyFileError(target, "already exists; not overwritten (remove it first)") \
            from None
    except OSError as exc:
        raise KeyFileError(target, f"cannot write: {exc.strerror or exc}") from None
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()
    return target


def load_key(path: str | os.PathLike[str]) -> bytes:
    """The 32 key bytes of ``path``; KeyFileError if missing, readable by others, or not
    exactly 32 bytes."""
    p = Path(path)
    try:
        fd = os.open(p, os.O_RDONLY)
    except OSError as exc:
        raise KeyFileError(p, f"cannot read: {exc.strerror or exc}") from None
    with os.fdopen(fd, "rb") as f:
        mode = stat.S_IMODE(os.fstat(f.fileno()).st_mode)
        if mode & 0o077:
            raise KeyFileError(p, f"permissions {mode:04o} are too open; "
                               f"`chmod 600 {p}`")
        data = f.read(KEY_BYTES + 1)
    if len(data) != KEY_BYTES:
        raise KeyFileError(p, f"holds {len(data) if len(data) <= KEY_BYTES else 'more than 32'}"
                           f" bytes, not a {KEY_BYTES}-byte key")
    return data


def resolve_key(option: str | None) -> bytes | None:
    """The key for a port command: ``--key FILE`` / ``ADA_KEY``; ``none``: do not sign;
    not given: the default key file if it exists."""
    if option is not None and option.strip().lower() in (NO_KEY, ""):
        return None
    if option is not None:
        return load_key(option)
    default = default_key_path()
    return load_key(default) if default.exists() else None


def install_key(link: Link, key: bytes, *, current_key: bytes | None = None,
                attempts: int = 3, timeout_s: float = 1.0) -> float:
    """SETUP_SIGNING ``key`` on a connected agent, then check it took: a signed read and
    a signed write of the same value (VERIFY_PARAM), both answered with signed frames.
    An agent that has a key already takes a new one only signed with ``current_key``.
    From then on ``link`` signs with ``key``. Returns the value read back."""
    if len(key) != KEY_BYTES:
        raise ValueError("a MAVLink 2 signing key is 32 bytes")
    if link.session.state in (DiveState.ARMED, DiveState.DIVING, DiveState.SURFACING):
        raise AgentBusyError(link.name, "key install refused: the agent is "
                             f"{link.session.state.name.lower()}")
    session = link.session

    def sign_with(k: bytes) -> None:  # the ground's signing clock never goes back
        session.setup_signing(k, max(signing_timestamp_now(), session.codec.signing_timestamp))

    for _ in range(attempts):
        # without a current key the request is signed with the new one: an agent without
        # a key ignores the signature, one that took this key on an earlier try accepts it
        sign_with(current_key if current_key is not None else key)
        session.setup_agent_signing(key, session.codec.signing_timestamp)
        if current_key is not None:
            link.pump()  # the request leaves signed with the current key
            sign_with(key)
        link.wait(0.2)
        try:
            read = link.run(ParamRead(session, VERIFY_PARAM, timeout_s=timeout_s,
                                      attempts=1), timeout_s + 1.0)
        except LinkError:
            continue
        assert isinstance(read, ParamRead) and read.value is not None
        link.run(ParamWrite(session, VERIFY_PARAM, read.value, timeout_s=timeout_s),
                 timeout_s * 3 + 2.0, error=KeyInstallError)
        return read.value
    raise KeyInstallError(link.name, f"SETUP_SIGNING sent {attempts} times but the agent "
                          "does not answer requests signed with the new key (does it "
                          "already have another key? give it with --current-key FILE)")
