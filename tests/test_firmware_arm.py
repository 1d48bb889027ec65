"""ADA's firmware on the real board's CPU: the Teensy 3.1 build fits its memories, and
the Teensy's own storage code (parameter and signing store in program flash) survives
a power cut at any moment."""

from __future__ import annotations

import re
import subprocess

from ada_ground.sitl.armbuild import fw, generated_dir
from ada_ground.sitl.fuzzbuild import build_host
from tests._arm import require_tools


def test_flash_store_keeps_the_last_complete_record_through_a_power_cut_at_every_operation():
    """A simulated NOR flash loses power after each of the ~2000 erase/program operations
    of 40 saves (the cut word or sector left half done); after each cut the store loads
    the last completed save or the cut one, never garbage, and keeps working; under ASan
    and UBSan. 1000 saves of 64 bytes cost fewer than 50 sector erases (wear)."""
    require_tools("clang++")
    exe = build_host(
        "flash_store_check",
        (fw("tools") / "flash_store_check.cpp", fw("teensy") / "flash_store.cpp"),
        (fw("teensy"), generated_dir() / "mavlink"),
    )
    proc = subprocess.run([str(exe)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    passed, failed = map(int, re.search(r"(\d+) passed, (\d+) failed", proc.stdout).groups())
    assert failed == 0 and passed > 1000
    erases = int(re.search(r"erases for 1000 saves of 64 bytes: (\d+)", proc.stdout).group(1))
    assert 0 < erases < 50


def test_the_teensy_build_fits_the_teensy_31s_flash_and_ram():
    """Core + Teensy HAL + sketch for the Cortex-M4 (soft float, Teensyduino's flags),
    linked with newlib and libgcc: flash and static RAM (both RAM logs, the MAVLink
    buffers, everything static) plus the Teensyduino estimate, the parameter store and
    an 8 KB stack reserve stay within 256 KB / 64 KB. Prints the figures."""
    require_tools("arm-none-eabi-gcc")
    from ada_ground.sitl.teensy import budget

    b = budget()
    print("\nFIGURE teensy31 " + "\nFIGURE teensy31 ".join(b.lines()))
    assert b.ours_flash_bytes > 10_000  # the core is in it, not collected away
    assert b.ours_ram_bytes > 15_000  # the RAM log alone is 15 KB
    assert b.fits, b.lines()


def test_the_sketch_folder_holds_everything_teensyduino_needs(tmp_path):
    """The exported sketch folder is flat and complete: the .ino, setup() and loop(),
    the HAL, the core, hal.h and the generated headers; no stand-in header; and every
    quoted #include of its sources resolves inside the folder."""
    from ada_ground.sitl.teensy import export_sketch

    sketch = export_sketch(tmp_path)
    names = {p.name for p in sketch.iterdir()}
    assert {"ada_teensy.ino", "teensy_hal.cpp", "firmware.h", "hal.h", "ada_facts.h",
            "crc32_table.h", "mavlink_types.h"} <= names
    assert "Arduino.h" not in names
    ours = {p.name for d in (fw("teensy"), fw("core"), fw("hal")) for p in d.glob("*.[ch]*")}
    for src in (sketch / n for n in ours):
        for inc in re.findall(r'#include "([^"]+)"', src.read_text()):
            assert (sketch / inc).is_file(), f"{src.name}: {inc}"


def test_the_core_compiles_to_the_same_code_with_teensyduinos_single_precision_constants(
        tmp_path):
    """Teensyduino builds with -fsingle-precision-constant: every floating literal without
    a suffix is a float. The core (and the generated facts header) are written so the
    flag changes nothing: each core file compiles to the same assembly with and without
    it (host compiler, the SITL's flags), so the board computes what the SITL proves."""
    from ada_ground.sitl.build import FLAGS, _compiler

    cxx = _compiler()
    gen = generated_dir()
    flags = [f for f in FLAGS if f not in ("-shared", "-fPIC")]
    inc = ["-I", str(gen), "-I", str(gen / "mavlink"), "-I", str(fw("core")), "-I", str(fw("hal"))]
    files = sorted(fw("core").glob("*.cpp"))
    assert len(files) >= 8
    for src in files:
        asm = []
        for extra in ([], ["-fsingle-precision-constant"]):
            out = tmp_path / f"{src.stem}{len(extra)}.s"
            subprocess.run([cxx, *flags, "-w", *extra, *inc, "-S", str(src), "-o", str(out)],
                           check=True, capture_output=True)
            asm.append(out.read_text())
        assert asm[0] == asm[1], f"{src.name} computes otherwise under -fsingle-precision-constant"
