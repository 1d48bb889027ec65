// A host HAL for fuzzing the core (firmware/hal/hal.h): everything in memory, no I/O.
// The serial input is the fuzzer's bytes, handed out a chunk per loop; the output is
// counted and parsed by nobody (a bounded sink with a free space the input can vary);
// EEPROM and the two store slots are arrays the input can pre-fill; the sensor and the
// rack are the emulated board's stubs (firmware/qemu/ms5803_stub.h, rack_stub.h);
// the clock advances only by the loop's own delay_us and by step().
#pragma once
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <zlib.h>

#include "hal.h"
#include "ms5803_stub.h"
#include "rack_stub.h"

namespace ada_fuzz {

class FuzzHal final : public ada::Hal {
public:
    static constexpr uint16_t EEPROM_BYTES = 2048;
    static constexpr uint16_t SLOT_BYTES = 512;

    uint8_t eeprom[EEPROM_BYTES];
    uint8_t slots[2][SLOT_BYTES];
    const uint8_t* rx = nullptr;  // bytes still to be received
    size_t rx_len = 0;
    size_t rx_chunk = 64;  // at most this many per serial_read
    int tx_room = 4096;
    uint64_t tx_bytes = 0;
    uint32_t now_us = 0;
    bool rebooted = false;

    FuzzHal() {
        memset(eeprom, 0xFF, sizeof eeprom);
        memset(slots, 0xFF, sizeof slots);
    }
    void step(uint32_t us) { now_us += us; }

    uint32_t micros() override { return now_us; }
    void delay_us(uint32_t us) override { now_us += us; }
    void spi_select(bool on) override { sensor_.select(on); }
    uint8_t spi_transfer(uint8_t out) override { return sensor_.transfer(out); }
    void stepper_dir(bool up) override { rack_.set_dir(up); }
    void stepper_pulse() override {
        rack_.step_edge(true);
        rack_.step_edge(false);
    }
    void stepper_enable(bool on) override { rack_.set_sleep(on); }
    bool end_switch() override { return !rack_.end_switch_high(); }
    void eeprom_read(uint16_t addr, uint8_t* dst, uint16_t n) override {
        check(addr, n, EEPROM_BYTES);
        memcpy(dst, eeprom + addr, n);
    }
    void eeprom_write(uint16_t addr, const uint8_t* src, uint16_t n) override {
        check(addr, n, EEPROM_BYTES);
        memcpy(eeprom + addr, src, n);
    }
    void store_read(uint8_t slot, uint8_t* dst, uint16_t n) override {
        check(slot, 1, 2);
        check(0, n, SLOT_BYTES);
        memcpy(dst, slots[slot], n);
    }
    bool store_write(uint8_t slot, const uint8_t* src, uint16_t n) override {
        check(slot, 1, 2);
        check(0, n, SLOT_BYTES);
        memset(slots[slot], 0xFF, SLOT_BYTES);
        memcpy(slots[slot], src, n);
        return true;
    }
    int serial_read(uint8_t* dst, int max) override {
        if (max < 0) __builtin_trap();
        size_t n = rx_len < rx_chunk ? rx_len : rx_chunk;
        if (n > static_cast<size_t>(max)) n = static_cast<size_t>(max);
        memcpy(dst, rx, n);
        rx += n;
        rx_len -= n;
        return static_cast<int>(n);
    }
    int serial_write(const uint8_t* src, int n) override {
        // The contract: the core never writes more than serial_tx_free().
        if (n < 0 || n > tx_room) __builtin_trap();
        volatile uint8_t sink = 0;
        for (int i = 0; i < n; ++i) sink ^= src[i];  // ASan checks every byte is readable
        tx_bytes += static_cast<uint64_t>(n);
        return n;
    }
    int serial_tx_free() override { return tx_room; }
    uint32_t crc32(uint32_t crc, const uint8_t* data, uint32_t n) override {
        return static_cast<uint32_t>(::crc32(crc, data, n));
    }
    uint64_t serial_number() override { return 0x0ADAF022ull; }
    void reboot() override { rebooted = true; }

private:
    // A HAL call outside its contract (hal.h) is a finding: stop at once.
    static void check(uint32_t start, uint32_t n, uint32_t limit) {
        if (start + n > limit) __builtin_trap();
    }
    qemu_stub::Ms5803 sensor_;
    qemu_stub::Rack rack_;
};

}  // namespace ada_fuzz
