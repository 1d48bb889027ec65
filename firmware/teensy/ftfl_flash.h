// The MK20DX256's program flash, written through its flash memory module (FTFL), for
// the parameter and signing store (flash_store.h). Reference: Freescale K20 Sub-Family
// Reference Manual (K20P64M72SF1RM), chapter "Flash Memory Module (FTFL)".
//
//   * Program flash is one 256 KB block in 2 KB sectors; the store uses the last two
//     (0x3F000..0x3FFFF), which the sketch must not reach (the size check reserves them).
//   * Erase Flash Sector (0x09) and Program Longword (0x06) are launched by writing CCIF
//     in FSTAT; while the command runs the block cannot be read, so the launch-and-wait
//     routine runs from RAM (Teensyduino's FASTRUN section, copied to RAM at start-up)
//     with interrupts off (their vectors and handlers are in flash).
//   * The flash's prefetch buffer is invalidated afterwards (FMC_PFB0CR, CINV_WAY), or
//     reads could return the old contents.
//   * Datasheet figures: a sector erase takes typically 20 ms (max. 200 ms), a longword
//     65 us (max. 145 us): only done while the agent is not diving, and at most a few
//     times per parameter change (docs/firmware.md).
#pragma once
#include <stdint.h>

#include "flash_store.h"

namespace ada_teensy {

constexpr uint32_t FLASH_SECTOR_BYTES = 2048;
constexpr uint32_t FLASH_STORE_ADDR = 0x3F000;  // two sectors up to the 256 KB end
constexpr uint32_t FLASH_STORE_BYTES = 2 * FLASH_SECTOR_BYTES;

class FtflFlash : public FlashDevice {
public:
    bool erase_sector(uint32_t addr) override;
    bool program_word(uint32_t addr, uint32_t value) override;
    uint32_t read_word(uint32_t addr) const override;
};

}  // namespace ada_teensy
