#include "ms5803_stub.h"

#include "ms5803_stub_values.h"

namespace qemu_stub {

void Ms5803::select(bool selected) {
    if (selected && !selected_) {
        first_ = true;
        reply_ = Reply::NONE;
        reply_index_ = 0;
    }
    if (!selected && selected_) adc_ = pending_;  // a conversion completes between commands
    selected_ = selected;
}

uint8_t Ms5803::transfer(uint8_t out) {
    if (!selected_) return 0xFF;  // MISO floats high
    if (first_) {
        first_ = false;
        if (out == 0x1E) {
            adc_ = pending_ = 0;
        } else if ((out & 0xF0) == 0x40 || (out & 0xF0) == 0x50) {
            // A real sensor's counts never repeat for long (the core refuses a frozen
            // reading): a deterministic dither of -3..+3 D1 counts, about 0.06 Pa.
            ++conversions_;
            const uint32_t dither = (conversions_ * 2654435761u) >> 29;  // 0..7
            pending_ = (out & 0xF0) == 0x40 ? STUB_D1 + dither - 3u : STUB_D2;
        } else if (out == 0x00) {
            reply_ = Reply::ADC;
        } else if ((out & 0xF0) == 0xA0) {
            reply_ = Reply::PROM;
            prom_index_ = static_cast<uint8_t>((out >> 1) & 0x7);
        }
        return 0xFE;
    }
    uint8_t index = reply_index_++;
    if (reply_ == Reply::ADC && index < 3) {
        uint32_t v = adc_;
        adc_ = index == 2 ? 0 : adc_;  // a second read without a conversion gives 0
        return static_cast<uint8_t>(v >> (8 * (2 - index)));
    }
    if (reply_ == Reply::PROM && index < 2) {
        return static_cast<uint8_t>(STUB_PROM[prom_index_] >> (8 * (1 - index)));
    }
    return 0xFF;
}

}  // namespace qemu_stub
