// ADA's firmware core: the 40 Hz dive loop, its safety checks and the MAVLink responder of
// firmware_protocol/SPEC.md, over the HAL (firmware/hal/hal.h). One Firmware object is the
// whole firmware: a board makes one (static storage) and calls
//
//     fw.boot(config);                      // at power-on
//     for (;;) fw.poll();                   // runs control_loop() every 25 ms, service() between
//
// The SITL calls control_loop() and service() itself, with its clock stepped in lockstep.
#pragma once

#include <stdint.h>

#include "../hal/hal.h"
#include "config.h"
#include "control.h"
#include "logs.h"
#include "mav.h"
#include "ms5803.h"
#include "params.h"
#include "stepper.h"
#include "store.h"

namespace ada {

enum DiveState : uint8_t { IDLE = 0, ARMED = 1, DIVING = 2, SURFACING = 3, SURFACED = 4 };
// what the loop did (the simulator holds the agent at z0 in HELD and HOMING)
enum Mode : uint8_t { M_HELD = 0, M_HOMING = 1, M_DIVING = 2, M_SURFACING = 3, M_FREE = 4 };

struct FwConfig {
  Personality personality = PERS_PAPER;
  char build[9] = "paper";      // AUTOPILOT_VERSION.flight_custom_version
  uint64_t uid = 0;             // AUTOPILOT_VERSION.uid
  const float *factory = nullptr;  // N_PARAMS values replacing the table's defaults (SITL)
};

struct Telemetry {
  uint32_t t_ms;  // agent time at the end of the loop
  float z_m, zdot_m_s, zddot_m_s2, z_d_m, sigma_m_s2, d_hat_n_s, alpha_cmd_deg, gamma_deg;
  int32_t p_pa, temp_cdeg;
};

enum Fault : uint8_t {  // latched sensor and actuator faults
  F_PRESSURE = 1, F_FROZEN = 2, F_PROM = 4, F_END_SWITCH = 8,
};

class Firmware {
 public:
  explicit Firmware(Hal &hal);
  void boot(const FwConfig &cfg);
  void poll();
  void control_loop();
  // Background work: RX, TX, the step pulses. Returns the micros() of the next pulse
  // due, or 0 when no pulse is pending.
  uint32_t service();
  // Only the step pulses of service() (the SITL's period; a board calls service()).
  uint32_t service_steps();

  // One COMMAND_LONG (SPEC.md "Commands"): MAV_RESULT_*; `why` gets the refusal text.
  // `after` is set to 1 when AUTOPILOT_VERSION, 2 when a HEARTBEAT must follow the ACK.
  uint8_t command(uint16_t cmd, float param1, char *why, int *after);

  // read-only views (telemetry, SITL, tests)
  DiveState state() const { return state_; }
  Mode last_mode() const { return mode_; }
  const Telemetry &telemetry() const { return tel_; }
  const Params &params() const { return params_; }
  int32_t count() const { return stepper_.count(); }
  uint8_t faults() const { return faults_; }
  Logs &logs() { return logs_; }
  uint32_t loops() const { return k_; }
  bool reboot_requested() const { return reboot_pending_; }
  bool signing() const { return keyed_; }

  // link statistics (what the agent received)
  uint32_t frames_ok = 0, crc_errors = 0, bad_signatures = 0, replies_dropped = 0;

 private:
  // --- dive (dive.cpp)
  Mode decide_mode();
  Mode apply_sensor_faults(Mode mode);
  void read_sensor();
  void finish_loop();
  void begin_dive();
  void end_dive();
  void safety(uint8_t fault, const char *text);
  float depth_of(int32_t p_pa) const;
  int32_t homing_steps(int32_t budget);
  int32_t surfacing_steps(int32_t budget) const;
  int32_t n_dive_loops() const;
  bool cmd_arm(char *why);
  bool cmd_disarm(char *why);
  bool cmd_start(char *why);
  void cmd_abort();
  void restore_persisted();
  void persist();

  // --- link (link.cpp)
  void link_boot();
  void link_rx();
  void link_tx();
  void link_clock();
  void on_message(const mavlink_message_t &msg);
  void on_command(const mavlink_message_t &msg);
  void on_param_set(const mavlink_message_t &msg);
  void on_param_read(const mavlink_message_t &msg);
  void on_setup_signing(const mavlink_message_t &msg);
  void on_log_request_data(const mavlink_message_t &msg);
  void on_log_request_list(const mavlink_message_t &msg);
  bool produce(mavlink_message_t &msg);
  void reply(mavlink_message_t &msg);
  void heartbeat();
  void status(const char *text, uint8_t severity);
  void param_value(int index, mavlink_message_t &msg);
  void autopilot_version();
  void telemetry_message(int i, mavlink_message_t &msg);
  bool transferring() const { return n_requests_ > 0 || transfer_active_; }
  void clear_transfers();
  void signing_on(const uint8_t key[32], uint64_t timestamp);
  void signing_off();
  uint64_t clock_us();
  // firmware_protocol.dive's table; refuse() writes "<action> refused while <state>"
  bool allowed(facts::Action a) const { return (facts::ALLOWED[a] >> state_) & 1; }
  void refuse(facts::Action a, char *why) const;

  Hal &hal_;
  FwConfig cfg_;
  Params params_;
  Ms5803 sensor_;
  Stepper stepper_;
  Logs logs_;
  Store store_;
  CtlState ctl_;
  CtlOut out_{};
  Telemetry tel_{};

  DiveState state_ = IDLE;
  Mode mode_ = M_HELD;
  uint32_t k_ = 0;           // loops since boot
  int32_t dive_k_ = 0;       // loops of this dive
  int32_t n_dive_ = 0;
  bool start_requested_ = false;
  int32_t wait_ = 0;
  uint8_t homing_phase_ = 2;  // 0: to the end switch, 1: to HOME_COUNT, 2: homed
  int32_t p0_pa_ = 0;
  bool p0_pending_ = true;    // the first reading after boot is the depth zero
  int32_t last_p_pa_ = 0;
  uint32_t loop_start_us_ = 0, dive_start_us_ = 0, next_loop_us_ = 0;
  bool loop_open_ = false;    // a loop whose step train is still running
  bool record_pending_ = false;
  LoopRecord rec_{};
  bool end_requested_ = false;
  // sensor
  uint32_t d1_ = 0, d2_ = 0, prev_d1_ = 0, prev_d2_ = 0;
  int32_t same_counts_ = 0;
  uint8_t faults_ = 0, told_ = 0;

  // link
  mavlink_status_t rx_status_{};
  mavlink_message_t rx_buf_{}, rx_msg_{};
  mavlink_status_t tx_status_{};
  mavlink_signing_t signing_{};
  mavlink_signing_streams_t streams_{};
  bool keyed_ = false;
  uint64_t sign_last_us_ = 0, sign_rem_us_ = 0;
  uint8_t reply_ring_[REPLY_RING_BYTES];
  int reply_head_ = 0, reply_len_ = 0;
  uint8_t frame_[MAVLINK_MAX_PACKET_LEN];
  int frame_len_ = 0, frame_pos_ = 0;
  int param_cursor_ = -1;     // PARAM_REQUEST_LIST in progress: next index
  struct LogRequest {
    uint16_t id;
    uint32_t ofs, end;
  } requests_[MAX_LOG_REQUESTS];
  int req_head_ = 0, n_requests_ = 0;
  bool transfer_active_ = false;
  LogRequest transfer_{};
  uint32_t transfer_next_ = 0;
  bool transfer_empty_sent_ = false;
  bool hb_started_ = false;
  uint64_t next_hb_us_ = 0, next_tel_us_ = 0;
  int tel_next_ = -1;         // index of the next telemetry message of the set leaving
  Telemetry tel_set_{};
  bool have_loop_ = false;
  DiveState told_state_ = IDLE;
  bool reboot_pending_ = false;
  Persisted persisted_{};
};

}  // namespace ada
