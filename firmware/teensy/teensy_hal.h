// ADA's Teensy 3.1 HAL (firmware/hal/hal.h): the pins of firmware-facts.md ("The board
// and its wiring") through the Teensyduino API, the 2 KB EEPROM for the dive log, the
// USB serial link without ever blocking, and the two persistent slots in program flash.
#pragma once
#include <stddef.h>
#include <stdint.h>

#include "hal.h"

namespace ada_teensy {

namespace pins {
constexpr uint8_t MS5803_CS = 10;    // SPI MISO 12 / MOSI 11 / SCK 13: the SPI library's
constexpr uint8_t STEPPER_DIR = 21;  // LOW = counter-clockwise = volume down (sinks)
constexpr uint8_t STEPPER_STEP = 22;
constexpr uint8_t STEPPER_SLEEP = 23;  // HIGH = driver on
constexpr uint8_t END_SWITCH = 17;     // pull-up: HIGH free, LOW rack at the end (step 0)
}  // namespace pins

constexpr uint32_t MS5803_SPI_HZ = 4000000;  // SPI mode 0, MSB first
constexpr uint32_t STEP_HALF_US = 2;         // STEP high, then low, 2 us each (hal.h)

class TeensyHal final : public ada::Hal {
public:
    void begin();  // pins, SPI, USB serial: call once from setup()

    uint32_t micros() override;
    void delay_us(uint32_t us) override;
    void spi_select(bool on) override;
    uint8_t spi_transfer(uint8_t out) override;
    void stepper_dir(bool up) override;
    void stepper_pulse() override;
    void stepper_enable(bool on) override;
    bool end_switch() override;
    void eeprom_read(uint16_t addr, uint8_t* dst, uint16_t n) override;
    void eeprom_write(uint16_t addr, const uint8_t* src, uint16_t n) override;
    void store_read(uint8_t slot, uint8_t* dst, uint16_t n) override;
    bool store_write(uint8_t slot, const uint8_t* src, uint16_t n) override;
    int serial_read(uint8_t* dst, int max) override;
    int serial_write(const uint8_t* src, int n) override;
    int serial_tx_free() override;
    uint32_t crc32(uint32_t crc, const uint8_t* data, uint32_t n) override;
    uint64_t serial_number() override;
    void reboot() override;
};

}  // namespace ada_teensy
