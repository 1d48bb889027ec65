#include "rack_stub.h"

namespace qemu_stub {

void Rack::step_edge(bool high) {
    if (high && !step_high_ && awake_) {
        // DIR HIGH = clockwise = volume up (the rack moves away from the end switch).
        if (dir_high_) {
            if (position_ < MAX_STEPS) ++position_;
        } else if (position_ > 0) {
            --position_;  // the end switch stops the rack mechanically at 0
        }
        ++steps_;
    }
    step_high_ = high;
}

}  // namespace qemu_stub
