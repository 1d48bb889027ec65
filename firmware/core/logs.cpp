#include "logs.h"

#include <math.h>
#include <string.h>

#define MAVLINK_HELPER static inline
#include "mavlink_sha256.h"  // the SHA-256 the generated MAVLink library ships

namespace ada {

using namespace facts;

static void put_u16(uint8_t *p, uint16_t v) { p[0] = v & 0xFF; p[1] = v >> 8; }
static void put_u32(uint8_t *p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = (v >> (8 * i)) & 0xFF;
}
static void put_f32(uint8_t *p, float f) {
  uint32_t v;
  memcpy(&v, &f, 4);
  put_u32(p, v);
}

void param_hash(const Params &p, uint8_t out[8]) {
  // names in sorted order, each NUL-padded to 16 bytes, then the float32 value (LE)
  int order[N_PARAMS];
  for (int i = 0; i < N_PARAMS; ++i) order[i] = i;
  for (int i = 1; i < N_PARAMS; ++i) {  // insertion sort: 28 names
    const int k = order[i];
    int j = i - 1;
    while (j >= 0 && strcmp(PARAMS[order[j]].name, PARAMS[k].name) > 0) {
      order[j + 1] = order[j];
      --j;
    }
    order[j + 1] = k;
  }
  mavlink_sha256_ctx ctx;
  mavlink_sha256_init(&ctx);
  for (int i = 0; i < N_PARAMS; ++i) {
    uint8_t chunk[20] = {};
    memcpy(chunk, PARAMS[order[i]].name, strlen(PARAMS[order[i]].name));
    put_f32(chunk + 16, p[order[i]]);
    mavlink_sha256_update(&ctx, chunk, sizeof chunk);
  }
  uint8_t first6[6];
  mavlink_sha256_final_48(&ctx, first6);  // leaves the digest's first words in ctx.counter
  for (int w = 0; w < 2; ++w)
    for (int b = 0; b < 4; ++b) out[4 * w + b] = (ctx.counter[w] >> (24 - 8 * b)) & 0xFF;
}

// --- EEPROM v2 ------------------------------------------------------------------------------
constexpr int V2_FIELDS = 6;
constexpr int V2_RECORD = 2 * V2_FIELDS;

uint32_t Logs::v2_crc() {
  uint8_t buf[64];
  uint32_t crc = 0;
  for (int a = 0; a < EEPROM_BYTES; a += 64) {
    hal_.eeprom_read(static_cast<uint16_t>(a), buf, 64);
    if (a == 0) {
      crc = hal_.crc32(crc, buf, V2_CRC_OFFSET);
      crc = hal_.crc32(crc, buf + V2_CRC_OFFSET + 4, 64 - V2_CRC_OFFSET - 4);
    } else {
      crc = hal_.crc32(crc, buf, 64);
    }
  }
  return crc;
}

void Logs::v2_seal(uint16_t count) {
  uint8_t b[4];
  put_u16(b, count);
  hal_.eeprom_write(10, b, 2);
  put_u32(b, v2_crc());
  hal_.eeprom_write(V2_CRC_OFFSET, b, 4);
}

static int16_t quantise(float value, int field) {
  // round(value / LSB) with the LSB m * 10^e computed as eeprom_v2.lsb_value does
  if (!(value == value)) return -32768;
  const double m = V2_MANTISSA[field];
  const int e = V2_EXPONENT[field];
  double lsb = m;
  if (e < 0) {
    double p = 1.0;
    for (int i = 0; i < -e; ++i) p *= 10.0;
    lsb = m / p;
  } else {
    for (int i = 0; i < e; ++i) lsb *= 10.0;
  }
  double q = nearbyint(static_cast<double>(value) / lsb);  // half to even, as numpy.rint
  if (q > 32767.0) q = 32767.0;  // the simulated agent encodes with clip=True
  if (q < -32767.0) q = -32767.0;
  return static_cast<int16_t>(q);
}

// --- dive -------------------------------------------------------------------------------
void Logs::boot() {
  ram_valid_ = false;
  diving_ = false;
  n_ = 0;
  // A reset between a v2 record and its CRC leaves a good image with a stale CRC: the
  // records before are intact. Count the torn record in if its slot is written, reseal.
  uint8_t h[V2_HEADER_SIZE];
  hal_.eeprom_read(0, h, sizeof h);
  if (memcmp(h, "ADA2", 4) != 0 || h[4] != 2 || h[5] != 1) return;
  uint32_t stored = 0;
  for (int i = 0; i < 4; ++i) stored |= static_cast<uint32_t>(h[V2_CRC_OFFSET + i]) << (8 * i);
  if (stored == v2_crc()) return;
  uint16_t count = static_cast<uint16_t>(h[10] | (h[11] << 8));
  if (count < V2_CAPACITY_LAYOUT1) {
    uint8_t rec[V2_RECORD];
    hal_.eeprom_read(static_cast<uint16_t>(V2_HEADER_SIZE + count * V2_RECORD), rec, V2_RECORD);
    bool written = false;
    for (uint8_t byte : rec) written |= byte != 0;
    if (written) ++count;
  }
  if (count > V2_CAPACITY_LAYOUT1) count = V2_CAPACITY_LAYOUT1;
  v2_seal(count);
}

void Logs::begin(Personality pers, const Params &p, uint32_t start_ms) {
  pers_ = pers;
  decimation_ = p.log_decimation();
  n_ = 0;
  n_records_ = 0;
  ram_valid_ = false;
  diving_ = true;
  start_ms_ = start_ms;
  param_hash(p, hash_);
  if (pers_ != PERS_PAPER) return;  // v1 is written when the dive ends
  uint8_t h[V2_HEADER_SIZE] = {};
  memcpy(h, "ADA2", 4);
  h[4] = 2;
  h[5] = 1;
  put_u16(h + 6, V2_HEADER_SIZE);
  put_u16(h + 8, static_cast<uint16_t>(decimation_ * 25));
  put_u32(h + 16, start_ms);
  memcpy(h + 20, hash_, 8);
  for (int i = 0; i < V2_FIELDS; ++i) {
    put_u16(h + 28 + 2 * i, V2_MANTISSA[i]);
    h[40 + i] = static_cast<uint8_t>(V2_EXPONENT[i]);
  }
  h[46] = static_cast<uint8_t>(p.as_int(P_CTRL_KIND));
  h[47] = static_cast<uint8_t>(p.as_int(P_PROF_KIND));
  hal_.eeprom_write(0, h, sizeof h);
  uint8_t zeros[64] = {};
  for (int a = V2_HEADER_SIZE; a < EEPROM_BYTES; a += 64)
    hal_.eeprom_write(static_cast<uint16_t>(a), zeros, 64);
  v2_seal(0);
}

void Logs::add(const LoopRecord &r) {
  if (!diving_ || n_ >= RAMLOG_CAPACITY) return;
  ram_z_[n_] = r.z_m;
  ram_count_[n_] = static_cast<uint16_t>(r.count);
  if (n_ % decimation_ == 0) {
    const float gamma = gamma_of_count(r.count);
    if (pers_ == PERS_PAPER && n_records_ < V2_CAPACITY_LAYOUT1) {
      const float v[V2_FIELDS] = {r.z_m, r.zdot_m_s, r.alpha_cmd_deg, gamma, r.sigma_m_s2,
                                  r.d_hat_n_s};
      uint8_t rec[V2_RECORD];
      for (int i = 0; i < V2_FIELDS; ++i)
        put_u16(rec + 2 * i, static_cast<uint16_t>(quantise(v[i], i)));
      hal_.eeprom_write(static_cast<uint16_t>(V2_HEADER_SIZE + n_records_ * V2_RECORD), rec,
                        V2_RECORD);
      ++n_records_;
      v2_seal(static_cast<uint16_t>(n_records_));
    } else if (pers_ == PERS_AFFL_2017 && n_records_ < V1_RECORDS) {
      v1_zdot_[n_records_] = r.zdot_m_s;
      v1_alpha_[n_records_] = r.alpha_cmd_deg;
      ++n_records_;
    }
  }
  ++n_;
}

static int32_t truncate_v1(float v) {
  // (int32)(value * 10000) in double, truncated toward zero (eeprom_v1.truncate)
  const double x = static_cast<double>(v) * V1_SCALE;
  if (!(x == x)) return 0;
  if (x >= static_cast<double>(INT32_MAX)) return INT32_MAX;
  if (x <= static_cast<double>(INT32_MIN)) return INT32_MIN;
  return static_cast<int32_t>(x);
}

void Logs::end() {
  if (!diving_) return;
  diving_ = false;
  if (pers_ == PERS_AFFL_2017) {
    uint8_t rec[V1_RECORD_SIZE];
    for (int i = 0; i < V1_RECORDS; ++i) {
      if (i < n_records_) {
        const int loop = i * decimation_;
        const int32_t v[4] = {truncate_v1(ram_z_[loop]), truncate_v1(v1_zdot_[i]),
                              truncate_v1(v1_alpha_[i]), truncate_v1(gamma_of_count(ram_count_[loop]))};
        for (int f = 0; f < 4; ++f)
          for (int b = 0; b < 4; ++b)
            rec[4 * f + b] = (static_cast<uint32_t>(v[f]) >> (24 - 8 * b)) & 0xFF;  // big-endian
      } else {
        memset(rec, 0xFF, sizeof rec);
      }
      hal_.eeprom_write(static_cast<uint16_t>(i * V1_RECORD_SIZE), rec, sizeof rec);
    }
  }
  uint8_t h[32];
  ram_header(h);
  uint32_t crc = hal_.crc32(0, h, RAM_CRC_OFFSET);
  uint8_t buf[8];
  for (int i = 0; i < n_; ++i) {
    put_f32(buf, ram_z_[i]);
    put_f32(buf + 4, gamma_of_count(ram_count_[i]));
    crc = hal_.crc32(crc, buf, 8);
  }
  ram_crc_ = crc;
  ram_valid_ = true;
}

void Logs::erase() {
  uint8_t ff[64];
  memset(ff, 0xFF, sizeof ff);
  for (int a = 0; a < EEPROM_BYTES; a += 64) hal_.eeprom_write(static_cast<uint16_t>(a), ff, 64);
  ram_valid_ = false;
}

void Logs::ram_header(uint8_t h[32]) {
  memset(h, 0, 32);
  memcpy(h, "ADAR", 4);
  h[4] = 1;
  h[5] = 1;
  put_u16(h + 6, RAM_HEADER_SIZE);
  put_u32(h + 8, RAM_PERIOD_US);
  put_u32(h + 12, static_cast<uint32_t>(n_));
  put_u32(h + 16, start_ms_);
  memcpy(h + 20, hash_, 8);
  put_u32(h + 28, ram_crc_);
}

// --- serving -----------------------------------------------------------------------------
uint32_t Logs::size(int log_id) {
  if (log_id == 1) {
    uint8_t buf[64];
    for (int a = 0; a < EEPROM_BYTES; a += 64) {
      hal_.eeprom_read(static_cast<uint16_t>(a), buf, 64);
      for (uint8_t b : buf)
        if (b != 0xFF) return EEPROM_BYTES;
    }
    return 0;  // erased: no log
  }
  if (log_id == 2 && ram_valid_) return RAM_HEADER_SIZE + 8u * static_cast<uint32_t>(n_);
  return 0;
}

void Logs::read(int log_id, uint32_t ofs, uint8_t *dst, uint32_t n) {
  const uint32_t total = size(log_id);
  if (ofs >= total) return;
  if (n > total - ofs) n = total - ofs;
  if (log_id == 1) {
    hal_.eeprom_read(static_cast<uint16_t>(ofs), dst, static_cast<uint16_t>(n));
    return;
  }
  uint8_t h[32];
  ram_header(h);
  for (uint32_t i = 0; i < n; ++i) {
    const uint32_t at = ofs + i;
    if (at < 32) {
      dst[i] = h[at];
      continue;
    }
    const uint32_t rec = (at - 32) / 8, within = (at - 32) % 8;
    uint8_t b[4];
    put_f32(b, within < 4 ? ram_z_[rec] : gamma_of_count(ram_count_[rec]));
    dst[i] = b[within % 4];
  }
}

}  // namespace ada
