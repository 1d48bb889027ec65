// ADA's firmware on the emulated Cortex-M4 (QEMU mps2-an386): the core over the
// emulated board's HAL, run as the core's poll() runs it (a control loop every 25 ms,
// service() in between), but asleep (WFI) until something happens, so every executed
// instruction is work. It measures, per 40 Hz period, the instructions of the control
// loop and of every service() call in it (timer ticks; under QEMU -icount shift=0 one
// tick is 40 instructions) and prints them on the debug console every 40 periods:
//
//   ADA-QEMU: LOOPS k=<loops> state=<dive state> max_ticks=<worst period> sum_ticks=<all 40>
//             delay_us=<busy-wait of the worst period> stack=<high-water bytes>
#include <stdint.h>

#include "board.h"
#include "console.h"
#include "firmware.h"
#include "mps2_an386.h"
#include "qemu_hal.h"

namespace {

qemu_stub::QemuHal hal;
ada::Firmware firmware(hal);

constexpr uint32_t LOOP_US = ada::LOOP_US;
constexpr uint32_t REPORT_EVERY = 40;

struct Window {
    uint32_t n = 0;
    uint64_t max_ticks = 0, sum_ticks = 0, max_delay_us = 0;
    uint8_t max_state = 0;  // dive state of the worst period
};

void report(const Window& w) {
    console::write("ADA-QEMU: LOOPS k=");
    console::write_u32(firmware.loops());
    console::write(" state=");
    console::write_u32(w.max_state);
    console::write(" max_ticks=");
    console::write_u32(static_cast<uint32_t>(w.max_ticks));
    console::write(" sum_ticks=");
    console::write_u32(static_cast<uint32_t>(w.sum_ticks));
    console::write(" delay_us=");
    console::write_u32(static_cast<uint32_t>(w.max_delay_us));
    console::write(" stack=");
    console::write_u32(stack_high_water_bytes());
    console::write("\n");
}

}  // namespace

int main() {
    console::init();
    board::init(115200);
    hal.begin();
    ada::FwConfig cfg;
    cfg.uid = hal.serial_number();
    firmware.boot(cfg);
    console::write("ADA-QEMU: firmware up\n");

    bool started = false;
    uint32_t loop_start_us = 0;
    uint32_t next_pulse_us = 0;  // 0: none pending
    uint64_t period_ticks = 0, period_delay_ticks = 0;
    Window w;
    for (;;) {
        const uint32_t now = hal.micros();
        if (!started || static_cast<int32_t>(now - (loop_start_us + LOOP_US)) >= 0) {
            if (started) {  // the period that ends here
                if (period_ticks > w.max_ticks) {
                    w.max_ticks = period_ticks;
                    w.max_delay_us = period_delay_ticks / (mps2::SYSCLK_HZ / 1000000u);
                    w.max_state = static_cast<uint8_t>(firmware.state());
                }
                w.sum_ticks += period_ticks;
                if (++w.n == REPORT_EVERY) {
                    report(w);
                    w = Window{};
                }
            }
            period_ticks = period_delay_ticks = 0;
            loop_start_us = now;
            started = true;
            const uint64_t d0 = hal.delay_ticks();
            const uint64_t t0 = board::timer_ticks();
            firmware.control_loop();
            period_ticks += board::timer_ticks() - t0;
            period_delay_ticks += hal.delay_ticks() - d0;
        }
        const uint64_t d0 = hal.delay_ticks();
        const uint64_t t0 = board::timer_ticks();
        next_pulse_us = firmware.service();
        period_ticks += board::timer_ticks() - t0;
        period_delay_ticks += hal.delay_ticks() - d0;
        // Sleep until the next loop, the next step pulse, or a byte.
        const uint64_t now64 = board::micros();
        const uint32_t now32 = static_cast<uint32_t>(now64);
        uint32_t wait_us = static_cast<uint32_t>(loop_start_us + LOOP_US - now32);
        if (static_cast<int32_t>(wait_us) < 0) wait_us = 0;
        if (next_pulse_us != 0) {
            int32_t to_pulse = static_cast<int32_t>(next_pulse_us - now32);
            if (to_pulse < static_cast<int32_t>(wait_us)) wait_us = to_pulse > 0 ? to_pulse : 0;
        }
        // Sleeping (WFI) between events stalls the loop after ~40 periods on QEMU 7.2
        // (under investigation); until then the board polls, and the per-period figures
        // include idle service() calls (an upper bound).
        (void)wait_us;
        (void)now64;
    }
}
