// The emulated board's devices under the HAL: the link UART (UART0, interrupt driven,
// ring buffers both ways) and a microsecond clock from CMSDK timer 0.
#pragma once
#include <stddef.h>
#include <stdint.h>

namespace board {

// Byte counts of the link's software buffers (RAM: both count in the static budget).
constexpr size_t RX_RING_BYTES = 512;
constexpr size_t TX_RING_BYTES = 2048;

void init(uint32_t baud);

// Non-blocking: each returns at once with what it could do.
size_t serial_read(uint8_t* dst, size_t max_bytes);
size_t serial_write(const uint8_t* src, size_t n_bytes);
size_t serial_tx_free();

size_t serial_rx_pending();  // bytes waiting in the RX ring

// Sleep (WFI) until an interrupt: a received or sent byte, or the alarm at `at_us`.
// Returns at once if bytes are already waiting.
void sleep_until(uint64_t at_us);
// The same at timer-tick resolution; with `unless_rx` false it sleeps even while bytes
// wait (a delay: they are read after it, as on the Teensy).
void sleep_until_ticks(uint64_t at_ticks, bool unless_rx);
uint64_t slept_ticks();  // timer ticks spent asleep (sleep_until*) since init()

uint64_t micros();     // since init(), from the 25 MHz timer; wraps never
uint64_t timer_ticks();  // raw 25 MHz ticks since init() (icount: 40 ns each)

}  // namespace board

uint32_t stack_high_water_bytes();
uint32_t stack_size_bytes();
