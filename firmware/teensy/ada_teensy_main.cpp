// setup() and loop() of ADA's Teensy sketch: one Teensy HAL, one firmware core.
// Teensyduino's main() calls setup() once and loop() forever; the core's poll() runs
// the 40 Hz control loop when it is due and serves the link and the stepper between.
#include <Arduino.h>

#include "firmware.h"
#include "teensy_hal.h"

namespace {
ada_teensy::TeensyHal hal;
ada::Firmware firmware(hal);
}  // namespace

void setup() {
    hal.begin();
    ada::FwConfig cfg;
    cfg.uid = hal.serial_number();
    firmware.boot(cfg);
}

void loop() { firmware.poll(); }
