// Board bring-up program: proves the toolchain, the startup code, the link UART on a
// TCP socket and the clock. It echoes every byte it receives; the line "ADA?QRY" is
// answered with the board's figures instead (byte order, clock, stack high-water mark).
#include <stdint.h>
#include <string.h>

#include "board.h"
#include "console.h"

namespace {

void send_all(const uint8_t* p, size_t n);

void say(const char* text) { send_all(reinterpret_cast<const uint8_t*>(text), strlen(text)); }

void say_u32(uint32_t v) {
    char digits[11];
    int n = 0;
    do {
        digits[n++] = static_cast<char>('0' + v % 10);
        v /= 10;
    } while (v != 0);
    char out[12];
    int k = 0;
    while (n > 0) out[k++] = digits[--n];
    out[k] = 0;
    say(out);
}

void send_all(const uint8_t* p, size_t n) {
    while (n != 0) {
        size_t done = board::serial_write(p, n);
        p += done;
        n -= done;
    }
}

// The byte order and an unaligned 32-bit load, as the core's decoders will do them.
uint32_t load_unaligned(const uint8_t* p) {
    uint32_t v;
    memcpy(&v, p, sizeof v);
    return v;
}

// Exactly 4 * iterations + 2 instructions, to check that the timer counts instructions
// under QEMU's -icount shift=0 (1 ns each, 40 per 25 MHz tick).
uint32_t timed_known_loop(uint32_t iterations) {
    uint64_t t0 = board::timer_ticks();
    asm volatile(
        "mov r0, %0\n"
        "1: subs r0, r0, #1\n"
        "nop\n"
        "nop\n"
        "bne 1b\n" ::"r"(iterations)
        : "r0", "cc");
    return static_cast<uint32_t>(board::timer_ticks() - t0);
}

void answer_query(const uint8_t* probe) {
    say("ADA-QEMU-ECHO le=");
    say_u32(load_unaligned(probe + 1) == 0x04030201u ? 1u : 0u);
    say(" us=");
    say_u32(static_cast<uint32_t>(board::micros()));
    say(" loop_ticks=");
    say_u32(timed_known_loop(1000000));
    say(" stack=");
    say_u32(stack_high_water_bytes());
    say("/");
    say_u32(stack_size_bytes());
    say("\n");
}

}  // namespace

int main() {
    console::init();
    board::init(115200);
    console::write("ADA-QEMU: echo up\n");
    static const uint8_t probe[6] = {0x00, 0x01, 0x02, 0x03, 0x04, 0x05};
    // Bytes that may be the start of the query are held back until they are not.
    static const char query[] = "ADA?QRY\n";
    const size_t query_len = sizeof query - 1;
    size_t matched = 0;
    uint8_t buf[64];
    for (;;) {
        size_t n = board::serial_read(buf, sizeof buf);
        for (size_t i = 0; i < n; ++i) {
            if (buf[i] == static_cast<uint8_t>(query[matched])) {
                if (++matched == query_len) {
                    matched = 0;
                    answer_query(probe);
                }
                continue;
            }
            send_all(reinterpret_cast<const uint8_t*>(query), matched);
            matched = 0;
            if (buf[i] == static_cast<uint8_t>(query[0])) {
                matched = 1;
            } else {
                send_all(buf + i, 1);
            }
        }
    }
}
