"""ARM builds of ADA's firmware: the emulated Cortex-M4 (QEMU mps2-an386) and the Teensy 3.1.

Each build compiles a list of sources with Debian's ``arm-none-eabi-g++`` for the
Teensy's CPU (Cortex-M4, Thumb-2, soft float: the MK20DX256 has no FPU) and links one
ELF. Builds are cached by a hash of every source, header and flag, so a changed file
rebuilds and an unchanged tree costs nothing. A missing compiler is one line
(:class:`ToolchainMissingError`).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ada_ground.sitl.build import firmware_source_dir
from ada_ground.sitl.errors import BuildError

#: The C driver compiles the C++ sources (by their suffix) and links without libstdc++:
#: the firmware uses none of it, and Debian's libstdc++-arm-none-eabi-newlib (300 MB to
#: download) is only recommended by libnewlib-arm-none-eabi, so CI does not install it.
ARM_CC = "arm-none-eabi-gcc"
ARM_APT_PACKAGES = ("gcc-arm-none-eabi", "libnewlib-arm-none-eabi")

#: The Teensy 3.1's memories (MK20DX256VLH7): program flash and SRAM.
TEENSY31_FLASH_BYTES = 256 * 1024
TEENSY31_RAM_BYTES = 64 * 1024

#: Code generation of Teensyduino for the Teensy 3.1 (boards.txt ``teensy31.build.flags``:
#: ``-mthumb -mcpu=cortex-m4 -fsingle-precision-constant``, no exceptions, no RTTI,
#: ``-felide-constructors``; "Faster" = -O2 is the default optimisation).
CPU_FLAGS = ("-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=soft", "-fsingle-precision-constant")
CXX_FLAGS = (
    "-std=gnu++17",
    "-O2",
    "-g",
    "-ffunction-sections",
    "-fdata-sections",
    "-fno-exceptions",
    "-fno-rtti",
    "-fno-threadsafe-statics",
    "-felide-constructors",
    "-Wall",
    "-Wextra",
)
LINK_FLAGS = ("-nostartfiles", "--specs=nano.specs", "-Wl,--gc-sections", "-lm")


def fw(sub: str) -> Path:
    """A folder of the firmware sources (``core``, ``hal``, ``qemu``, ``teensy``, ...)."""
    return firmware_source_dir() / sub


class FirmwareBuildError(BuildError):
    """An ARM firmware build that failed; the message names the build and the cause."""


class ToolchainMissingError(FirmwareBuildError):
    """A compiler or emulator that is not installed; the message says which package."""


def require_tool(name: str, packages: tuple[str, ...]) -> str:
    """The full path of ``name``, or :class:`ToolchainMissingError` naming the packages."""
    path = shutil.which(name)
    if path is None:
        raise ToolchainMissingError(
            f"{name}: not found; install it with: apt-get install -y {' '.join(packages)}"
        )
    return path


@dataclass(frozen=True)
class ArmBuild:
    """What to compile into one ELF: sources, include folders, defines, linker script."""

    name: str
    sources: tuple[Path, ...]
    include_dirs: tuple[Path, ...] = ()
    headers: tuple[Path, ...] = ()  # not compiled, but part of the cache key
    defines: tuple[str, ...] = ()
    linker_script: Path | None = None
    extra_link_flags: tuple[str, ...] = ()
    cpu_flags: tuple[str, ...] = CPU_FLAGS

    def key(self) -> str:
        """Hash of every input and flag: the cache key."""
        h = hashlib.sha256()
        for part in (self.name, *self.cpu_flags, *CXX_FLAGS, *LINK_FLAGS, *self.defines,
                     *self.extra_link_flags, *map(str, self.include_dirs)):
            h.update(part.encode() + b"\0")
        files = [*self.sources, *self.headers]
        if self.linker_script is not None:
            files.append(self.linker_script)
        for d in self.include_dirs:
            if d.is_dir():
                files.extend(sorted(p for p in d.rglob("*") if p.suffix in (".h", ".hpp")))
        for f in files:
            h.update(str(f).encode() + b"\0" + f.read_bytes())
        return h.hexdigest()[:20]


@dataclass(frozen=True)
class MemoryUse:
    """Bytes of the program image by where they live, from the ELF's sections."""

    flash_bytes: int  # .isr_vector + .text (code, constants) + .ARM.exidx + .data image
    ram_static_bytes: int  # .data + .bss

    def ram_left_bytes(self, ram_bytes: int) -> int:
        return ram_bytes - self.ram_static_bytes


def cache_dir() -> Path:
    """Where builds are kept: ``$ADA_FIRMWARE_CACHE`` or ``~/.cache/ada-ground/firmware``."""
    env = os.environ.get("ADA_FIRMWARE_CACHE")
    if env:
        return Path(env)
    return Path.home() / ".cache" / "ada-ground" / "firmware"


def compile_into(out_dir: Path, filename: str, what: str,
                 command: Callable[[Path], list[str]]) -> Path:
    """``out_dir/filename``, built by ``command(tmp)`` (a compiler call writing into the
    folder ``tmp``) unless it is there: built under a temporary name and renamed into
    place, so two processes never see half a build; FirmwareBuildError names ``what`` and
    the first error line (the whole log is kept)."""
    out = out_dir / filename
    if out.is_file():
        return out
    tmp = out_dir.with_name(out_dir.name + f".tmp-{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    cmd = command(tmp)
    proc = subprocess.run(cmd, capture_output=True, text=True)
    (tmp / "build.log").write_text(" ".join(cmd) + "\n" + proc.stdout + proc.stderr)
    if proc.returncode != 0:
        first = next((ln for ln in proc.stderr.splitlines() if "error" in ln), proc.stderr[-300:])
        raise FirmwareBuildError(f"{what}: {first.strip()} (full log: {tmp / 'build.log'})")
    if out_dir.exists():  # built meanwhile by another process
        shutil.rmtree(tmp, ignore_errors=True)
    else:
        tmp.rename(out_dir)
    return out


def build_elf(build: ArmBuild, out_root: Path | None = None) -> Path:
    """Compile and link ``build``; return the ELF path (cached by :meth:`ArmBuild.key`)."""
    cxx = require_tool(ARM_CC, ARM_APT_PACKAGES)
    elf = f"{build.name}.elf"

    def command(tmp: Path) -> list[str]:
        cmd = [
            cxx, *build.cpu_flags, *CXX_FLAGS,
            *(f"-I{d}" for d in build.include_dirs),
            *(f"-D{d}" for d in build.defines),
            *map(str, build.sources),
            "-o", str(tmp / elf),
            f"-Wl,-Map={tmp / (build.name + '.map')}",
            *LINK_FLAGS, *build.extra_link_flags,
        ]
        if build.linker_script is not None:
            cmd.append(f"-T{build.linker_script}")
        return cmd

    out_dir = (out_root or cache_dir()) / f"{build.name}-{build.key()}"
    return compile_into(out_dir, elf, f"firmware build {build.name}", command)


def memory_use(elf: Path) -> MemoryUse:
    """Flash and static RAM of ``elf`` from its section headers (``arm-none-eabi-size -A``)."""
    size = require_tool("arm-none-eabi-size", ARM_APT_PACKAGES)
    out = subprocess.run([size, "-A", str(elf)], capture_output=True, text=True, check=True)
    sections: dict[str, int] = {}
    for line in out.stdout.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[1].isdigit():
            sections[parts[0]] = int(parts[1])
    flash_names = (".isr_vector", ".text", ".rodata", ".ARM.extab", ".ARM.exidx", ".fastrun")
    flash = sum(sections.get(n, 0) for n in flash_names) + sections.get(".data", 0)
    ram = sum(sections.get(n, 0) for n in (".data", ".fastrun", ".noinit", ".bss"))
    return MemoryUse(flash_bytes=flash, ram_static_bytes=ram)


def qemu_echo_build() -> ArmBuild:
    """The board bring-up program: startup, UARTs, clock, and an echo loop."""
    src = ("startup.cpp", "console.cpp", "board.cpp", "echo_main.cpp")
    return ArmBuild(
        name="qemu-echo",
        sources=tuple(fw("qemu") / s for s in src),
        include_dirs=(fw("qemu"),),
        linker_script=fw("qemu") / "mps2_an386.ld",
    )


#: The emulated board's sensor reads one fixed pressure and temperature: a tank-side bench.
QEMU_STUB_PRESSURE_PA = 101325.0
QEMU_STUB_TEMP_C = 20.0


def ms5803_stub_values(out_dir: Path, pressure_pa: float = QEMU_STUB_PRESSURE_PA,
                       temp_c: float = QEMU_STUB_TEMP_C) -> Path:
    """Write ``ms5803_stub_values.h`` (PROM with its CRC-4, and the D1/D2 counts of one
    pressure and temperature) from the simulator's sensor model; return its folder."""
    from ada_ground.sim import ms5803

    prom = ms5803.check_prom(ms5803.PROM_DEFAULT)
    d1, d2 = ms5803.counts(pressure_pa, temp_c, prom)
    text = (
        "// Generated by ada_ground/sitl/armbuild.py from ada_ground.sim.ms5803; not edited.\n"
        f"// {pressure_pa} Pa, {temp_c} degC\n#pragma once\n#include <stdint.h>\n"
        "namespace qemu_stub {\n"
        f"constexpr uint16_t STUB_PROM[8] = {{{', '.join(str(int(c)) for c in prom)}}};\n"
        f"constexpr uint32_t STUB_D1 = {int(d1)};\nconstexpr uint32_t STUB_D2 = {int(d2)};\n"
        "}  // namespace qemu_stub\n"
    )
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "ms5803_stub_values.h"
    if not path.is_file() or path.read_text() != text:
        path.write_text(text)
    return out_dir


def crc32_table_header(out_dir: Path) -> Path:
    """Write ``crc32_table.h``: zlib's CRC-32 table, each entry printed from Python's zlib
    (entry j = crc32(bytes([j ^ 0xFF])) ^ 0xFF000000), for boards without zlib."""
    import zlib

    table = [zlib.crc32(bytes([j ^ 0xFF])) ^ 0xFF000000 for j in range(256)]
    rows = ",\n".join(
        "    " + ", ".join(f"0x{v:08x}u" for v in table[i:i + 6]) for i in range(0, 256, 6)
    )
    text = (
        "// Generated by ada_ground/sitl/armbuild.py from Python's zlib; not edited.\n"
        "#pragma once\n#include <stdint.h>\nnamespace ada_board {\n"
        f"static const uint32_t CRC32_TABLE[256] = {{\n{rows}}};\n}}  // namespace ada_board\n"
    )
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "crc32_table.h"
    if not path.is_file() or path.read_text() != text:
        path.write_text(text)
    return out_dir


# --- the firmware builds (core + a board) -----------------------------------------------

#: Teensyduino's own code that a Teensy build adds and the size check cannot link here
#: (no Teensyduino on this machine): the USB serial stack with its descriptors and
#: buffers, startup and clock set-up, pin, SPI and EEPROM functions. An ESTIMATE, not a
#: measurement: a Teensy 3.1/3.2 sketch with USB serial is commonly reported at ~10-12 KB
#: of flash and ~4 KB of RAM; rounded up.
TEENSYDUINO_FLASH_ESTIMATE_BYTES = 16 * 1024
TEENSYDUINO_RAM_ESTIMATE_BYTES = 6 * 1024
#: The parameter/signing store at the top of program flash (ftfl_flash.h): 4 sectors.
TEENSY_STORE_FLASH_BYTES = 8 * 1024
#: Stack the Teensy build must leave free at least (the emulated board measures its
#: high-water mark; see tests/test_firmware_qemu.py).
TEENSY_STACK_RESERVE_BYTES = 8 * 1024


def generated_dir() -> Path:
    """The build-time headers: core's (``ada_facts.h``, MAVLink C) and the boards'
    (``crc32_table.h``, ``ms5803_stub_values.h``), in one cached folder."""
    from ada_ground.sitl import generate

    out = cache_dir() / f"generated-{generate.inputs_digest()[:16]}"
    if not (out / generate.FACTS_HEADER).is_file():
        tmp = out.with_name(out.name + f".tmp-{os.getpid()}")
        shutil.rmtree(tmp, ignore_errors=True)
        generate.generate(tmp)
        if out.exists():
            shutil.rmtree(tmp, ignore_errors=True)
        else:
            tmp.rename(out)
    crc32_table_header(out)
    ms5803_stub_values(out)
    return out


def core_sources() -> tuple[Path, ...]:
    return tuple(sorted(fw("core").glob("*.cpp")))


def teensy_size_build() -> ArmBuild:
    """Core + Teensy HAL + sketch against the stand-in Teensyduino declarations, linked
    with Teensyduino's functions unresolved: our code, newlib and libgcc, measured."""
    gen = generated_dir()
    board = tuple(sorted(fw("teensy").glob("*.cpp")))  # the HAL, its store and the sketch
    return ArmBuild(
        name="teensy31-size",
        sources=(*core_sources(), *board),
        include_dirs=(fw("teensy") / "standin", fw("teensy"), fw("core"), fw("hal"), gen,
                      gen / "mavlink"),
        headers=(fw("teensy") / "ada_teensy.ino",),
        linker_script=fw("teensy") / "size_check.ld",
        extra_link_flags=("-Wl,--unresolved-symbols=ignore-all", "-Wl,--undefined=loop"),
    )


def qemu_firmware_build() -> ArmBuild:
    """Core + the emulated board's HAL and stubs: the whole firmware on mps2-an386."""
    gen = generated_dir()
    board = ("startup.cpp", "console.cpp", "board.cpp", "ms5803_stub.cpp", "rack_stub.cpp",
             "qemu_hal.cpp", "main.cpp")
    return ArmBuild(
        name="qemu-firmware",
        sources=(*core_sources(), *(fw("qemu") / s for s in board)),
        include_dirs=(fw("qemu"), fw("teensy"), fw("core"), fw("hal"), gen, gen / "mavlink"),
        linker_script=fw("qemu") / "mps2_an386.ld",
    )
