"""Build the SITL shared library on first use, cached by a hash of its inputs.

The cache folder (``$ADA_SITL_CACHE``, else ``$XDG_CACHE_HOME/ada-ground/sitl``) holds one
sub-folder per key: the SHA-256 of every firmware source, the compiler and its version,
the flags, and the generated headers' inputs (ada_ground.sitl.generate). A changed source
is a new key, so a rebuild; the library is linked under a temporary name and renamed into
place, so two processes building at once never load a half-written file.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from functools import lru_cache
from pathlib import Path

from ada_ground.errors import AdaGroundError
from ada_ground.sitl.errors import BuildError

CXX_ENV = "ADA_CXX"  # the compiler to use (default: c++, then g++)
CACHE_ENV = "ADA_SITL_CACHE"
LIB_NAME = "libada_sitl.so"
FLAGS = ("-std=c++17", "-O2", "-fno-exceptions", "-fno-rtti", "-ffp-contract=off",
         "-fno-fast-math", "-Wall", "-Wextra", "-Wno-address-of-packed-member", "-fPIC",
         "-shared")
LIBS = ("-lz",)
SOURCE_GLOBS = ("core/*.h", "core/*.cpp", "hal/*.h", "sitl/*.h", "sitl/*.cpp")


def firmware_source_dir() -> Path:
    """The ``firmware/`` folder, in a source tree or shipped in the installed package
    (ada_ground.shipped knows where); a BuildError when it is not there."""
    from ada_ground.shipped import data_dir

    try:
        root = data_dir("firmware")
    except AdaGroundError as exc:
        raise BuildError(f"cannot build the SITL firmware: {exc}") from None
    if not (root / "core" / "firmware.h").is_file():
        raise BuildError(f"cannot build the SITL firmware: {root} holds no core/firmware.h")
    return root


def _compiler() -> str:
    name = os.environ.get(CXX_ENV)
    for cand in ([name] if name else ["c++", "g++"]):
        path = shutil.which(cand)
        if path:
            return path
    raise BuildError(f"no C++ compiler found ({name or 'c++ or g++'}): install g++ "
                     f"(apt-get install g++) or set {CXX_ENV} to build the SITL firmware")


def cache_dir() -> Path:
    """Where built libraries are kept."""
    env = os.environ.get(CACHE_ENV)
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "ada-ground" / "sitl"


def sources(root: Path | None = None) -> list[Path]:
    """Every firmware file the library is built from, in a stable order."""
    root = root or firmware_source_dir()
    return sorted(p for g in SOURCE_GLOBS for p in root.glob(g))


def _version(cxx: str) -> str:
    done = subprocess.run([cxx, "--version"], capture_output=True, text=True, check=False)
    return done.stdout.splitlines()[0] if done.stdout else cxx


def build_key(cxx: str) -> str:
    """SHA-256 over the sources, the compiler, the flags and the generated headers' inputs."""
    from ada_ground.sitl.generate import inputs_digest

    root = firmware_source_dir()
    h = hashlib.sha256()
    for p in sources(root):
        h.update(str(p.relative_to(root)).encode() + b"\0" + p.read_bytes() + b"\0")
    h.update(_version(cxx).encode())
    h.update(" ".join(FLAGS + LIBS).encode())
    h.update(inputs_digest().encode())
    return h.hexdigest()[:20]


@lru_cache(maxsize=1)
def library_path() -> Path:
    """The built library for the current sources (built now if it is not in the cache)."""
    from ada_ground.sitl.generate import generate

    cxx = _compiler()
    key = build_key(cxx)
    out = cache_dir() / key
    lib = out / LIB_NAME
    if lib.is_file():
        return lib
    out.mkdir(parents=True, exist_ok=True)
    root = firmware_source_dir()
    with tempfile.TemporaryDirectory(dir=out, prefix="build-") as tmp:
        gen = Path(tmp) / "gen"
        generate(gen)
        tmp_lib = Path(tmp) / LIB_NAME
        cpp = [str(p) for p in sources(root) if p.suffix == ".cpp"]
        cmd = [cxx, *FLAGS, f"-I{gen}", f"-I{gen / 'mavlink'}", f"-I{root / 'core'}", *cpp,
               *LIBS, "-o", str(tmp_lib)]
        done = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if done.returncode != 0:
            errors = [ln for ln in done.stderr.splitlines() if "error" in ln][:1]
            raise BuildError("building the SITL firmware failed: "
                             + (errors[0] if errors else done.stderr.strip()[-300:]))
        os.replace(tmp_lib, lib)
    return lib
