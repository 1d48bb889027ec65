#include "ms5803.h"

namespace ada {

uint8_t prom_crc4(const uint16_t prom[8]) {
  // AN520: CRC-4 over the 16 bytes of the PROM, word 7's low byte taken as 0
  uint16_t words[8];
  for (int i = 0; i < 8; ++i) words[i] = prom[i];
  words[7] &= 0xFF00;
  uint32_t rem = 0;
  for (int i = 0; i < 16; ++i) {
    const uint16_t w = words[i >> 1];
    rem ^= (i & 1) ? (w & 0x00FF) : (w >> 8);
    for (int b = 0; b < 8; ++b) {
      rem = (rem & 0x8000) ? ((rem << 1) ^ 0x3000) : (rem << 1);
      rem &= 0xFFFF;
    }
  }
  return static_cast<uint8_t>((rem >> 12) & 0xF);
}

bool prom_valid(const uint16_t prom[8]) {
  for (int i = 1; i <= 6; ++i)
    if (prom[i] == 0) return false;
  return (prom[7] & 0xF) == prom_crc4(prom);
}

// Every division by a power of two is an arithmetic right shift (floor), as in the
// datasheet and ada_ground/sim/ms5803.py.
Compensated ms5803_compensate(uint32_t d1, uint32_t d2, const uint16_t c[8]) {
  const int64_t dt = static_cast<int64_t>(d2) - (static_cast<int64_t>(c[5]) << 8);
  int64_t temp = 2000 + ((dt * c[6]) >> 23);
  int64_t off = (static_cast<int64_t>(c[2]) << 16) + ((static_cast<int64_t>(c[4]) * dt) >> 7);
  int64_t sens = (static_cast<int64_t>(c[1]) << 15) + ((static_cast<int64_t>(c[3]) * dt) >> 8);
  int64_t t2 = 0, off2 = 0, sens2 = 0;
  if (temp < 2000) {
    const int64_t d = (temp - 2000) * (temp - 2000);
    t2 = (dt * dt) >> 31;
    off2 = 3 * d;
    sens2 = (7 * d) >> 3;
  }
  if (temp < -1500) sens2 += 2 * (temp + 1500) * (temp + 1500);
  if (temp > 4500) sens2 -= ((temp - 4500) * (temp - 4500)) >> 3;
  temp -= t2;
  off -= off2;
  sens -= sens2;
  const int64_t p = (((static_cast<int64_t>(d1) * sens) >> 21) - off) >> 15;
  return {static_cast<int32_t>(p), static_cast<int32_t>(temp)};
}

int ms5803_osr_code(int osr) {
  switch (osr) {
    case 256: return 0x00;
    case 512: return 0x02;
    case 1024: return 0x04;
    case 2048: return 0x06;
    case 4096: return 0x08;
    default: return -1;
  }
}

uint32_t ms5803_conversion_us(int osr) {
  switch (osr) {  // datasheet maximum conversion times
    case 256: return 600;
    case 512: return 1170;
    case 1024: return 2280;
    case 2048: return 4540;
    default: return 9040;
  }
}

void Ms5803::reset_and_read_prom() {
  hal_.spi_select(true);
  hal_.spi_transfer(0x1E);
  hal_.spi_select(false);
  hal_.delay_us(2800);
  for (int i = 0; i < 8; ++i) {
    hal_.spi_select(true);
    hal_.spi_transfer(static_cast<uint8_t>(0xA0 + 2 * i));
    const uint16_t hi = hal_.spi_transfer(0);
    const uint16_t lo = hal_.spi_transfer(0);
    hal_.spi_select(false);
    prom_[i] = static_cast<uint16_t>((hi << 8) | lo);
  }
  prom_ok_ = prom_valid(prom_);
}

uint32_t Ms5803::adc_read() {
  hal_.spi_select(true);
  hal_.spi_transfer(0x00);
  uint32_t v = hal_.spi_transfer(0);
  v = (v << 8) | hal_.spi_transfer(0);
  v = (v << 8) | hal_.spi_transfer(0);
  hal_.spi_select(false);
  return v;
}

void Ms5803::convert(int osr, uint32_t *d1, uint32_t *d2) {
  const int code = ms5803_osr_code(osr) < 0 ? 0x08 : ms5803_osr_code(osr);
  const uint8_t cmds[2] = {static_cast<uint8_t>(0x40 + code), static_cast<uint8_t>(0x50 + code)};
  uint32_t *out[2] = {d1, d2};
  for (int i = 0; i < 2; ++i) {
    hal_.spi_select(true);
    hal_.spi_transfer(cmds[i]);
    hal_.spi_select(false);
    hal_.delay_us(ms5803_conversion_us(osr));
    *out[i] = adc_read();
  }
}

}  // namespace ada
