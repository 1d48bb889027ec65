"""Load what the user passes to ``analyse report``: log folders, published-firmware images, dumps.

Accepted inputs (each error names the file):
- a log folder (read and verified by :func:`ada_ground.logfolder.read_log_folder`); a
  directory without ``meta.json`` is searched for log folders below it (``sim run --out``);
- a published-firmware EEPROM image (2048 bytes, eeprom_v1: 2 Hz z, ż, α, γ);
- its serial text dump (textdump: 40 Hz z, γ);
- our EEPROM v2 and RAM images (:func:`firmware_protocol.images.decode` tells them apart).
Files without a meta.json are taken as the published firmware's dive: parameters
``PUBLISHED_BUILD`` (its compiled constants, φ = 0, hold at 0.25 m below the start point)
and the ``ada-affl-2017`` arithmetic, unless a parameter file is given.

Trials are grouped by the controller their parameters really run
(:func:`firmware_protocol.params.controller_of`: the published build, CTRL_KIND = 1 with
φ = 0, runs plain FL), unless ``--label`` names the group.
"""

from __future__ import annotations

import json
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ada_ground.errors import LogFolderError
from ada_ground.logfolder import read_log_folder
from analysis.errors import InputError
from firmware_protocol import images
from firmware_protocol import logfolder as lf
from firmware_protocol import params as fp
from firmware_protocol.builds import PUBLISHED_BUILD, PUBLISHED_PERSONALITY
from firmware_protocol.errors import ImplausibleError, ProtocolError


@dataclass(frozen=True, eq=False)
class Trial:
    """One dive ready for analysis. Frames follow the architecture's column names."""

    name: str
    controller: str  # "AFFL", "FL" or a --label
    experiment: str  # "hold", "sine", "waves", ... (plan name, else the profile)
    source: str  # the input path
    kind: str  # "logfolder", "eeprom-v1", "eeprom-v2", "ram", "textdump"
    personality: str
    params: dict[str, float]
    records_2hz: pd.DataFrame | None = None
    samples_40hz: pd.DataFrame | None = None
    truth: pd.DataFrame | None = None
    notes: tuple[str, ...] = field(default=())

    def depth(self) -> tuple[np.ndarray, np.ndarray]:
        """(t_s, z_m): the 40 Hz samples where present, else the 2 Hz records."""
        f = self.samples_40hz if self.samples_40hz is not None else self.records_2hz
        assert f is not None
        return f["t_s"].to_numpy(dtype=float), f["z_m"].to_numpy(dtype=float)

    def gamma(self) -> tuple[np.ndarray, np.ndarray]:
        """(t_s, gamma_deg): the gear-wheel angle, 40 Hz where present."""
        f = self.samples_40hz if self.samples_40hz is not None else self.records_2hz
        assert f is not None
        return f["t_s"].to_numpy(dtype=float), f["gamma_deg"].to_numpy(dtype=float)


def controller_of(params: Mapping[str, float]) -> str:
    """``AFFL`` or ``FL``: the controller the parameters really run (one rule for every
    input, :func:`firmware_protocol.params.controller_of`)."""
    return fp.controller_of(params).name


def experiment_of(params: Mapping[str, float], plan: Any = None) -> str:
    """The plan's name where it has one, else the profile's (hold, sine, steps, isobar)."""
    if isinstance(plan, Mapping):
        for key in ("experiment", "name"):
            if isinstance(plan.get(key), str) and plan[key]:
                return Path(plan[key]).stem
    if isinstance(plan, str) and plan:
        return Path(plan).stem
    return fp.profile_of(params).label


def load_params_file(path: str | Path) -> dict[str, float]:
    """A parameter file: JSON or TOML, ``{NAME: value}`` or ``{"params": {NAME: value}}``."""
    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise InputError(p, f"cannot read parameter file: {exc.strerror}") from None
    try:
        data = tomllib.loads(raw.decode()) if p.suffix == ".toml" else json.loads(raw)
    except (UnicodeDecodeError, ValueError, tomllib.TOMLDecodeError) as exc:
        raise InputError(p, f"not a JSON/TOML parameter file: {exc}") from None
    if isinstance(data, dict) and isinstance(data.get("params"), dict):
        data = data["params"]
    if not isinstance(data, dict):
        raise InputError(p, "expected a table of NAME = value")
    try:
        return fp.validate({str(k): v for k, v in data.items()})
    except ProtocolError as exc:
        raise InputError(p, str(exc)) from None


def load_folder(path: Path, overrides: Mapping[str, float] | None = None,
                force: bool = False) -> Trial:
    """One log folder, every file meta.json lists checked against its SHA-256; frames
    from its parquet files or, without them, decoded from eeprom.bin / ram.bin."""
    try:
        folder = read_log_folder(path)
    except LogFolderError as exc:
        raise InputError(exc.path, exc.reason) from None
    meta = folder.meta
    rec, sam = folder.records_2hz, folder.samples_40hz
    for name, have in ((lf.EEPROM_BIN, rec), (lf.RAM_BIN, sam)):
        if name in folder.images and have is None:
            decoded = _decode(path / name, folder.images[name], force)
            rec = rec if rec is not None else decoded.records_2hz
            sam = sam if sam is not None else decoded.samples_40hz
    if rec is None and sam is None:
        raise InputError(path, f"log folder has no {lf.RECORDS_2HZ}, {lf.SAMPLES_40HZ} "
                         "or image")
    params = fp.complete({**meta["params"], **(overrides or {})})
    return Trial(path.name, controller_of(params), experiment_of(params, meta.get("plan")),
                 str(path), "logfolder", meta["personality"], params, rec, sam, folder.truth)


def _decode(path: Path, data: bytes, force: bool = False) -> images.Decoded:
    """:func:`firmware_protocol.images.decode` with errors naming the file; ``force``
    reads an EEPROM v1 image whose values the board cannot produce."""
    try:
        return images.decode(data, plausible=not force)
    except ImplausibleError as exc:
        raise InputError(path, f"{exc} (--force analyses it anyway)") from None
    except ProtocolError as exc:
        raise InputError(path, str(exc)) from None


def load_file(path: Path, overrides: Mapping[str, float] | None = None,
              force: bool = False) -> Trial:
    """A published-firmware EEPROM image, text dump or our v2/RAM image."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise InputError(path, f"cannot read: {exc.strerror}") from None
    decoded = _decode(path, data, force)
    rec, sam = decoded.records_2hz, decoded.samples_40hz
    notes: list[str] = [] if overrides else [
        f"{path.name}: published firmware constants assumed (no parameter file)"]
    if sam is not None:
        lost = int(sam[["z_m", "gamma_deg"]].isna().any(axis=1).sum())
        if lost:
            sam = sam.dropna(subset=["z_m", "gamma_deg"]).reset_index(drop=True)
            notes.append(f"{path.name}: {lost} samples unrecovered (dropped; the d_hat replay "
                         "interpolates inner gaps)")
    for frame in (rec, sam):
        if frame is not None and len(frame) < 8:
            raise InputError(path, f"only {len(frame)} samples decoded")
    params = fp.complete({**PUBLISHED_BUILD, **(overrides or {})})
    return Trial(path.stem, controller_of(params), experiment_of(params), str(path),
                 decoded.kind, PUBLISHED_PERSONALITY, params, rec, sam, None, tuple(notes))


def find_folders(path: Path) -> list[Path]:
    """Log folders at or below ``path`` (sorted)."""
    if (path / lf.META).is_file():
        return [path]
    return sorted(p.parent for p in path.rglob(lf.META))


def load_inputs(paths: Sequence[str | Path], labels: Sequence[str] = (),
                params_file: str | Path | None = None, force: bool = False) -> list[Trial]:
    """Every trial named by ``paths``; ``labels`` (one, or one per path) name the groups;
    ``force`` reads EEPROM v1 images that fail the plausibility check."""
    if not paths:
        raise InputError("INPUT", "no input given")
    if labels and len(labels) not in (1, len(paths)):
        raise InputError("--label", f"{len(labels)} labels for {len(paths)} inputs "
                         "(give one, or one per input)")
    overrides = load_params_file(params_file) if params_file else None
    trials: list[Trial] = []
    for i, raw in enumerate(paths):
        path = Path(raw)
        if path.is_dir():
            folders = find_folders(path)
            if not folders:
                raise InputError(path, "no log folder (meta.json) in this directory")
            found = [load_folder(f, overrides, force) for f in folders]
        elif path.is_file():
            found = [load_file(path, overrides, force)]
        else:
            raise InputError(path, "no such file or directory")
        if labels:
            label = labels[0] if len(labels) == 1 else labels[i]
            found = [_relabel(t, label) for t in found]
        trials.extend(found)
    return _unique_names(trials)


def _relabel(t: Trial, label: str) -> Trial:
    return replace(t, controller=label)


def _renamed(t: Trial, name: str) -> Trial:
    return replace(t, name=name)


def _unique_names(trials: list[Trial]) -> list[Trial]:
    """Names that repeat (``trial-000`` of two runs) get their parent folder's name in front,
    and a counter if that is not enough."""
    counts: dict[str, int] = {}
    for t in trials:
        counts[t.name] = counts.get(t.name, 0) + 1
    named = [_renamed(t, f"{Path(t.source).parent.name}-{t.name}") if counts[t.name] > 1 else t
             for t in trials]
    seen: dict[str, int] = {}
    out = []
    for t in named:
        n = seen.get(t.name, 0)
        seen[t.name] = n + 1
        out.append(_renamed(t, f"{t.name}-{n + 1}") if n else t)
    return out
