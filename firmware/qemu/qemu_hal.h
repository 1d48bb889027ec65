// ADA's HAL (firmware/hal/hal.h) on the emulated board: the link on UART0 (TCP), the
// clock from timer 0, a fixed-pressure MS5803 and a stepper rack stub (ms5803_stub.h,
// rack_stub.h), and the EEPROM and the two persistent slots in RAM that survives the
// firmware's reboot (not a power cycle: a new QEMU process starts erased).
#pragma once
#include <stdint.h>

#include "hal.h"
#include "ms5803_stub.h"
#include "rack_stub.h"

namespace qemu_stub {

class QemuHal final : public ada::Hal {
public:
    void begin();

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

    const Rack& rack() const { return rack_; }
    // Timer ticks spent in delay_us (and so in stepper_pulse) since boot, asleep but for
    // the handlers of bytes that came meanwhile; the Teensy spins through the same time.
    uint64_t delay_ticks() const { return delay_ticks_; }
    const Ms5803& sensor() const { return sensor_; }

private:
    Ms5803 sensor_;
    Rack rack_;
    uint64_t delay_ticks_ = 0;
};

}  // namespace qemu_stub
