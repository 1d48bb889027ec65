#include "teensy_hal.h"

#include <Arduino.h>
#include <EEPROM.h>
#include <SPI.h>

#include "crc32_sw.h"
#include "flash_store.h"
#include "ftfl_flash.h"

namespace ada_teensy {

namespace {

constexpr uint16_t EEPROM_BYTES = 2048;

// Each persistent slot is a two-sector flash store of its own (flash_store.h): 4 KB a
// slot, 8 KB at the top of the 256 KB program flash, erased only every few writes.
FtflFlash flash;
FlashStore slot_store[2] = {
    FlashStore(flash, FLASH_STORE_ADDR, FLASH_SECTOR_BYTES),
    FlashStore(flash, FLASH_STORE_ADDR + 2 * FLASH_SECTOR_BYTES, FLASH_SECTOR_BYTES),
};

// The MK20DX256's unique identification registers SIM_UIDMH/ML/L (K20 RM 12.2.20).
volatile const uint32_t* const SIM_UIDMH = reinterpret_cast<volatile const uint32_t*>(0x40048058u);
volatile uint32_t* const SCB_AIRCR = reinterpret_cast<volatile uint32_t*>(0xE000ED0Cu);
constexpr uint32_t AIRCR_SYSRESETREQ = 0x05FA0004u;

}  // namespace

void TeensyHal::begin() {
    pinMode(pins::MS5803_CS, OUTPUT);
    digitalWriteFast(pins::MS5803_CS, HIGH);
    pinMode(pins::STEPPER_DIR, OUTPUT);
    pinMode(pins::STEPPER_STEP, OUTPUT);
    digitalWriteFast(pins::STEPPER_STEP, LOW);
    pinMode(pins::STEPPER_SLEEP, OUTPUT);
    digitalWriteFast(pins::STEPPER_SLEEP, LOW);  // driver off until the core homes
    pinMode(pins::END_SWITCH, INPUT_PULLUP);
    SPI.begin();
    Serial.begin(115200);  // USB: the rate is ignored
}

uint32_t TeensyHal::micros() { return ::micros(); }

void TeensyHal::delay_us(uint32_t us) { delayMicroseconds(us); }

void TeensyHal::spi_select(bool on) {
    if (on) {
        SPI.beginTransaction(SPISettings(MS5803_SPI_HZ, MSBFIRST, SPI_MODE0));
        digitalWriteFast(pins::MS5803_CS, LOW);
    } else {
        digitalWriteFast(pins::MS5803_CS, HIGH);
        SPI.endTransaction();
    }
}

uint8_t TeensyHal::spi_transfer(uint8_t out) { return SPI.transfer(out); }

void TeensyHal::stepper_dir(bool up) { digitalWriteFast(pins::STEPPER_DIR, up ? HIGH : LOW); }

void TeensyHal::stepper_pulse() {
    digitalWriteFast(pins::STEPPER_STEP, HIGH);
    delayMicroseconds(STEP_HALF_US);
    digitalWriteFast(pins::STEPPER_STEP, LOW);
    delayMicroseconds(STEP_HALF_US);
}

void TeensyHal::stepper_enable(bool on) {
    digitalWriteFast(pins::STEPPER_SLEEP, on ? HIGH : LOW);
}

bool TeensyHal::end_switch() { return digitalReadFast(pins::END_SWITCH) == LOW; }

void TeensyHal::eeprom_read(uint16_t addr, uint8_t* dst, uint16_t n) {
    for (uint16_t i = 0; i < n; ++i) {
        uint32_t a = static_cast<uint32_t>(addr) + i;
        dst[i] = a < EEPROM_BYTES ? EEPROM.read(static_cast<int>(a)) : 0xFF;
    }
}

void TeensyHal::eeprom_write(uint16_t addr, const uint8_t* src, uint16_t n) {
    for (uint16_t i = 0; i < n; ++i) {
        uint32_t a = static_cast<uint32_t>(addr) + i;
        if (a < EEPROM_BYTES) EEPROM.update(static_cast<int>(a), src[i]);
    }
}

void TeensyHal::store_read(uint8_t slot, uint8_t* dst, uint16_t n) {
    if (slot > 1) return;
    size_t got = slot_store[slot].load(dst, n);
    // A never-written slot (or one shorter than asked) reads as erased flash; the core
    // checks its CRC.
    for (size_t i = got; i < n; ++i) dst[i] = 0xFF;
}

bool TeensyHal::store_write(uint8_t slot, const uint8_t* src, uint16_t n) {
    return slot <= 1 && slot_store[slot].save(src, n);
}

int TeensyHal::serial_read(uint8_t* dst, int max) {
    int n = 0;
    while (n < max && Serial.available() > 0) {
        int b = Serial.read();
        if (b < 0) break;
        dst[n++] = static_cast<uint8_t>(b);
    }
    return n;
}

int TeensyHal::serial_tx_free() {
    // No host listening (cable out, port closed): bytes are dropped, as on a UART with
    // nothing on its line; the loop never waits for a host.
    if (!Serial) return 64;
    int room = Serial.availableForWrite();
    return room > 0 ? room : 0;
}

int TeensyHal::serial_write(const uint8_t* src, int n) {
    if (n <= 0) return 0;
    if (!Serial) return n;
    int room = serial_tx_free();
    int k = n < room ? n : room;
    if (k == 0) return 0;
    return static_cast<int>(Serial.write(src, static_cast<size_t>(k)));
}

uint32_t TeensyHal::crc32(uint32_t crc, const uint8_t* data, uint32_t n) {
    return ada_board::crc32_sw(crc, data, n);
}

uint64_t TeensyHal::serial_number() {
    return (static_cast<uint64_t>(SIM_UIDMH[1]) << 32) | SIM_UIDMH[2];  // UIDML, UIDL
}

void TeensyHal::reboot() {
    Serial.send_now();
    *SCB_AIRCR = AIRCR_SYSRESETREQ;
    for (;;) {
    }
}

}  // namespace ada_teensy
