// ADA's firmware for the Teensy 3.1/3.2 (docs/firmware.md, "The board: building and
// flashing"). Everything is in the other files of this sketch folder: setup() and loop()
// are in ada_teensy_main.cpp, the board's HAL in teensy_hal.cpp, the portable core in
// the core's files copied beside them by `python -m ada_ground.sitl.teensy OUT_DIR`.
