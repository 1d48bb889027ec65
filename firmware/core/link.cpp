// The MAVLink responder's link task (firmware_protocol/SPEC.md; ada_ground/link/responder.py
// is the Python reference): bytes in and out, the link clock, the messages it sends.
// The handlers of what arrives are in handlers.cpp.
//
// TX never blocks: one packed frame is staged and handed to the HAL as its buffer frees.
// Frames come, in priority: replies (packed when queued, in the reply ring; dropped and
// counted when it is full), the PARAM_VALUEs of a list, LOG_DATA of the transfer in
// progress, then the telemetry set (skipped while one is still leaving or a transfer runs).
#include <string.h>

#include "firmware.h"
#include "common/mavlink.h"

namespace ada {

using namespace facts;

static bool accept_unsigned(const mavlink_status_t *, uint32_t msgid) {
  // SPEC.md "Signing": heartbeats and reads only
  switch (msgid) {
    case MAVLINK_MSG_ID_HEARTBEAT:
    case MAVLINK_MSG_ID_PARAM_REQUEST_READ:
    case MAVLINK_MSG_ID_PARAM_REQUEST_LIST:
    case MAVLINK_MSG_ID_LOG_REQUEST_LIST:
    case MAVLINK_MSG_ID_LOG_REQUEST_DATA:
    case MAVLINK_MSG_ID_LOG_REQUEST_END:
      return true;
    default:
      return false;
  }
}

// copy a text into a fixed MAVLink char field: NUL-padded, no terminator when it is full
static void put_text(char *dst, size_t cap, const char *src) {
  size_t n = 0;
  while (n < cap && src[n]) ++n;
  memcpy(dst, src, n);
  memset(dst + n, 0, cap - n);
}

uint64_t Firmware::clock_us() { return hal_.link_micros(); }  // the link's clock

void Firmware::link_boot() {
  memset(&rx_status_, 0, sizeof rx_status_);
  memset(&tx_status_, 0, sizeof tx_status_);
  memset(&streams_, 0, sizeof streams_);
  reply_head_ = reply_len_ = 0;
  frame_len_ = frame_pos_ = 0;
  param_cursor_ = -1;
  clear_transfers();
  hb_started_ = false;
  next_tel_us_ = 0;
  sign_last_us_ = clock_us();
  tel_next_ = -1;
  told_state_ = state_;
  keyed_ = false;
  signing_off();
  if (persisted_.has_key) {
    signing_on(persisted_.key, persisted_.timestamp);
    for (int i = 0; i < persisted_.n_streams; ++i) {
      auto &s = streams_.stream[i];
      s.link_id = persisted_.streams[i].link_id;
      s.sysid = persisted_.streams[i].sysid;
      s.compid = persisted_.streams[i].compid;
      for (int b = 0; b < 6; ++b)
        s.timestamp_bytes[b] = static_cast<uint8_t>(persisted_.streams[i].timestamp >> (8 * b));
    }
    streams_.num_signing_streams = persisted_.n_streams;
  }
  heartbeat();
}

void Firmware::signing_on(const uint8_t key[32], uint64_t timestamp) {
  memcpy(signing_.secret_key, key, 32);
  signing_.link_id = 0;
  signing_.timestamp = timestamp;
  signing_.flags = MAVLINK_SIGNING_FLAG_SIGN_OUTGOING;
  signing_.accept_unsigned_callback = accept_unsigned;
  memset(&streams_, 0, sizeof streams_);
  rx_status_.signing = &signing_;
  rx_status_.signing_streams = &streams_;
  tx_status_.signing = &signing_;
  tx_status_.signing_streams = &streams_;
  keyed_ = true;
  sign_rem_us_ = 0;
}

void Firmware::signing_off() {
  const uint64_t ts = signing_.timestamp;
  memset(&signing_, 0, sizeof signing_);
  signing_.timestamp = ts;  // the clock keeps its value for the next key
  rx_status_.signing = nullptr;
  rx_status_.signing_streams = nullptr;
  tx_status_.signing = nullptr;
  tx_status_.signing_streams = nullptr;
  keyed_ = false;
}

// --- service -------------------------------------------------------------------------------
uint32_t Firmware::service_steps() {
  if (loop_open_ && stepper_.service(hal_.micros())) finish_loop();
  return stepper_.busy() ? stepper_.next_due_us() : 0;
}

uint32_t Firmware::service() {
  service_steps();
  link_rx();
  link_clock();
  if (state_ != told_state_) {  // a change of dive state is told at once
    told_state_ = state_;
    heartbeat();
  }
  link_tx();
  if (reboot_pending_ && reply_len_ == 0 && frame_pos_ >= frame_len_) {
    reboot_pending_ = false;
    persist();
    hal_.reboot();
  }
  return stepper_.busy() ? stepper_.next_due_us() : 0;
}

void Firmware::link_rx() {
  uint8_t buf[64];
  int n;
  while ((n = hal_.serial_read(buf, sizeof buf)) > 0) {
    for (int i = 0; i < n; ++i) {
      mavlink_status_t st;
      const uint8_t r = mavlink_frame_char_buffer(&rx_buf_, &rx_status_, buf[i], &rx_msg_, &st);
      if (r == MAVLINK_FRAMING_OK) {
        ++frames_ok;
        if (rx_msg_.sysid == AGENT_SYSID) continue;  // our own echo on a shared wire
        on_message(rx_msg_);
        const bool signed_frame = (rx_msg_.incompat_flags & MAVLINK_IFLAG_SIGNED) != 0;
        if (keyed_ && signed_frame && !accept_unsigned(nullptr, rx_msg_.msgid)) persist();
      } else if (r == MAVLINK_FRAMING_BAD_CRC) {
        ++crc_errors;
      } else if (r == MAVLINK_FRAMING_BAD_SIGNATURE) {
        ++bad_signatures;
      }
    }
    if (reboot_pending_) break;  // nothing more is handled before the reboot
  }
}

void Firmware::link_clock() {
  const uint64_t now = clock_us();
  if (!hb_started_) {
    hb_started_ = true;
    next_hb_us_ = now + HEARTBEAT_PERIOD_US;
  } else if (now >= next_hb_us_) {
    heartbeat();
    next_hb_us_ += HEARTBEAT_PERIOD_US;
    if (next_hb_us_ < now) next_hb_us_ = now;
  }
  // The signing clock runs with the link's (10 us units). An increment above 1 s is a
  // jump of the clock, not time passing (the SITL's first port tick): taken as 1 s, so
  // the clock may fall behind (safe: accepted frames and sent ones move it on), never ahead.
  uint64_t step = now > sign_last_us_ ? now - sign_last_us_ : 0;
  sign_last_us_ = now;
  if (step > 1000000) step = 1000000;
  if (keyed_) {
    sign_rem_us_ += step;
    signing_.timestamp += sign_rem_us_ / 10;
    sign_rem_us_ %= 10;
  }
  if (have_loop_ && now >= next_tel_us_) {
    next_tel_us_ += TELEMETRY_PERIOD_US;
    if (next_tel_us_ < now) next_tel_us_ = now;
    if (!transferring() && tel_next_ < 0) {
      tel_set_ = tel_;
      tel_next_ = 0;
    }
  }
}

void Firmware::link_tx() {
  for (;;) {
    if (frame_pos_ < frame_len_) {
      int free = hal_.serial_tx_free();
      if (free <= 0) return;
      int n = frame_len_ - frame_pos_;
      if (n > free) n = free;
      frame_pos_ += hal_.serial_write(frame_ + frame_pos_, n);
      if (frame_pos_ < frame_len_) return;
    }
    frame_pos_ = frame_len_ = 0;
    if (reply_len_ > 0) {  // [len lo, len hi, bytes] records
      auto at = [this](int i) -> uint8_t & { return reply_ring_[(reply_head_ + i) % REPLY_RING_BYTES]; };
      const int len = at(0) | (at(1) << 8);
      for (int i = 0; i < len; ++i) frame_[i] = at(2 + i);
      reply_head_ = (reply_head_ + 2 + len) % REPLY_RING_BYTES;
      reply_len_ -= 2 + len;
      frame_len_ = len;
      continue;
    }
    if (reboot_pending_) return;
    mavlink_message_t msg;
    if (!produce(msg)) return;
    frame_len_ = mavlink_msg_to_send_buffer(frame_, &msg);
  }
}

void Firmware::reply(mavlink_message_t &msg) {
  uint8_t buf[MAVLINK_MAX_PACKET_LEN];
  const int len = mavlink_msg_to_send_buffer(buf, &msg);
  if (reply_len_ + 2 + len > REPLY_RING_BYTES) {
    ++replies_dropped;
    return;
  }
  const int tail = (reply_head_ + reply_len_) % REPLY_RING_BYTES;
  reply_ring_[tail] = static_cast<uint8_t>(len & 0xFF);
  reply_ring_[(tail + 1) % REPLY_RING_BYTES] = static_cast<uint8_t>(len >> 8);
  for (int i = 0; i < len; ++i) reply_ring_[(tail + 2 + i) % REPLY_RING_BYTES] = buf[i];
  reply_len_ += 2 + len;
}

bool Firmware::produce(mavlink_message_t &msg) {
  if (param_cursor_ >= 0) {
    param_value(param_cursor_, msg);
    if (++param_cursor_ >= N_PARAMS) param_cursor_ = -1;
    return true;
  }
  while (transfer_active_ || n_requests_ > 0) {
    if (!transfer_active_) {
      transfer_ = requests_[req_head_];
      req_head_ = (req_head_ + 1) % ada::MAX_LOG_REQUESTS;
      --n_requests_;
      transfer_active_ = true;
      transfer_next_ = transfer_.ofs;
      const uint32_t size = logs_.size(transfer_.id);
      if (transfer_.ofs >= size) {  // at or past the end: one empty LOG_DATA
        transfer_active_ = false;
        mavlink_log_data_t d{};
        d.id = transfer_.id;
        d.ofs = transfer_.ofs;
        d.count = 0;
        mavlink_msg_log_data_encode_status(AGENT_SYSID, AGENT_COMPID, &tx_status_, &msg, &d);
        return true;
      }
      if (transfer_.end > size) transfer_.end = size;
    }
    if (transfer_next_ < transfer_.end) {
      mavlink_log_data_t d{};
      d.id = transfer_.id;
      d.ofs = transfer_next_;
      uint32_t n = transfer_.end - transfer_next_;
      if (n > static_cast<uint32_t>(LOG_DATA_LEN)) n = LOG_DATA_LEN;
      d.count = static_cast<uint8_t>(n);
      logs_.read(transfer_.id, transfer_next_, d.data, n);
      transfer_next_ += n;
      if (transfer_next_ >= transfer_.end) transfer_active_ = false;
      mavlink_msg_log_data_encode_status(AGENT_SYSID, AGENT_COMPID, &tx_status_, &msg, &d);
      return true;
    }
    transfer_active_ = false;
  }
  if (tel_next_ >= 0) {
    telemetry_message(tel_next_, msg);
    if (++tel_next_ >= 3 + 6) tel_next_ = -1;
    return true;
  }
  return false;
}

void Firmware::clear_transfers() {
  n_requests_ = 0;
  req_head_ = 0;
  transfer_active_ = false;
}

// --- messages -------------------------------------------------------------------------------
void Firmware::heartbeat() {
  mavlink_heartbeat_t hb{};
  hb.type = MAV_TYPE_SUBMARINE;
  hb.autopilot = MAV_AUTOPILOT_GENERIC;
  hb.base_mode = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
  if (state_ == ARMED || state_ == DIVING || state_ == SURFACING) hb.base_mode |= MAV_MODE_FLAG_SAFETY_ARMED;
  hb.custom_mode = state_;
  hb.system_status = (state_ == DIVING || state_ == SURFACING) ? MAV_STATE_ACTIVE : MAV_STATE_STANDBY;
  hb.mavlink_version = 3;
  mavlink_message_t msg;
  mavlink_msg_heartbeat_encode_status(AGENT_SYSID, AGENT_COMPID, &tx_status_, &msg, &hb);
  reply(msg);
}

void Firmware::status(const char *text, uint8_t severity) {
  mavlink_statustext_t st{};
  st.severity = severity;
  put_text(st.text, sizeof st.text, text);
  mavlink_message_t msg;
  mavlink_msg_statustext_encode_status(AGENT_SYSID, AGENT_COMPID, &tx_status_, &msg, &st);
  reply(msg);
}

void Firmware::param_value(int index, mavlink_message_t &msg) {
  mavlink_param_value_t pv{};
  put_text(pv.param_id, sizeof pv.param_id, PARAMS[index].name);
  pv.param_value = params_[index];  // C-cast encoding: (float) value for INT32 too
  pv.param_type = PARAMS[index].is_int ? MAV_PARAM_TYPE_INT32 : MAV_PARAM_TYPE_REAL32;
  pv.param_count = N_PARAMS;
  pv.param_index = static_cast<uint16_t>(index);
  mavlink_msg_param_value_encode_status(AGENT_SYSID, AGENT_COMPID, &tx_status_, &msg, &pv);
}

void Firmware::autopilot_version() {
  mavlink_autopilot_version_t v{};
  v.capabilities = CAPABILITIES;
  v.flight_sw_version = (static_cast<uint32_t>(FW_MAJOR) << 24) | (FW_MINOR << 16) | (FW_PATCH << 8) |
                        FIRMWARE_VERSION_TYPE_DEV;
  memcpy(v.flight_custom_version, cfg_.build, 8);
  v.product_id = PRODUCT_ID;
  v.uid = cfg_.uid;
  mavlink_message_t msg;
  mavlink_msg_autopilot_version_encode_status(AGENT_SYSID, AGENT_COMPID, &tx_status_, &msg, &v);
  reply(msg);
}

static int32_t round_i(float x, float scale) {  // int(round(x * scale)), 0 for NaN
  if (!(x == x)) return 0;
  const double v = nearbyint(static_cast<double>(x) * scale);
  return v > 2e9 ? 2000000000 : (v < -2e9 ? -2000000000 : static_cast<int32_t>(v));
}

void Firmware::telemetry_message(int i, mavlink_message_t &msg) {
  const Telemetry &t = tel_set_;
  static const char *const names[6] = {"Z_D", "ZDDOT", "SIGMA", "D_HAT", "ALPHA_CMD", "GAMMA"};
  if (i == 0) {
    mavlink_global_position_int_t g{};
    g.time_boot_ms = t.t_ms;
    g.alt = g.relative_alt = round_i(-t.z_m, 1000.0f);
    int32_t vz = round_i(t.zdot_m_s, 100.0f);
    g.vz = static_cast<int16_t>(vz > 32767 ? 32767 : (vz < -32768 ? -32768 : vz));
    g.hdg = 0xFFFF;
    mavlink_msg_global_position_int_encode_status(AGENT_SYSID, AGENT_COMPID, &tx_status_, &msg, &g);
  } else if (i == 1) {
    mavlink_vfr_hud_t h{};
    h.alt = -t.z_m;
    h.climb = -t.zdot_m_s;
    mavlink_msg_vfr_hud_encode_status(AGENT_SYSID, AGENT_COMPID, &tx_status_, &msg, &h);
  } else if (i == 2) {
    mavlink_scaled_pressure2_t p{};
    p.time_boot_ms = t.t_ms;
    p.press_abs = static_cast<float>(static_cast<double>(t.p_pa) / 100);
    p.temperature = static_cast<int16_t>(t.temp_cdeg > 32767 ? 32767 : (t.temp_cdeg < -32768 ? -32768 : t.temp_cdeg));
    mavlink_msg_scaled_pressure2_encode_status(AGENT_SYSID, AGENT_COMPID, &tx_status_, &msg, &p);
  } else {
    const float values[6] = {t.z_d_m, t.zddot_m_s2, t.sigma_m_s2, t.d_hat_n_s, t.alpha_cmd_deg, t.gamma_deg};
    mavlink_named_value_float_t nv{};
    nv.time_boot_ms = t.t_ms;
    put_text(nv.name, sizeof nv.name, names[i - 3]);
    nv.value = values[i - 3];
    mavlink_msg_named_value_float_encode_status(AGENT_SYSID, AGENT_COMPID, &tx_status_, &msg, &nv);
  }
}

}  // namespace ada
