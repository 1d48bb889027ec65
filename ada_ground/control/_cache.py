"""Keep numba's on-disk cache honest across edits of the kernel modules.

numba's ``cache=True`` checks only the source file of the function it compiled, not the
files of the functions that function calls (and inlines). After an edit of, say,
``sim/plant.py`` the cached ``sim/firmware.tick`` would still run the old plant. This
module hashes every kernel source of ``ada_ground.control`` and ``ada_ground.sim`` and
drops both packages' cache files (``*.nbi``, ``*.nbc``) when the hash changes.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

_ROOT = Path(__file__).resolve().parent.parent
_PACKAGES = ("control", "sim")
_STAMP = "kernels.sha256"


def _digest() -> str:
    h = hashlib.sha256()
    for pkg in _PACKAGES:
        for f in sorted((_ROOT / pkg).glob("*.py")):
            h.update(f.name.encode())
            h.update(f.read_bytes())
    return h.hexdigest()


def purge_stale_cache() -> None:
    """Delete cached kernels if any kernel source changed since they were compiled."""
    try:
        digest = _digest()
        stamp = _ROOT / "control" / "__pycache__" / _STAMP
        if stamp.exists() and stamp.read_text().strip() == digest:
            return
        for pkg in _PACKAGES:
            cache = _ROOT / pkg / "__pycache__"
            for pattern in ("*.nbi", "*.nbc"):
                for f in cache.glob(pattern):
                    f.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(digest + "\n")
    except OSError:  # a read-only install: numba then compiles in memory / its own dir
        pass
