// libFuzzer target: what the firmware reads back from its own memories at boot and
// serves later. The input is the EEPROM (2048 bytes: the dive log, EEPROM v1 or v2), the
// two persistent slots (2 x 512 bytes: parameters, signing key, timestamps), then bytes
// on the link (the seeds list and download the logs and the parameters). Missing bytes
// are erased flash (0xFF). The flags byte first: bit 0 the personality, bit 1 re-seal
// both slots (magic, a length that fits, the CRC-32 of firmware/core/store.cpp's format)
// so that mutated payloads pass the CRC and reach the decoding, bit 2 a dive after the
// bytes (fuzz_driver.h), written over what the EEPROM held. Reaches the log boot and
// repair, the log server over any image, and the parameter and signing decoding.
#include "fuzz_driver.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static ada_fuzz::FuzzHal hal;
    new (&hal) ada_fuzz::FuzzHal();
    size_t at = 0;
    auto take = [&](uint8_t* dst, size_t n) {
        size_t k = size - at < n ? size - at : n;
        memcpy(dst, data + at, k);
        at += k;
    };
    uint8_t flags = 0;
    take(&flags, 1);
    take(hal.eeprom, sizeof hal.eeprom);
    take(hal.slots[0], sizeof hal.slots[0]);
    take(hal.slots[1], sizeof hal.slots[1]);
    if (flags & 2) {
        constexpr int HEAD = 10;  // "ADAS", u32 sequence, u16 length; payload; u32 CRC-32
        for (auto& img : hal.slots) {
            memcpy(img, "ADAS", 4);
            const int len = (img[8] | img[9] << 8) % (ada_fuzz::FuzzHal::SLOT_BYTES - HEAD - 4 + 1);
            img[8] = static_cast<uint8_t>(len);
            img[9] = static_cast<uint8_t>(len >> 8);
            const uint32_t crc = static_cast<uint32_t>(::crc32(0, img, HEAD + len));
            for (int i = 0; i < 4; ++i) img[HEAD + len + i] = static_cast<uint8_t>(crc >> (8 * i));
        }
    }
    ada_fuzz::run_firmware(hal, flags & 1, data + at, size - at, (flags & 4) != 0);
    return 0;
}
