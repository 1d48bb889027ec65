// The membrane's rack on the emulated board: step pulses move it one step in the
// direction of the DIR pin while the driver is awake (SLEEP high); the end switch
// reads LOW (pressed) at or below step 0, HIGH above. It starts at REST_STEPS, where a
// homed ADA would be (4900 steps above the switch, gamma ~ 0 deg: firmware-facts.md).
#pragma once
#include <stdint.h>

namespace qemu_stub {

class Rack {
public:
    static constexpr int32_t REST_STEPS = 4900;
    static constexpr int32_t MAX_STEPS = 9812;  // 2 x 57.5 deg at 0.01171875 deg a step

    void set_dir(bool high) { dir_high_ = high; }
    void set_sleep(bool high) { awake_ = high; }
    void step_edge(bool high);  // STEP pin level; a rising edge is one step
    bool end_switch_high() const { return position_ > 0; }
    int32_t position() const { return position_; }
    uint32_t steps() const { return steps_; }

private:
    bool dir_high_ = false;
    bool awake_ = false;
    bool step_high_ = false;
    int32_t position_ = REST_STEPS;
    uint32_t steps_ = 0;
};

}  // namespace qemu_stub
