"""ADA's Teensy 3.1 firmware: the sketch folder for Teensyduino and the memory budget.

``python -m ada_ground.sitl.teensy OUT_DIR`` writes ``OUT_DIR/ada_teensy/``, a sketch
folder that the Arduino IDE or arduino-cli (with Teensyduino) builds as it is: the
sketch, the Teensy HAL, the portable core, ``hal.h`` and the build-time headers
(``ada_facts.h``, the MAVLink C library, ``crc32_table.h``), all in one flat folder.
``python -m ada_ground.sitl.teensy --size`` prints flash and RAM against the board's.
"""

from __future__ import annotations

import shutil
import sys
from dataclasses import dataclass
from pathlib import Path

from ada_ground.sitl import armbuild as ab

SKETCH_NAME = "ada_teensy"


@dataclass(frozen=True)
class TeensyBudget:
    """Flash and static RAM of the Teensy build against the MK20DX256's memories."""

    ours_flash_bytes: int  # core + HAL + newlib + libgcc, linked for the Cortex-M4
    ours_ram_bytes: int  # .data + .bss + .fastrun of the same
    teensyduino_flash_bytes: int  # estimate (armbuild.TEENSYDUINO_*_ESTIMATE_BYTES)
    teensyduino_ram_bytes: int
    store_flash_bytes: int  # reserved for the parameter/signing store
    stack_reserve_bytes: int
    flash_bytes: int = ab.TEENSY31_FLASH_BYTES
    ram_bytes: int = ab.TEENSY31_RAM_BYTES

    @property
    def flash_used_bytes(self) -> int:
        return self.ours_flash_bytes + self.teensyduino_flash_bytes + self.store_flash_bytes

    @property
    def ram_used_bytes(self) -> int:
        return self.ours_ram_bytes + self.teensyduino_ram_bytes + self.stack_reserve_bytes

    @property
    def fits(self) -> bool:
        return self.flash_used_bytes <= self.flash_bytes and self.ram_used_bytes <= self.ram_bytes

    def lines(self) -> list[str]:
        kb = 1024
        return [
            f"flash: {self.flash_used_bytes / kb:.1f} KB of {self.flash_bytes / kb:.0f} KB "
            f"({100 * self.flash_used_bytes / self.flash_bytes:.1f} %): ours "
            f"{self.ours_flash_bytes / kb:.1f} KB + Teensyduino "
            f"~{self.teensyduino_flash_bytes / kb:.0f} KB (estimate) + parameter store "
            f"{self.store_flash_bytes / kb:.0f} KB",
            f"RAM:   {self.ram_used_bytes / kb:.1f} KB of {self.ram_bytes / kb:.0f} KB "
            f"({100 * self.ram_used_bytes / self.ram_bytes:.1f} %): ours "
            f"{self.ours_ram_bytes / kb:.1f} KB static + Teensyduino ~"
            f"{self.teensyduino_ram_bytes / kb:.0f} KB (estimate) + stack reserve "
            f"{self.stack_reserve_bytes / kb:.0f} KB",
        ]


def budget() -> TeensyBudget:
    """Build the size-check image (cached) and measure it."""
    use = ab.memory_use(ab.build_elf(ab.teensy_size_build()))
    return TeensyBudget(
        ours_flash_bytes=use.flash_bytes,
        ours_ram_bytes=use.ram_static_bytes,
        teensyduino_flash_bytes=ab.TEENSYDUINO_FLASH_ESTIMATE_BYTES,
        teensyduino_ram_bytes=ab.TEENSYDUINO_RAM_ESTIMATE_BYTES,
        store_flash_bytes=ab.TEENSY_STORE_FLASH_BYTES,
        stack_reserve_bytes=ab.TEENSY_STACK_RESERVE_BYTES,
    )


def export_sketch(out_dir: Path) -> Path:
    """Write the sketch folder ``out_dir/ada_teensy``; return it. Refuses to overwrite."""
    dest = out_dir / SKETCH_NAME
    if dest.exists():
        raise ab.FirmwareBuildError(f"{dest}: already exists; not overwritten (remove it first)")
    gen = ab.generated_dir()
    tmp = out_dir / f".{SKETCH_NAME}.tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    for src in (*ab.fw("teensy").glob("*.[ch]*"), *ab.fw("teensy").glob("*.ino"),
                *ab.fw("core").glob("*.[ch]*"),
                *ab.fw("hal").glob("*.h")):
        if src.suffix in (".h", ".cpp", ".ino"):
            # The core reaches the HAL as "../hal/hal.h"; the sketch folder is flat.
            text = src.read_text().replace('#include "../hal/hal.h"', '#include "hal.h"')
            (tmp / src.name).write_text(text)
    for item in gen.iterdir():
        if item.name.endswith(".h"):
            if item.name != "ms5803_stub_values.h":  # the emulated board's only
                shutil.copy2(item, tmp / item.name)
        elif item.is_dir():  # the MAVLink library: its files at the top, as mav.h wants
            shutil.copytree(item, tmp, dirs_exist_ok=True)
    tmp.rename(dest)
    return dest


def main(argv: list[str]) -> int:
    try:
        if argv == ["--size"]:
            b = budget()
            print("\n".join(b.lines()))
            return 0 if b.fits else 1
        if len(argv) == 1 and not argv[0].startswith("-"):
            print(export_sketch(Path(argv[0])))
            return 0
    except ab.FirmwareBuildError as e:
        print(f"ada-ground: {e}", file=sys.stderr)
        return 2
    print("usage: python -m ada_ground.sitl.teensy OUT_DIR | --size", file=sys.stderr)
    return 2


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
