// STAND-IN, NOT TEENSYDUINO: declarations only of Teensyduino's EEPROM library as ADA's
// HAL uses it (see standin/Arduino.h). On the Teensy 3.1 it is the MK20DX256's 2 KB
// FlexRAM EEPROM, backed by the 32 KB FlexNVM.
#pragma once
#include <stdint.h>

class EEPROMClass {
public:
    uint8_t read(int index);
    void update(int index, uint8_t value);  // writes only when the byte differs
    uint16_t length();
};
extern EEPROMClass EEPROM;
