// The stepper: counter, end switch, and the pulses of one loop spread over its 25 ms.
//
// A loop plans a signed number of steps (ada_ground/control/stepping.py decides how many);
// service() emits them evenly over what is left of the loop period, never closer than the
// motor's rate allows: steps that do not fit before the next loop are dropped there (the
// counter counts only the pulses made, so it stays true; on the SITL's host, where the
// sensor read and the law take no time, every planned step fits). Going down, the end switch is read
// before and after every pulse: once it is closed the counter is 0 and the rest of the
// train is dropped (ada_ground/sim/actuator.py `move`). Going up, a rack at its mechanical
// stop loses the steps and the counter goes on, as on the real gear.
#pragma once

#include <stdint.h>

#include "../hal/hal.h"

namespace ada {

class Stepper {
 public:
  explicit Stepper(Hal &hal) : hal_(hal) {}
  void boot(int32_t count);
  // `steps` from `now_us`, spread up to `end_us`, at least `min_spacing_us` apart
  void plan(int32_t steps, uint32_t now_us, uint32_t end_us = 0, uint32_t min_spacing_us = 0);
  // Emit the pulses due by now; true once, when the planned train is over.
  bool service(uint32_t now_us);
  bool busy() const { return left_ > 0; }
  uint32_t next_due_us() const { return start_us_ + done_ * spacing_us_; }
  int32_t count() const { return count_; }
  void zero() { count_ = 0; }
  uint32_t down_pulses() const { return down_pulses_; }  // since the last reset_down_pulses
  void reset_down_pulses() { down_pulses_ = 0; }
  void enable(bool on);

 private:
  Hal &hal_;
  int32_t count_ = 0;
  int32_t left_ = 0;
  uint32_t done_ = 0;
  bool up_ = true;
  uint32_t start_us_ = 0, spacing_us_ = 0;
  uint32_t down_pulses_ = 0;
  bool enabled_ = false;
};

}  // namespace ada
