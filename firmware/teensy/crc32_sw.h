// CRC-32/IEEE (zlib's crc32(), continuing from `crc`) for boards without zlib: the
// Teensy 3.1 and the emulated mps2-an386 build. The 256-entry table is not written by
// hand: ada_ground/sitl/armbuild.py prints it from Python's zlib into crc32_table.h at
// build time, and the emulated board's log images are checked by the ground station's
// zlib (tests/test_firmware_qemu.py). The MK20DX256's CRC unit could do the same in
// hardware; the table keeps one code path for both ARM boards.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "crc32_table.h"

namespace ada_board {

inline uint32_t crc32_sw(uint32_t crc, const uint8_t* data, size_t n) {
    uint32_t c = crc ^ 0xFFFFFFFFu;
    for (size_t i = 0; i < n; ++i) c = CRC32_TABLE[(c ^ data[i]) & 0xFFu] ^ (c >> 8);
    return c ^ 0xFFFFFFFFu;
}

}  // namespace ada_board
