// ADA's firmware on the emulated Cortex-M4 (QEMU mps2-an386): the core over the
// emulated board's HAL, run as the core's poll() runs it (a control loop every 25 ms,
// service() in between), but asleep (WFI) until something happens (the next loop, a
// step pulse, a received byte), so every executed instruction is work; the HAL's
// delay_us (MS5803 conversions, step pulses) sleeps too. Per 40 Hz period it measures
// the time awake (everything between two loop starts but the sleeps: control loop,
// service() calls, interrupt handlers; timer ticks, and under QEMU -icount shift=0 one
// tick is 40 executed instructions), the control loop's part of it, and the time in
// delay_us (which the Teensy spins through), and prints the worst period of every 40
// on the debug console:
//
//   ADA-QEMU: LOOPS k=<loops> state=<dive state> max_ticks=<awake, worst period>
//             loop_ticks=<its control loop> sum_ticks=<awake, all 40>
//             delay_us=<its time in delay_us> stack=<high-water bytes>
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
    uint64_t max_ticks = 0, loop_ticks = 0, sum_ticks = 0, max_delay_us = 0;
    uint8_t max_state = 0;  // dive state of the worst period
};

// Clocks at the start of the current period: time, time asleep, time busy-waiting.
struct Mark {
    uint64_t ticks, slept, delay;
    static Mark now() { return {board::timer_ticks(), board::slept_ticks(), hal.delay_ticks()}; }
};

void report(const Window& w) {
    console::write("ADA-QEMU: LOOPS k=");
    console::write_u32(firmware.loops());
    console::write(" state=");
    console::write_u32(w.max_state);
    console::write(" max_ticks=");
    console::write_u32(static_cast<uint32_t>(w.max_ticks));
    console::write(" loop_ticks=");
    console::write_u32(static_cast<uint32_t>(w.loop_ticks));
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
    Mark period{};
    uint64_t loop_ticks = 0;  // the control loop of the current period
    uint8_t state = 0;         // the dive state the current period's loop ran in
    Window w;
    for (;;) {
        const uint32_t now = hal.micros();
        if (!started || static_cast<int32_t>(now - (loop_start_us + LOOP_US)) >= 0) {
            const Mark m = Mark::now();
            if (started) {  // the period that ends here
                const uint64_t awake = (m.ticks - period.ticks) - (m.slept - period.slept);
                if (awake > w.max_ticks) {
                    w.max_ticks = awake;
                    w.loop_ticks = loop_ticks;
                    w.max_delay_us = (m.delay - period.delay) / (mps2::SYSCLK_HZ / 1000000u);
                    w.max_state = state;
                }
                w.sum_ticks += awake;
                if (++w.n == REPORT_EVERY) {
                    report(w);
                    w = Window{};
                }
            }
            period = Mark::now();  // the report's console writes belong to no period
            loop_start_us = now;
            started = true;
            state = static_cast<uint8_t>(firmware.state());
            firmware.control_loop();
            loop_ticks = (board::timer_ticks() - period.ticks) -
                         (board::slept_ticks() - period.slept);
        }
        const uint32_t next_pulse_us = firmware.service();
        // Sleep until the next loop, the next step pulse, or a byte.
        const uint64_t now64 = board::micros();
        const uint32_t now32 = static_cast<uint32_t>(now64);
        int32_t wait_us = static_cast<int32_t>(loop_start_us + LOOP_US - now32);
        if (next_pulse_us != 0) {
            const int32_t to_pulse = static_cast<int32_t>(next_pulse_us - now32);
            if (to_pulse < wait_us) wait_us = to_pulse;
        }
        if (wait_us > 0) board::sleep_until(now64 + static_cast<uint32_t>(wait_us));
    }
}
