// MEAS MS5803-01BA: PROM CRC-4 (AN520) and the datasheet's integer compensation with the
// second-order temperature terms (as ada_ground/sim/ms5803.py `compensate`), and the
// SPI sequence that reads it through the HAL.
#pragma once

#include <stdint.h>

#include "../hal/hal.h"

namespace ada {

constexpr uint32_t MS5803_ADC_MAX = (1u << 24) - 1;

uint8_t prom_crc4(const uint16_t prom[8]);
// CRC nibble matches and C1..C6 are non-zero
bool prom_valid(const uint16_t prom[8]);

struct Compensated {
  int32_t p_pa;       // 0.01 mbar = 1 Pa
  int32_t temp_cdeg;  // 0.01 degC
};
Compensated ms5803_compensate(uint32_t d1, uint32_t d2, const uint16_t c[8]);

// OSR code added to the convert commands (256: 0 ... 4096: 8), -1 if not an MS5803 OSR
int ms5803_osr_code(int osr);
uint32_t ms5803_conversion_us(int osr);

class Ms5803 {
 public:
  explicit Ms5803(Hal &hal) : hal_(hal) {}
  void reset_and_read_prom();          // reset, then the 8 PROM words
  void convert(int osr, uint32_t *d1, uint32_t *d2);  // D1 then D2, each convert + ADC read
  const uint16_t *prom() const { return prom_; }
  bool prom_ok() const { return prom_ok_; }

 private:
  uint32_t adc_read();
  Hal &hal_;
  uint16_t prom_[8] = {};
  bool prom_ok_ = false;
};

}  // namespace ada
