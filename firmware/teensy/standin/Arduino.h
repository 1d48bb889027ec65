// STAND-IN, NOT TEENSYDUINO. Declarations only of the few Teensyduino (Arduino core for
// Teensy 3.x) functions and objects that ADA's Teensy HAL calls, with the same names and
// signatures, so the HAL compiles and its size can be measured on a machine without
// Teensyduino. Nothing here is implemented; an ARM link against it leaves these symbols
// unresolved (ada_ground/sitl/armbuild.py links with --unresolved-symbols=ignore-all and
// adds an estimate for the real libraries, see docs/firmware.md "Size on the Teensy 3.1").
// Building with the Arduino IDE or arduino-cli uses Teensyduino's real headers instead:
// this folder is never on their include path.
#pragma once
#include <stddef.h>
#include <stdint.h>

#define ADA_ARDUINO_STANDIN 1

constexpr uint8_t LOW = 0;
constexpr uint8_t HIGH = 1;
constexpr uint8_t INPUT = 0;
constexpr uint8_t OUTPUT = 1;
constexpr uint8_t INPUT_PULLUP = 2;

// The sketch's entry points: C linkage, as Teensyduino declares them (wiring.h).
extern "C" void setup(void);
extern "C" void loop(void);

void pinMode(uint8_t pin, uint8_t mode);
void digitalWriteFast(uint8_t pin, uint8_t value);
uint8_t digitalReadFast(uint8_t pin);
uint32_t micros();
uint32_t millis();
void delayMicroseconds(uint32_t usec);

// USB serial (usb_serial_class): the baud rate given to begin() is ignored on USB.
class usb_serial_class {
public:
    void begin(long baud);
    int available();
    int read();
    int availableForWrite();
    size_t write(const uint8_t* buffer, size_t size);
    void send_now();
    explicit operator bool();
};
extern usb_serial_class Serial;
