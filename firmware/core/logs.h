// What the firmware stores of a dive (firmware_protocol/SPEC.md "Log formats"):
//
//   log 1, EEPROM  paper: v2 (layout 1), written record by record: at the dive start the
//                  header (count 0) and a zeroed body, then each record, its count and the
//                  CRC-32, so a reset mid-dive keeps every record that was logged (a record
//                  torn by the reset is repaired at boot, see Logs::boot).
//                  ada-affl-2017: v1, as the published sketch: the records are kept in RAM
//                  and written once, front to back, when the dive ends (0xFF after them).
//   log 2, RAM     the 40 Hz (z, gamma) samples, float32 (layout 1), with header and CRC;
//                  lost at a reboot.
#pragma once

#include <stdint.h>

#include "../hal/hal.h"
#include "config.h"
#include "control.h"
#include "params.h"

namespace ada {

struct LoopRecord {
  float z_m, zdot_m_s, alpha_cmd_deg, sigma_m_s2, d_hat_n_s;
  int32_t count;  // the step counter after the loop's steps (gamma = count * 3/256 - 57.5)
};

// First 8 bytes of SHA-256 over the snapshot (firmware_protocol/_layout.py param_hash).
void param_hash(const Params &p, uint8_t out[8]);

class Logs {
 public:
  explicit Logs(Hal &hal) : hal_(hal) {}
  void boot();
  void begin(Personality pers, const Params &p, uint32_t start_ms);
  void add(const LoopRecord &r);  // one dive loop, in order
  void end();
  void erase();
  // served images: 0 = no such log (never dived, erased, or the RAM log after a reboot)
  uint32_t size(int log_id);
  void read(int log_id, uint32_t ofs, uint8_t *dst, uint32_t n);
  int n_loops() const { return n_; }

 private:
  uint32_t v2_crc();
  void v2_seal(uint16_t count);
  void ram_header(uint8_t h[32]);

  Hal &hal_;
  Personality pers_ = PERS_PAPER;
  int decimation_ = 20;
  int n_ = 0;             // loops logged this dive
  int n_records_ = 0;     // EEPROM records
  bool ram_valid_ = false;
  bool diving_ = false;
  uint32_t start_ms_ = 0;
  uint8_t hash_[8] = {};
  uint32_t ram_crc_ = 0;
  float ram_z_[RAMLOG_CAPACITY];
  uint16_t ram_count_[RAMLOG_CAPACITY];
  float v1_zdot_[V1_RECORDS];
  float v1_alpha_[V1_RECORDS];
};

}  // namespace ada
