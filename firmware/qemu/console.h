// The emulated board's debug console: plain text on UART1 (QEMU's second -serial),
// polled, for boot messages, measurements and fault reports. Never used by the core.
#pragma once
#include <stdint.h>

namespace console {
void init();
void write(const char* text);
void write_u32(uint32_t value);
void write_hex(uint32_t value);
}  // namespace console
