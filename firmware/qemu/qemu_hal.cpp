#include "qemu_hal.h"

#include <string.h>

#include "board.h"
#include "console.h"
#include "crc32_sw.h"
#include "mps2_an386.h"

namespace qemu_stub {

namespace {

constexpr uint16_t EEPROM_BYTES = 2048;
constexpr uint16_t SLOT_BYTES = 512;
constexpr uint32_t NOINIT_MAGIC = 0xADA0E386u;

struct Persistent {
    uint32_t magic;
    uint8_t eeprom[EEPROM_BYTES];
    uint8_t slots[2][SLOT_BYTES];
};
__attribute__((section(".noinit"))) Persistent persistent;

}  // namespace

void QemuHal::begin() {
    if (persistent.magic != NOINIT_MAGIC) {  // power-on: erased EEPROM and flash
        memset(persistent.eeprom, 0xFF, sizeof persistent.eeprom);
        memset(persistent.slots, 0xFF, sizeof persistent.slots);
        persistent.magic = NOINIT_MAGIC;
        console::write("ADA-QEMU: cold boot, EEPROM and store erased\n");
    } else {
        console::write("ADA-QEMU: warm boot, EEPROM and store kept\n");
    }
}

uint32_t QemuHal::micros() { return static_cast<uint32_t>(board::micros()); }

void QemuHal::delay_us(uint32_t us) {
    // Asleep, not spinning: on the Teensy the CPU spins through the wait, but that is
    // time, not work; counted apart (delay_ticks), it is not counted as instructions,
    // and under QEMU's icount a spin of the MS5803's 18 ms a loop would run the board
    // many times slower than real time.
    const uint64_t start = board::timer_ticks();
    const uint64_t end = start + static_cast<uint64_t>(us) * (mps2::SYSCLK_HZ / 1000000u);
    uint64_t now = start;
    while (now < end) {
        board::sleep_until_ticks(end, false);  // a byte's interrupt wakes it early
        now = board::timer_ticks();
    }
    delay_ticks_ += now - start;
}

void QemuHal::stepper_pulse() {
    rack_.step_edge(true);
    delay_us(2);  // >= 2 us high, then low (hal.h), as the Teensy HAL does
    rack_.step_edge(false);
    delay_us(2);
}

void QemuHal::spi_select(bool on) { sensor_.select(on); }

uint8_t QemuHal::spi_transfer(uint8_t out) { return sensor_.transfer(out); }

void QemuHal::stepper_dir(bool up) { rack_.set_dir(up); }

void QemuHal::stepper_enable(bool on) { rack_.set_sleep(on); }

bool QemuHal::end_switch() { return !rack_.end_switch_high(); }

void QemuHal::eeprom_read(uint16_t addr, uint8_t* dst, uint16_t n) {
    for (uint16_t i = 0; i < n; ++i) {
        uint32_t a = static_cast<uint32_t>(addr) + i;
        dst[i] = a < EEPROM_BYTES ? persistent.eeprom[a] : 0xFF;
    }
}

void QemuHal::eeprom_write(uint16_t addr, const uint8_t* src, uint16_t n) {
    for (uint16_t i = 0; i < n; ++i) {
        uint32_t a = static_cast<uint32_t>(addr) + i;
        if (a < EEPROM_BYTES) persistent.eeprom[a] = src[i];
    }
}

void QemuHal::store_read(uint8_t slot, uint8_t* dst, uint16_t n) {
    if (slot > 1) return;
    for (uint16_t i = 0; i < n; ++i) dst[i] = i < SLOT_BYTES ? persistent.slots[slot][i] : 0xFF;
}

bool QemuHal::store_write(uint8_t slot, const uint8_t* src, uint16_t n) {
    if (slot > 1 || n > SLOT_BYTES) return false;
    memset(persistent.slots[slot], 0xFF, SLOT_BYTES);
    memcpy(persistent.slots[slot], src, n);
    return true;
}

int QemuHal::serial_read(uint8_t* dst, int max) {
    return max <= 0 ? 0 : static_cast<int>(board::serial_read(dst, static_cast<size_t>(max)));
}

int QemuHal::serial_write(const uint8_t* src, int n) {
    return n <= 0 ? 0 : static_cast<int>(board::serial_write(src, static_cast<size_t>(n)));
}

int QemuHal::serial_tx_free() { return static_cast<int>(board::serial_tx_free()); }

uint32_t QemuHal::crc32(uint32_t crc, const uint8_t* data, uint32_t n) {
    return ada_board::crc32_sw(crc, data, n);
}

uint64_t QemuHal::serial_number() { return 0x0ADA0E3860000001ull; }

void QemuHal::reboot() {
    console::write("ADA-QEMU: reboot\n");
    *mps2::SCB_AIRCR = 0x05FA0004u;  // SYSRESETREQ
    for (;;) {
    }
}

}  // namespace qemu_stub
