// libFuzzer target: bytes from the ground station. Byte 0 picks the personality (bit 0),
// the size of the chunks the serial port hands out (bits 1-3: 1..128 bytes a read), a
// nearly full transmit buffer (bit 4) and a dive after the bytes, which then arrive
// again (bit 5; fuzz_driver.h); the rest arrives on the link. Reaches the MAVLink
// parser, every message handler (parameters, commands, signing set-up, the log protocol
// with its request queue over a real dive's logs) and the transmit path.
#include "fuzz_driver.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 1) return 0;
    static ada_fuzz::FuzzHal hal;
    new (&hal) ada_fuzz::FuzzHal();
    const uint8_t flags = data[0];
    hal.rx_chunk = static_cast<size_t>(1) << ((flags >> 1) & 7);
    hal.tx_room = (flags & 0x10) ? 40 : 4096;
    ada_fuzz::run_firmware(hal, flags & 1, data + 1, size - 1, (flags & 0x20) != 0);
    return 0;
}
