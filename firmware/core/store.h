// The persistent area (HAL store, 2 slots x 512 B): parameters and the signing state.
//
// Slot image: "ADAS" | u32 sequence | u16 payload length | payload | u32 CRC-32 of all before.
// Payload: u8 parameter count, that many float32 (table order), u8 has_key, key[32],
// u64 signing timestamp, u8 stream count, streams x (link id, sysid, compid, 6-byte timestamp).
// A save writes the whole image to the slot not in use with the next sequence number; a
// load takes the valid slot with the higher sequence, so a torn save loses only itself.
#pragma once

#include <stdint.h>

#include "../hal/hal.h"
#include "config.h"
#include "params.h"

namespace ada {

struct SigningStream {
  uint8_t link_id, sysid, compid;
  uint64_t timestamp;
};

struct Persisted {
  Params params;
  bool params_loaded[N_PARAMS];  // false: not stored (or invalid): the factory value stays
  bool has_key;
  uint8_t key[32];
  uint64_t timestamp;
  uint8_t n_streams;
  SigningStream streams[MAX_SIGNING_STREAMS];
};

class Store {
 public:
  explicit Store(Hal &hal) : hal_(hal) {}
  bool load(Persisted &out);  // false: nothing valid stored
  bool save(const Persisted &in);
  uint32_t saves() const { return saves_; }

 private:
  Hal &hal_;
  uint8_t slot_ = 1;  // the slot holding the newest image
  uint32_t seq_ = 0;
  uint32_t saves_ = 0;
};

}  // namespace ada
