// Reset, vector table and fault reporting for ADA's firmware on QEMU's mps2-an386.
//
// Written from the ARMv7-M Architecture Reference Manual (B1.5: exception model, vector
// table at VTOR = 0 on reset) and AN386 (interrupt map). Reset_Handler copies .data from
// flash, zeroes .bss, paints the stack so its high-water mark can be measured, runs the
// C++ constructors and calls main(). A fault prints its registers on the debug console
// (UART1) and stops the CPU: on the real board the same condition would hang too, so the
// emulated build makes it visible instead of silent.
#include <stdint.h>

#include "console.h"
#include "mps2_an386.h"

extern "C" {
extern uint32_t __data_start, __data_end, __data_load, __bss_start, __bss_end;
extern uint32_t __stack_top, __stack_limit;
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
int main();
void Reset_Handler();
void Default_Handler();
void HardFault_Handler();
void uart0_rx_isr();
void uart0_tx_isr();
void timer1_isr();
}

namespace {
constexpr uint32_t STACK_PAINT = 0xDEADBEEFu;
}

// How many bytes of the stack were ever used: the painted words still intact are free.
uint32_t stack_high_water_bytes() {
    const uint32_t* p = &__stack_limit;
    while (p < &__stack_top && *p == STACK_PAINT) ++p;
    return static_cast<uint32_t>(reinterpret_cast<uintptr_t>(&__stack_top) -
                                 reinterpret_cast<uintptr_t>(p));
}

uint32_t stack_size_bytes() {
    return static_cast<uint32_t>(reinterpret_cast<uintptr_t>(&__stack_top) -
                                 reinterpret_cast<uintptr_t>(&__stack_limit));
}

extern "C" void Reset_Handler() {
    const uint32_t* src = &__data_load;
    for (uint32_t* dst = &__data_start; dst < &__data_end;) *dst++ = *src++;
    for (uint32_t* dst = &__bss_start; dst < &__bss_end;) *dst++ = 0;
    // Paint the stack below the current frame (the reset frame uses a few words only).
    uint32_t* sp;
    asm volatile("mov %0, sp" : "=r"(sp));
    for (uint32_t* p = &__stack_limit; p < sp - 16; ++p) *p = STACK_PAINT;
    // Usage, bus and memory faults get their own handlers and registers; integer
    // division by zero traps (the Teensy returns 0 silently: here it is a finding).
    *mps2::SCB_SHCSR |= mps2::SHCSR_FAULTS_ENABLE;
    *mps2::SCB_CCR |= mps2::CCR_DIV_0_TRP;
    for (auto f = __init_array_start; f < __init_array_end; ++f) (*f)();
    main();
    console::write("ADA-QEMU: main returned\n");
    for (;;) asm volatile("wfi");
}

// The exception frame (ARMv7-M B1.5.6): r0-r3, r12, lr, pc, xpsr.
extern "C" __attribute__((used)) void fault_report(const uint32_t* frame, uint32_t exc) {
    console::write("ADA-QEMU: FAULT exception ");
    console::write_u32(exc & 0x1FFu);
    console::write(" pc=");
    console::write_hex(frame[6]);
    console::write(" lr=");
    console::write_hex(frame[5]);
    console::write(" cfsr=");
    console::write_hex(*mps2::SCB_CFSR);
    console::write(" hfsr=");
    console::write_hex(*mps2::SCB_HFSR);
    console::write(" mmfar=");
    console::write_hex(*mps2::SCB_MMFAR);
    console::write(" bfar=");
    console::write_hex(*mps2::SCB_BFAR);
    console::write("\n");
    for (;;) asm volatile("wfi");
}

// Every fault: find the stacked frame (MSP or PSP by EXC_RETURN bit 2) and report it
// with the active exception number from IPSR.
extern "C" __attribute__((naked)) void HardFault_Handler() {
    asm volatile(
        "tst lr, #4\n"
        "ite eq\n"
        "mrseq r0, msp\n"
        "mrsne r0, psp\n"
        "mrs r1, ipsr\n"
        "b fault_report\n");
}

extern "C" void Default_Handler() { HardFault_Handler(); }

// The core allocates nothing after start-up (no heap at all). newlib-nano's printf
// family references malloc (for streams, never for snprintf into a buffer), so the
// link needs _sbrk; it refuses every request and says so, so a heap use at run time is
// seen on the console instead of growing into the stack.
extern "C" void* _sbrk(int increment) {
    console::write("ADA-QEMU: FAULT heap requested: ");
    console::write_u32(static_cast<uint32_t>(increment));
    console::write(" bytes\n");
    return reinterpret_cast<void*>(-1);
}

using Handler = void (*)();

// Cortex-M4 system vectors, then the AN386 interrupts used here (UART0 RX = 0, TX = 1, TIMER1 = 9);
// the others fall to Default_Handler, which reports them as faults.
__attribute__((section(".isr_vector"), used)) const Handler vector_table[16 + 32] = {
    reinterpret_cast<Handler>(&__stack_top),
    Reset_Handler,
    Default_Handler,     // NMI
    HardFault_Handler,   // HardFault
    HardFault_Handler,   // MemManage
    HardFault_Handler,   // BusFault
    HardFault_Handler,   // UsageFault
    nullptr, nullptr, nullptr, nullptr,
    Default_Handler,     // SVCall
    Default_Handler,     // DebugMonitor
    nullptr,
    Default_Handler,     // PendSV
    Default_Handler,     // SysTick
    uart0_rx_isr,        // IRQ 0
    uart0_tx_isr,        // IRQ 1
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler,
    timer1_isr,          // IRQ 9
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler,
};
