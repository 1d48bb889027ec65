// Registers of QEMU's mps2-an386 that ADA's emulated build uses (from ARM AN386 / the
// Cortex-M System Design Kit TRM, DDI0479, and the ARMv7-M Architecture Reference Manual).
// Bare metal, no CMSIS.
#pragma once
#include <stdint.h>

namespace mps2 {

constexpr uint32_t SYSCLK_HZ = 25000000;  // AN386 SYSCLK: UARTs and timers run at it

// CMSDK APB UART (DDI0479 section 4.3): one byte of buffer each way, no FIFO.
struct Uart {
    volatile uint32_t data;       // 0x00 RX on read, TX on write
    volatile uint32_t state;      // 0x04 bit0 TX full, bit1 RX full, bits 2/3 overrun (W1C)
    volatile uint32_t ctrl;       // 0x08 bit0 TX en, bit1 RX en, bit2 TX irq en, bit3 RX irq en
    volatile uint32_t intstatus;  // 0x0C read: status; write 1 to clear
    volatile uint32_t bauddiv;    // 0x10 >= 16
};
constexpr uint32_t UART_STATE_TXFULL = 1u << 0;
constexpr uint32_t UART_STATE_RXFULL = 1u << 1;
constexpr uint32_t UART_CTRL_TXEN = 1u << 0;
constexpr uint32_t UART_CTRL_RXEN = 1u << 1;
constexpr uint32_t UART_CTRL_TXIRQ = 1u << 2;
constexpr uint32_t UART_CTRL_RXIRQ = 1u << 3;
constexpr uint32_t UART_INT_TX = 1u << 0;
constexpr uint32_t UART_INT_RX = 1u << 1;

inline Uart* const UART0 = reinterpret_cast<Uart*>(0x40004000u);  // first -serial
inline Uart* const UART1 = reinterpret_cast<Uart*>(0x40005000u);  // second -serial
constexpr int IRQ_UART0_RX = 0;  // AN386 interrupt map: UART0 RX 0, TX 1
constexpr int IRQ_UART0_TX = 1;

// CMSDK APB timer (DDI0479 section 4.4): 32-bit down counter at SYSCLK.
struct Timer {
    volatile uint32_t ctrl;       // 0x00 bit0 enable, bit3 irq enable
    volatile uint32_t value;      // 0x04
    volatile uint32_t reload;     // 0x08
    volatile uint32_t intstatus;  // 0x0C
};
inline Timer* const TIMER0 = reinterpret_cast<Timer*>(0x40000000u);  // free-running clock
inline Timer* const TIMER1 = reinterpret_cast<Timer*>(0x40001000u);  // wake-up alarm
constexpr int IRQ_TIMER1 = 9;

// System control space (ARMv7-M ARM B3.2).
inline volatile uint32_t* const NVIC_ISER0 = reinterpret_cast<volatile uint32_t*>(0xE000E100u);
inline volatile uint32_t* const SCB_CCR = reinterpret_cast<volatile uint32_t*>(0xE000ED14u);
inline volatile uint32_t* const SCB_CFSR = reinterpret_cast<volatile uint32_t*>(0xE000ED28u);
inline volatile uint32_t* const SCB_HFSR = reinterpret_cast<volatile uint32_t*>(0xE000ED2Cu);
inline volatile uint32_t* const SCB_MMFAR = reinterpret_cast<volatile uint32_t*>(0xE000ED34u);
inline volatile uint32_t* const SCB_BFAR = reinterpret_cast<volatile uint32_t*>(0xE000ED38u);
inline volatile uint32_t* const SCB_SHCSR = reinterpret_cast<volatile uint32_t*>(0xE000ED24u);
inline volatile uint32_t* const SCB_AIRCR = reinterpret_cast<volatile uint32_t*>(0xE000ED0Cu);
constexpr uint32_t CCR_DIV_0_TRP = 1u << 4;
constexpr uint32_t SHCSR_FAULTS_ENABLE = (1u << 16) | (1u << 17) | (1u << 18);  // Mem, Bus, Usage

inline volatile uint32_t* const NVIC_ISPR0 = reinterpret_cast<volatile uint32_t*>(0xE000E200u);

inline void nvic_enable(int irq) { NVIC_ISER0[irq / 32] = 1u << (irq % 32); }
inline void nvic_pend(int irq) { NVIC_ISPR0[irq / 32] = 1u << (irq % 32); }

}  // namespace mps2
