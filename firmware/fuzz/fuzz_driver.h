// Runs the whole firmware core on one fuzz input: a fresh FuzzHal and Firmware (static
// storage, rebuilt in place, no heap), boot, then 40 Hz loops with service() between
// while the input's serial bytes last, and two loops more. With `dive`, the firmware
// then dives (arm and start by command, a 1 s dive with the motor at 25 000 steps/s
// unless the input's bytes changed the parameters; aborted after DIVE_LOOPS) and the
// input's bytes arrive once more: the parameters the input set reach the control law,
// the logs are written and the log server serves a real dive to the input's requests.
#pragma once
#include <new>

#include "firmware.h"
#include "common/mavlink.h"  // after firmware.h (mav.h configures the library)
#include "fuzz_hal.h"

namespace ada_fuzz {

constexpr int DIVE_LOOPS = 200;     // then abort
constexpr int SURFACE_LOOPS = 200;  // at most, to reach SURFACED

inline const float* fast_dive_params() {
    static float v[ada::facts::N_PARAMS];
    for (int i = 0; i < ada::facts::N_PARAMS; ++i) v[i] = ada::facts::PARAMS[i].def;
    v[ada::facts::P_DIVE_DURATION] = 1.0f;
    v[ada::facts::P_ACT_STEP_RATE] = 25000.0f;
    return v;
}

inline void one_loop(ada::Firmware& fw, FuzzHal& hal) {
    fw.control_loop();
    for (int i = 0; i < 8; ++i) {
        fw.service();
        hal.step(ada::LOOP_US / 8);
    }
}

inline void feed(ada::Firmware& fw, FuzzHal& hal, const uint8_t* serial, size_t serial_len) {
    hal.rx = serial;
    hal.rx_len = serial_len;
    int tail = 2;
    while (tail > 0 && !hal.rebooted) {
        one_loop(fw, hal);
        if (hal.rx_len == 0) --tail;
    }
}

inline void run_firmware(FuzzHal& hal, bool personality_2017, const uint8_t* serial,
                         size_t serial_len, bool dive = false) {
    alignas(ada::Firmware) static unsigned char storage[sizeof(ada::Firmware)];
    ada::Firmware* fw = new (storage) ada::Firmware(hal);
    ada::FwConfig cfg;
    cfg.personality = personality_2017 ? ada::PERS_AFFL_2017 : ada::PERS_PAPER;
    if (dive) cfg.factory = fast_dive_params();
    fw->boot(cfg);
    feed(*fw, hal, serial, serial_len);
    if (dive && !hal.rebooted) {
        char why[64];
        int after = 0;
        fw->command(MAV_CMD_COMPONENT_ARM_DISARM, 1.0f, why, &after);
        fw->command(MAV_CMD_MISSION_START, 0.0f, why, &after);
        for (int k = 0; k < DIVE_LOOPS + SURFACE_LOOPS && !hal.rebooted; ++k) {
            if (fw->state() == ada::SURFACED || fw->state() == ada::IDLE) break;
            if (k == DIVE_LOOPS) fw->command(MAV_CMD_NAV_RETURN_TO_LAUNCH, 0.0f, why, &after);
            one_loop(*fw, hal);
        }
        if (!hal.rebooted) feed(*fw, hal, serial, serial_len);
    }
    fw->~Firmware();
}

}  // namespace ada_fuzz
