#include "store.h"

#include <string.h>

namespace ada {

namespace {
struct Writer {
  uint8_t *p;
  int n = 0, cap;
  bool ok = true;
  void bytes(const void *src, int len) {
    if (n + len > cap) { ok = false; return; }
    memcpy(p + n, src, len);
    n += len;
  }
  void u8(uint8_t v) { bytes(&v, 1); }
  void uint(uint64_t v, int len) {
    for (int i = 0; i < len; ++i) u8(static_cast<uint8_t>(v >> (8 * i)));
  }
};
struct Reader {
  const uint8_t *p;
  int n = 0, cap;
  bool ok = true;
  void bytes(void *dst, int len) {
    if (n + len > cap) { ok = false; memset(dst, 0, len); return; }
    memcpy(dst, p + n, len);
    n += len;
  }
  uint8_t u8() { uint8_t v; bytes(&v, 1); return v; }
  uint64_t uint(int len) {
    uint64_t v = 0;
    for (int i = 0; i < len; ++i) v |= static_cast<uint64_t>(u8()) << (8 * i);
    return v;
  }
};
constexpr int HEAD = 10;  // magic, sequence, length
}  // namespace

bool Store::load(Persisted &out) {
  uint8_t img[STORE_SLOT_BYTES];
  int best = -1;
  uint32_t best_seq = 0;
  for (uint8_t s = 0; s < 2; ++s) {
    hal_.store_read(s, img, sizeof img);
    if (memcmp(img, "ADAS", 4) != 0) continue;
    const uint32_t seq = img[4] | (img[5] << 8) | (img[6] << 16) | (static_cast<uint32_t>(img[7]) << 24);
    const int len = img[8] | (img[9] << 8);
    if (len > STORE_SLOT_BYTES - HEAD - 4) continue;
    uint32_t crc = 0;
    for (int i = 0; i < 4; ++i) crc |= static_cast<uint32_t>(img[HEAD + len + i]) << (8 * i);
    if (crc != hal_.crc32(0, img, HEAD + len)) continue;
    if (best < 0 || static_cast<int32_t>(seq - best_seq) > 0) {
      best = s;
      best_seq = seq;
    }
  }
  if (best < 0) return false;
  hal_.store_read(static_cast<uint8_t>(best), img, sizeof img);
  slot_ = static_cast<uint8_t>(best);
  seq_ = best_seq;
  const int len = img[8] | (img[9] << 8);
  Reader r{img + HEAD, 0, len};
  const int n = r.u8();
  for (int i = 0; i < n; ++i) {
    float v;
    r.bytes(&v, 4);
    if (i < N_PARAMS && r.ok && param_check(i, v) == ParamCheck::OK) {
      out.params.v[i] = v;
      out.params_loaded[i] = true;
    }
  }
  out.has_key = r.u8() != 0;
  r.bytes(out.key, 32);
  out.timestamp = r.uint(8);
  out.n_streams = r.u8();
  if (out.n_streams > MAX_SIGNING_STREAMS) out.n_streams = 0;
  for (int i = 0; i < out.n_streams; ++i) {
    out.streams[i].link_id = r.u8();
    out.streams[i].sysid = r.u8();
    out.streams[i].compid = r.u8();
    out.streams[i].timestamp = r.uint(6);
  }
  if (!r.ok) {  // a short payload: keep the parameters, drop the signing state
    out.has_key = false;
    out.n_streams = 0;
  }
  return true;
}

bool Store::save(const Persisted &in) {
  uint8_t img[STORE_SLOT_BYTES] = {};
  Writer w{img + HEAD, 0, STORE_SLOT_BYTES - HEAD - 4};
  w.u8(N_PARAMS);
  for (int i = 0; i < N_PARAMS; ++i) w.bytes(&in.params.v[i], 4);
  w.u8(in.has_key ? 1 : 0);
  w.bytes(in.key, 32);
  w.uint(in.timestamp, 8);
  w.u8(in.n_streams);
  for (int i = 0; i < in.n_streams; ++i) {
    w.u8(in.streams[i].link_id);
    w.u8(in.streams[i].sysid);
    w.u8(in.streams[i].compid);
    w.uint(in.streams[i].timestamp, 6);
  }
  if (!w.ok) return false;
  memcpy(img, "ADAS", 4);
  const uint32_t seq = seq_ + 1;
  for (int i = 0; i < 4; ++i) img[4 + i] = static_cast<uint8_t>(seq >> (8 * i));
  img[8] = static_cast<uint8_t>(w.n);
  img[9] = static_cast<uint8_t>(w.n >> 8);
  const uint32_t crc = hal_.crc32(0, img, HEAD + w.n);
  for (int i = 0; i < 4; ++i) img[HEAD + w.n + i] = static_cast<uint8_t>(crc >> (8 * i));
  const uint8_t slot = static_cast<uint8_t>(1 - slot_);
  if (!hal_.store_write(slot, img, static_cast<uint16_t>(HEAD + w.n + 4))) return false;
  slot_ = slot;
  seq_ = seq;
  ++saves_;
  return true;
}

}  // namespace ada
