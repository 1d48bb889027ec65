// A fixed-pressure MS5803-01BA on the emulated board's SPI bus: it answers the sensor's
// SPI commands (firmware-facts.md: reset 0x1E, convert D1 0x40 / D2 0x50 + OSR code,
// ADC read 0x00, PROM read 0xA0 + 2i) with the PROM and the D1/D2 counts that the
// simulator's sensor model (ada_ground.sim.ms5803: PROM_DEFAULT, counts()) gives for
// one pressure and temperature. The numbers are generated at build time into
// ms5803_stub_values.h, so the core's whole sensor path (commands, PROM, CRC-4,
// compensation) runs on the ARM build.
#pragma once
#include <stdint.h>

namespace qemu_stub {

class Ms5803 {
public:
    void select(bool selected);  // chip select: a command starts with the first byte after it
    uint8_t transfer(uint8_t out);
    uint32_t conversions() const { return conversions_; }

private:
    enum class Reply : uint8_t { NONE, ADC, PROM };
    bool selected_ = false;
    bool first_ = false;
    Reply reply_ = Reply::NONE;
    uint8_t reply_index_ = 0;
    uint8_t prom_index_ = 0;
    uint32_t adc_ = 0;      // result of the last conversion, read by 0x00
    uint32_t pending_ = 0;  // result of the conversion in progress
    uint32_t conversions_ = 0;
};

}  // namespace qemu_stub
