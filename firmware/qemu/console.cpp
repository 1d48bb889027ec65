#include "console.h"

#include "mps2_an386.h"

namespace console {

void init() {
    mps2::UART1->bauddiv = mps2::SYSCLK_HZ / 115200;
    mps2::UART1->ctrl = mps2::UART_CTRL_TXEN;
}

static void put(char c) {
    // Before init() (a fault during start-up) make sure the transmitter is on.
    if ((mps2::UART1->ctrl & mps2::UART_CTRL_TXEN) == 0) init();
    while (mps2::UART1->state & mps2::UART_STATE_TXFULL) {
    }
    mps2::UART1->data = static_cast<uint8_t>(c);
}

void write(const char* text) {
    while (*text) put(*text++);
}

void write_u32(uint32_t value) {
    char digits[11];
    int n = 0;
    do {
        digits[n++] = static_cast<char>('0' + value % 10);
        value /= 10;
    } while (value != 0);
    while (n > 0) put(digits[--n]);
}

void write_hex(uint32_t value) {
    put('0');
    put('x');
    for (int shift = 28; shift >= 0; shift -= 4) put("0123456789abcdef"[(value >> shift) & 0xF]);
}

}  // namespace console
