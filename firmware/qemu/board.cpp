#include "board.h"

#include "mps2_an386.h"

namespace {

template <size_t N>
struct Ring {
    static_assert((N & (N - 1)) == 0, "ring size must be a power of two");
    uint8_t bytes[N];
    volatile uint32_t head = 0;  // written by the producer
    volatile uint32_t tail = 0;  // written by the consumer
    size_t used() const { return static_cast<size_t>(head - tail); }
    size_t free() const { return N - used(); }
    void push(uint8_t b) {
        bytes[head % N] = b;
        head = head + 1;
    }
    uint8_t pop() {
        uint8_t b = bytes[tail % N];
        tail = tail + 1;
        return b;
    }
};

Ring<board::RX_RING_BYTES> rx;
Ring<board::TX_RING_BYTES> tx;
uint32_t timer_last = 0;
uint64_t timer_acc = 0;
uint64_t slept_acc = 0;

inline uint32_t irq_save() {
    uint32_t primask;
    asm volatile("mrs %0, primask\n cpsid i" : "=r"(primask)::"memory");
    return primask;
}
inline void irq_restore(uint32_t primask) {
    asm volatile("msr primask, %0" ::"r"(primask) : "memory");
}

// Hand the next queued byte to the UART if its one-byte buffer is empty.
void tx_kick() {
    if (tx.used() != 0 && (mps2::UART0->state & mps2::UART_STATE_TXFULL) == 0) {
        mps2::UART0->data = tx.pop();
    }
}

}  // namespace

// A received byte into the RX ring. With the ring full the byte stays in the UART and
// its interrupt is masked until serial_read() makes room: QEMU then holds the next bytes
// back on the socket (it delivers only into an empty UART buffer), so a slow reader
// loses nothing, as with hardware flow control. (A real UART would overrun here.)
extern "C" void uart0_rx_isr() {
    mps2::UART0->intstatus = mps2::UART_INT_RX;
    while (mps2::UART0->state & mps2::UART_STATE_RXFULL) {
        if (rx.free() == 0) {
            mps2::UART0->ctrl = mps2::UART0->ctrl & ~mps2::UART_CTRL_RXIRQ;
            return;
        }
        rx.push(static_cast<uint8_t>(mps2::UART0->data));
    }
}

extern "C" void timer1_isr() {
    mps2::TIMER1->intstatus = 1;
    mps2::TIMER1->ctrl = 0;  // one shot
}

extern "C" void uart0_tx_isr() {
    mps2::UART0->intstatus = mps2::UART_INT_TX;
    tx_kick();
}

namespace board {

void init(uint32_t baud) {
    mps2::TIMER0->ctrl = 0;
    mps2::TIMER0->reload = 0xFFFFFFFFu;
    mps2::TIMER0->value = 0xFFFFFFFFu;
    mps2::TIMER0->ctrl = 1;  // enable, no interrupt: micros() extends it in software
    timer_last = mps2::TIMER0->value;
    timer_acc = 0;
    mps2::UART0->bauddiv = mps2::SYSCLK_HZ / baud;
    mps2::UART0->ctrl = mps2::UART_CTRL_TXEN | mps2::UART_CTRL_RXEN | mps2::UART_CTRL_TXIRQ |
                        mps2::UART_CTRL_RXIRQ;
    mps2::nvic_enable(mps2::IRQ_UART0_RX);
    mps2::nvic_enable(mps2::IRQ_UART0_TX);
    mps2::TIMER1->ctrl = 0;
    mps2::nvic_enable(mps2::IRQ_TIMER1);
    asm volatile("cpsie i" ::: "memory");
}

size_t serial_read(uint8_t* dst, size_t max_bytes) {
    size_t n = 0;
    while (n < max_bytes && rx.used() != 0) dst[n++] = rx.pop();
    if (n != 0 && (mps2::UART0->ctrl & mps2::UART_CTRL_RXIRQ) == 0) {
        mps2::UART0->ctrl = mps2::UART0->ctrl | mps2::UART_CTRL_RXIRQ;  // room again
        mps2::nvic_pend(mps2::IRQ_UART0_RX);  // take the byte that waited in the UART
    }
    return n;
}

size_t serial_write(const uint8_t* src, size_t n_bytes) {
    uint32_t primask = irq_save();
    size_t n = 0;
    while (n < n_bytes && tx.free() != 0) tx.push(src[n++]);
    tx_kick();
    irq_restore(primask);
    return n;
}

size_t serial_tx_free() { return tx.free(); }

size_t serial_rx_pending() { return rx.used(); }

void sleep_until_ticks(uint64_t at_ticks, bool unless_rx) {
    // Interrupts stay masked from the check to the WFI, so a byte or the alarm that comes
    // in between is not served before the sleep (which would then wait for the next
    // one): WFI wakes on a pending interrupt even while PRIMASK masks it (ARMv7-M ARM
    // B1.5.19), and the handler runs once PRIMASK is cleared after it.
    asm volatile("cpsid i" ::: "memory");
    const uint64_t now = timer_ticks();
    if (!(unless_rx && rx.used() != 0) && at_ticks > now) {
        const uint64_t ticks = at_ticks - now;
        mps2::TIMER1->ctrl = 0;
        mps2::TIMER1->intstatus = 1;
        // Writing RELOAD also sets VALUE (DDI0479 4.4.2): the alarm is the reload value
        // itself, and the handler stops the timer at its first zero (one shot). Writing
        // VALUE first and RELOAD after set every alarm to 2^32 ticks (172 s): the stall.
        mps2::TIMER1->reload = ticks > 0xFFFFFFF0u ? 0xFFFFFFF0u : static_cast<uint32_t>(ticks);
        mps2::TIMER1->ctrl = 1u | (1u << 3);  // enable, interrupt at zero
        asm volatile("dsb\n wfi" ::: "memory");
        slept_acc += timer_ticks() - now;  // the handler that woke us runs after this
    }
    asm volatile("cpsie i\n isb" ::: "memory");
}

void sleep_until(uint64_t at_us) {
    sleep_until_ticks(at_us * (mps2::SYSCLK_HZ / 1000000u), true);
}

uint64_t slept_ticks() { return slept_acc; }

uint64_t timer_ticks() {
    uint32_t primask = irq_save();
    uint32_t now = mps2::TIMER0->value;
    timer_acc += static_cast<uint32_t>(timer_last - now);  // down counter, period 2^32
    timer_last = now;
    uint64_t ticks = timer_acc;
    irq_restore(primask);
    return ticks;
}

uint64_t micros() { return timer_ticks() / (mps2::SYSCLK_HZ / 1000000u); }

}  // namespace board
