// ADA firmware: the one interface between the portable core and a board.
//
// The core (firmware/core) calls only what is declared here; a board implements it:
// firmware/sitl/sitl.cpp (the host, for software-in-the-loop) and the Teensy 3.1 HAL.
// The core is single-threaded: it calls the HAL from its loop only, never from an
// interrupt, and no call may re-enter the core. Every call returns promptly; the only
// call allowed to wait is delay_us. Units are in the names.
//
// CONTRACT, call by call (a board that breaks one breaks the core):
//
//   micros()            free-running microseconds since power-on; wraps at 2^32 (~71 min);
//                       the core handles the wrap. Must never go backwards otherwise.
//   link_micros()       the clock the link runs on, 64-bit microseconds, monotonic: the
//                       heartbeat, the telemetry rate and the signing clock follow it.
//                       A board has one clock (the default: micros(), extended past its
//                       wrap); the SITL gives the port's wall clock, so an agent sped up
//                       in simulation neither floods the wire nor runs its signing clock
//                       ahead of the ground's.
//   delay_us(us)        busy-wait `us` microseconds (the MS5803 conversion and reset times:
//                       at most 9040 us per call). The SITL returns at once (its clock
//                       is stepped by the simulator).
//   spi_select(on)      MS5803 chip select: on = CS low (pin 10). SPI mode 0, MSB first, 4 MHz.
//   spi_transfer(b)     one full-duplex byte while selected; returns the byte read.
//                       The core sends a whole MS5803 command per selection:
//                       0x1E reset | 0xA0+2i PROM word i (2 bytes follow) |
//                       0x40/0x50 + OSR code convert D1/D2 | 0x00 ADC read (3 bytes follow).
//   stepper_dir(up)     DIR pin 21: up = HIGH = clockwise = volume up; set before pulses.
//   stepper_pulse()     one STEP pulse on pin 22 (high then low, >= 2 us each). The core
//                       spaces pulses itself (at most ACT_STEP_RATE per second).
//   stepper_enable(on)  SLEEP pin 23: on = HIGH = driver powered.
//   end_switch()        true when the rack is at its end (pin 17 LOW, input with pull-up);
//                       read before and after each downward pulse.
//   eeprom_read(a,p,n)  n bytes from EEPROM address a (0 <= a, a + n <= EEPROM_BYTES = 2048).
//   eeprom_write(a,p,n) n bytes to EEPROM address a; persistent once it returns; may skip
//                       bytes that already hold the value. The core writes at most 2048
//                       bytes at dive start and at the end of a v1 dive, else <= 18 bytes
//                       per 40 Hz loop.
//   store_read(s,p,n)   n bytes of persistent slot s (0 or 1), n <= STORE_SLOT_BYTES (512).
//                       A never-written slot reads as anything: the core checks a CRC.
//   store_write(s,p,n)  replace slot s by n bytes (the board erases as it needs); returns
//                       false on failure. The core only ever writes the slot it is not
//                       using, so a write torn by a reset loses the newest change only.
//                       Parameters and the signing state live here (the EEPROM is all log):
//                       the persistent area is 2 x 512 bytes.
//   serial_read(p,max)  non-blocking: bytes received since the last call, at most max;
//                       returns the count (0 when none). The board buffers bytes in between
//                       (>= 256 bytes: the core drains it at least every 25 ms).
//   serial_write(p,n)   non-blocking: queues at most serial_tx_free() bytes, returns how many
//                       it took. The core never writes more than serial_tx_free().
//   serial_tx_free()    bytes serial_write would take now.
//   crc32(crc,p,n)      zlib's crc32(): CRC-32/IEEE, reflected, init and final xor 0xFFFFFFFF,
//                       continuing from `crc` (0 to start). The SITL uses zlib; a board may
//                       use its CRC unit.
//   serial_number()     a number unique to the board (AUTOPILOT_VERSION.uid).
//   reboot()            restart the MCU (RAM lost, EEPROM and store kept). The core calls it
//                       only once its outgoing bytes are in the serial buffer.
#pragma once

#include <stddef.h>
#include <stdint.h>

namespace ada {

class Hal {
 public:
  virtual uint32_t micros() = 0;
  virtual uint64_t link_micros() {
    const uint32_t now = micros();
    if (now < link_last_) link_hi_ += 1ULL << 32;
    link_last_ = now;
    return link_hi_ | now;
  }
  virtual void delay_us(uint32_t us) = 0;

  virtual void spi_select(bool on) = 0;
  virtual uint8_t spi_transfer(uint8_t out) = 0;

  virtual void stepper_dir(bool up) = 0;
  virtual void stepper_pulse() = 0;
  virtual void stepper_enable(bool on) = 0;
  virtual bool end_switch() = 0;

  virtual void eeprom_read(uint16_t addr, uint8_t *dst, uint16_t n) = 0;
  virtual void eeprom_write(uint16_t addr, const uint8_t *src, uint16_t n) = 0;

  virtual void store_read(uint8_t slot, uint8_t *dst, uint16_t n) = 0;
  virtual bool store_write(uint8_t slot, const uint8_t *src, uint16_t n) = 0;

  virtual int serial_read(uint8_t *dst, int max) = 0;
  virtual int serial_write(const uint8_t *src, int n) = 0;
  virtual int serial_tx_free() = 0;

  virtual uint32_t crc32(uint32_t crc, const uint8_t *data, uint32_t n) = 0;
  virtual uint64_t serial_number() = 0;
  virtual void reboot() = 0;

 protected:
  ~Hal() = default;  // never deleted through the interface (no heap)

 private:
  uint64_t link_hi_ = 0;
  uint32_t link_last_ = 0;
};

}  // namespace ada
