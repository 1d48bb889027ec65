"""Load what the user passes to ``analyse report``: log folders, published-firmware images, dumps.

Accepted inputs (each error names the file):
- a log folder (``meta.json`` + frames, firmware_protocol.logfolder); a directory without
  ``meta.json`` is searched for log folders below it (a ``sim run --out DIR``);
- a published-firmware EEPROM image (2048 bytes, eeprom_v1: 2 Hz z, ż, α, γ);
- its serial text dump (textdump: 40 Hz z, γ);
- our EEPROM v2 and RAM images (``sniff`` tells them apart).
Files without a meta.json are taken as the published firmware's dive: parameters
``PUBLISHED`` (its compiled constants, φ = 0, hold at 0.25 m below the start point) and
the ``ada-affl-2017`` arithmetic, unless a parameter file is given.

Trials are grouped by controller: meta.json's ``controller``, else from the parameters
(AFFL when CTRL_KIND = 1 and CTRL_PHI > 0, else FL — the published build runs plain FL),
unless ``--label`` names the group.
"""

from __future__ import annotations

import json
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from analysis.errors import InputError
from firmware_protocol import logfolder as lf
from firmware_protocol import params as fp
from firmware_protocol.errors import ProtocolError

# The published sketch's compiled constants (shared/firmware-facts.md) as parameters.
PUBLISHED: dict[str, float] = {
    "CTRL_KIND": 1.0, "CTRL_LAMBDA": 0.8, "CTRL_PHI": 0.0, "CTRL_FUZZ_W": 0.5,
    "CTRL_FUZZ_N": 7.0, "CTRL_ALPHA": 0.03, "MODEL_MASS": 0.37577, "MODEL_RHO": 1000.0,
    "OBS_RHO": 10.0, "OBS_TAU": 0.2, "ACT_STEP_RATE": 2500.0, "PROF_KIND": 0.0,
    "PROF_DEPTH": 0.25, "DIVE_DURATION": 64.0, "LOG_RATE": 2.0, "DIVE_START": 1.0,
}
PUBLISHED_PERSONALITY = "ada-affl-2017"
EXPERIMENT_OF_PROFILE = {fp.Profile.HOLD: "hold", fp.Profile.SINE: "sine",
                         fp.Profile.STEPS: "steps", fp.Profile.ISOBAR: "isobar"}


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
    """AFFL when the adaptive part runs (CTRL_KIND = 1 and CTRL_PHI > 0), else FL."""
    kind = int(params.get("CTRL_KIND", fp.Controller.AFFL))
    return "AFFL" if kind == fp.Controller.AFFL and params.get("CTRL_PHI", 0.0) > 0 else "FL"


def experiment_of(params: Mapping[str, float], plan: Any = None) -> str:
    """The plan's name where it has one, else the profile's (hold, sine, steps, isobar)."""
    if isinstance(plan, Mapping):
        for key in ("experiment", "name"):
            if isinstance(plan.get(key), str) and plan[key]:
                return Path(plan[key]).stem
    if isinstance(plan, str) and plan:
        return Path(plan).stem
    return EXPERIMENT_OF_PROFILE.get(int(params.get("PROF_KIND", 0)), "hold")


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


def load_folder(path: Path, overrides: Mapping[str, float] | None = None) -> Trial:
    """One log folder: meta.json, every file it lists checked against its SHA-256, the
    frames from parquet (or, without them, decoded from eeprom.bin / ram.bin)."""
    meta_path = path / lf.META
    try:
        meta_bytes = meta_path.read_bytes()
        blobs = {name: (path / name).read_bytes() for name in lf.DATA_FILES
                 if (path / name).is_file()}
    except OSError as exc:
        raise InputError(exc.filename or path, f"cannot read: {exc.strerror}") from None
    try:
        meta, frames, images = lf.decode_folder(meta_bytes, blobs)
    except ProtocolError as exc:
        raise InputError(path, str(exc)) from None
    rec, sam = frames.get(lf.RECORDS_2HZ), frames.get(lf.SAMPLES_40HZ)
    for name in (lf.EEPROM_BIN, lf.RAM_BIN):
        if name in images and ((name == lf.EEPROM_BIN and rec is None)
                               or (name == lf.RAM_BIN and sam is None)):
            _, r, s_ = _decode_image(path / name, images[name])
            rec, sam = rec if rec is not None else r, sam if sam is not None else s_
    if rec is None and sam is None:
        raise InputError(path, f"log folder has no {lf.RECORDS_2HZ}, {lf.SAMPLES_40HZ} "
                         "or image")
    params = fp.complete({**meta["params"], **(overrides or {})})
    return Trial(path.name, str(meta["controller"]).upper(),
                 experiment_of(params, meta.get("plan")), str(path), "logfolder",
                 meta["personality"], params, rec, sam, frames.get(lf.TRUTH))


def _decode_image(path: Path, data: bytes) -> tuple[str, pd.DataFrame | None,
                                                     pd.DataFrame | None]:
    """(kind, records_2hz, samples_40hz) of one file, via firmware_protocol's decoders."""
    try:
        fmt = lf.sniff(data)
        if fmt == "v1":
            from firmware_protocol import eeprom_v1
            return "eeprom-v1", eeprom_v1.to_frame(eeprom_v1.decode(data)), None
        if fmt == "v2":
            from firmware_protocol import eeprom_v2
            return "eeprom-v2", eeprom_v2.to_frame(eeprom_v2.decode(data)), None
        if fmt == "ram":
            from firmware_protocol import ramlog
            return "ram", None, ramlog.to_frame(ramlog.decode(data))
        from firmware_protocol import textdump
        return "textdump", None, textdump.to_frame(textdump.decode(data))
    except ProtocolError as exc:
        raise InputError(path, str(exc)) from None
    except ImportError as exc:
        raise InputError(path, f"no decoder for this format in this version ({exc.name})"
                         ) from None


def load_file(path: Path, overrides: Mapping[str, float] | None = None) -> Trial:
    """A published-firmware EEPROM image, text dump or our v2/RAM image."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise InputError(path, f"cannot read: {exc.strerror}") from None
    kind, rec, sam = _decode_image(path, data)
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
    params = fp.complete({**PUBLISHED, **(overrides or {})})
    return Trial(path.stem, controller_of(params), experiment_of(params), str(path), kind,
                 PUBLISHED_PERSONALITY, params, rec, sam, None, tuple(notes))


def find_folders(path: Path) -> list[Path]:
    """Log folders at or below ``path`` (sorted)."""
    if (path / lf.META).is_file():
        return [path]
    return sorted(p.parent for p in path.rglob(lf.META))


def load_inputs(paths: Sequence[str | Path], labels: Sequence[str] = (),
                params_file: str | Path | None = None) -> list[Trial]:
    """Every trial named by ``paths``; ``labels`` (one, or one per path) name the groups."""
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
            found = [load_folder(f, overrides) for f in folders]
        elif path.is_file():
            found = [load_file(path, overrides)]
        else:
            raise InputError(path, "no such file or directory")
        if labels:
            label = labels[0] if len(labels) == 1 else labels[i]
            found = [_relabel(t, label) for t in found]
        trials.extend(found)
    return _unique_names(trials)


def _relabel(t: Trial, label: str) -> Trial:
    return Trial(t.name, label, t.experiment, t.source, t.kind, t.personality, t.params,
                 t.records_2hz, t.samples_40hz, t.truth, t.notes)


def _renamed(t: Trial, name: str) -> Trial:
    return Trial(name, t.controller, t.experiment, t.source, t.kind, t.personality, t.params,
                 t.records_2hz, t.samples_40hz, t.truth, t.notes)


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
