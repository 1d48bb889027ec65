// A small record store in two sectors of NOR flash: the Teensy 3.1 keeps its parameters
// and signing state here, because its 2 KB EEPROM is the dive log's (docs/firmware.md,
// "The board: building and flashing").
//
// Rules (NOR flash: erase sets a sector to 0xFF, programming a 32-bit word only clears bits):
//   * A record is: word 0 = MAGIC << 16 | payload length; word 1 = sequence number;
//     the payload padded with 0xFF to whole words; last word = 0xFFFF0000 | CRC-16/X.25
//     (MAVLink's crc_calculate) over the words before it. It is written front to back, the
//     CRC word last, so a record only counts once it is complete.
//   * The two sectors are used in turn. Records are appended to the active sector; when
//     the next one does not fit, or the active sector holds a damaged word, the other
//     sector is erased and the record goes there with the next sequence number. The older
//     sector is erased only when it is needed again, so a power loss at any moment leaves
//     the last complete record readable.
//   * load() returns the valid record with the highest sequence number in either sector.
#pragma once
#include <stddef.h>
#include <stdint.h>

namespace ada_teensy {

// The flash operations the store needs; the Teensy's FTFL and the host test implement it.
class FlashDevice {
public:
    virtual bool erase_sector(uint32_t addr) = 0;                 // addr sector-aligned
    virtual bool program_word(uint32_t addr, uint32_t value) = 0;  // addr word-aligned
    virtual uint32_t read_word(uint32_t addr) const = 0;
};

class FlashStore {
public:
    static constexpr uint16_t MAGIC = 0xADA5;
    static constexpr size_t MAX_PAYLOAD_BYTES = 1024;

    FlashStore(FlashDevice& dev, uint32_t first_sector_addr, uint32_t sector_bytes);

    // Copies the newest complete record into out (at most max_bytes); returns its length,
    // or 0 when the store holds none (fresh flash) or max_bytes is too small.
    size_t load(uint8_t* out, size_t max_bytes);

    // Appends a record; false if the payload is too large or the flash reports an error.
    bool save(const uint8_t* data, size_t n_bytes);

    uint32_t erase_count() const { return erases_; }

private:
    struct Scan {
        uint32_t best_seq = 0;
        uint32_t best_addr = 0;  // 0: none found
        uint32_t best_len = 0;
        uint32_t free_addr = 0;  // first erased word after the last record
        bool clean = true;       // no damaged words up to free_addr
    };
    Scan scan_sector(uint32_t sector_addr) const;
    bool record_valid(uint32_t addr, uint32_t limit, uint32_t* len, uint32_t* seq) const;
    bool write_record(uint32_t addr, uint32_t seq, const uint8_t* data, size_t n_bytes);
    static uint32_t record_words(size_t n_bytes) { return 3 + (n_bytes + 3) / 4; }

    FlashDevice& dev_;
    uint32_t base_;
    uint32_t sector_bytes_;
    uint32_t erases_ = 0;
};

}  // namespace ada_teensy
