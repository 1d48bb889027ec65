#include "stepper.h"

#include "config.h"

namespace ada {

void Stepper::boot(int32_t count) {
  count_ = count;
  left_ = 0;
  done_ = 0;
  down_pulses_ = 0;
  enabled_ = true;  // forces the first enable(false) through to the pin
  enable(false);
}

void Stepper::enable(bool on) {
  if (on != enabled_) hal_.stepper_enable(on);
  enabled_ = on;
}

void Stepper::plan(int32_t steps, uint32_t now_us, uint32_t end_us, uint32_t min_spacing_us) {
  up_ = steps > 0;
  left_ = steps > 0 ? steps : -steps;
  done_ = 0;
  start_us_ = now_us;
  const int32_t room = static_cast<int32_t>(end_us - now_us);
  const uint32_t span = room > 0 ? static_cast<uint32_t>(room) : 0;
  spacing_us_ = left_ ? span / static_cast<uint32_t>(left_) : 0;
  if (spacing_us_ < min_spacing_us) spacing_us_ = min_spacing_us;
  if (left_) {
    enable(true);
    hal_.stepper_dir(up_);
  }
}

bool Stepper::service(uint32_t now_us) {
  if (left_ <= 0) return false;
  while (left_ > 0 && static_cast<int32_t>(now_us - next_due_us()) >= 0) {
    if (!up_ && hal_.end_switch()) {
      count_ = 0;
      left_ = 0;
      break;
    }
    hal_.stepper_pulse();
    ++done_;
    --left_;
    if (up_) {
      ++count_;
    } else {
      ++down_pulses_;
      if (--count_ < 0) count_ = 0;
      if (hal_.end_switch()) {
        count_ = 0;
        left_ = 0;
      }
    }
  }
  return left_ == 0;
}

}  // namespace ada
