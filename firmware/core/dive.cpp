// The 40 Hz loop and the dive state machine (ada_ground/sim/agent.py is the reference):
//
//   IDLE --arm--> ARMED (homing: end switch, then HOME_COUNT steps; the agent is held)
//   ARMED --start (or P >= DIVE_START_P with DIVE_START = 1), homed, 1 s later--> DIVING
//   DIVING --log full / DIVE_DURATION / abort / safety--> SURFACING (log stored; motor to 9000)
//   SURFACING --motor at SURFACE_COUNT--> SURFACED --disarm--> IDLE
//
// One loop: read the MS5803 (D1, D2) -> decide the mode -> depth -> control law, homing or
// surfacing steps -> plan the steps over the loop period. When the steps are done the
// loop is finished: its record is logged and the dive may end (finish_loop).
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "firmware.h"
#include "common/mavlink.h"  // MAV_SEVERITY_*

namespace ada {

using namespace facts;

Firmware::Firmware(Hal &hal)
    : hal_(hal), sensor_(hal), stepper_(hal), logs_(hal), store_(hal) {}

void Firmware::boot(const FwConfig &cfg) {
  cfg_ = cfg;
  params_.set_defaults(cfg.personality == PERS_AFFL_2017);
  if (cfg.factory)
    for (int i = 0; i < N_PARAMS; ++i) params_.v[i] = cfg.factory[i];
  state_ = IDLE;
  mode_ = M_HELD;
  k_ = 0;
  dive_k_ = 0;
  start_requested_ = false;
  wait_ = 0;
  homing_phase_ = 2;
  p0_pa_ = 0;
  p0_pending_ = true;
  last_p_pa_ = 0;
  loop_open_ = record_pending_ = end_requested_ = false;
  same_counts_ = 0;
  faults_ = told_ = 0;
  prev_d1_ = prev_d2_ = 0;
  reboot_pending_ = false;
  have_loop_ = false;
  ctl_.reset();
  out_ = CtlOut{};
  tel_ = Telemetry{};
  stepper_.boot(HOME_COUNT);  // the simulator's power-up: homed (homing runs again at arm)
  sensor_.reset_and_read_prom();
  if (!sensor_.prom_ok()) faults_ |= F_PROM;
  logs_.boot();
  restore_persisted();
  link_boot();
}

void Firmware::poll() {  // the board's main loop: one control loop every 25 ms, no drift
  const uint32_t now = hal_.micros();
  if (!have_loop_) next_loop_us_ = now;
  if (static_cast<int32_t>(now - next_loop_us_) >= 0) {
    next_loop_us_ += LOOP_US;
    if (static_cast<int32_t>(now - next_loop_us_) >= 0) next_loop_us_ = now + LOOP_US;  // late
    control_loop();
  }
  service();
}

// --- persistence ---------------------------------------------------------------------------
void Firmware::restore_persisted() {
  persisted_.params = params_;
  for (bool &b : persisted_.params_loaded) b = false;
  persisted_.has_key = false;
  persisted_.n_streams = 0;
  if (!store_.load(persisted_)) return;
  for (int i = 0; i < N_PARAMS; ++i)
    if (persisted_.params_loaded[i]) params_.v[i] = persisted_.params.v[i];
}

void Firmware::persist() {
  persisted_.params = params_;
  persisted_.has_key = keyed_;
  if (keyed_) {
    memcpy(persisted_.key, signing_.secret_key, 32);
    persisted_.timestamp = signing_.timestamp;
    persisted_.n_streams = static_cast<uint8_t>(streams_.num_signing_streams);
    for (int i = 0; i < persisted_.n_streams; ++i) {
      const auto &s = streams_.stream[i];
      uint64_t ts = 0;
      for (int b = 0; b < 6; ++b) ts |= static_cast<uint64_t>(s.timestamp_bytes[b]) << (8 * b);
      persisted_.streams[i] = {s.link_id, s.sysid, s.compid, ts};
    }
  } else {
    memset(persisted_.key, 0, 32);
    persisted_.timestamp = 0;
    persisted_.n_streams = 0;
  }
  store_.save(persisted_);
}

// --- the loop ------------------------------------------------------------------------------
float Firmware::depth_of(int32_t p_pa) const {
  if (cfg_.personality == PERS_AFFL_2017) {  // 1 mbar taken as 1 cm, as the sketch
    const float pm = static_cast<float>(static_cast<double>(p_pa) / 100);
    const float p0 = static_cast<float>(static_cast<double>(p0_pa_) / 100);
    return 10.0f * (pm - p0) / 1000.0f;
  }
  return (static_cast<float>(p_pa) - static_cast<float>(p0_pa_)) / (params_[P_MODEL_RHO] * 9.81f);
}

int32_t Firmware::n_dive_loops() const {
  const int32_t by_time = static_cast<int32_t>(nearbyint(params_[P_DIVE_DURATION] / DT_S));
  const int dec = params_.log_decimation();
  const int32_t records = cfg_.personality == PERS_AFFL_2017 ? V1_N_RECORDS : V2_CAPACITY_LAYOUT1;
  int32_t cap = records * dec;
  if (cap > RAMLOG_CAPACITY) cap = RAMLOG_CAPACITY;
  return by_time < cap ? by_time : cap;
}

void Firmware::read_sensor() {
  const int osr = params_.as_int(P_SENS_OSR);
  sensor_.convert(osr, &d1_, &d2_);
  const Compensated c = ms5803_compensate(d1_, d2_, sensor_.prom());
  tel_.p_pa = c.p_pa;
  tel_.temp_cdeg = c.temp_cdeg;
  uint8_t f = faults_ & (F_PROM | F_END_SWITCH);
  if (!params_.as_int(P_SAFE_PROM_CRC)) f &= static_cast<uint8_t>(~F_PROM);
  const double mbar = static_cast<double>(c.p_pa) / 100;
  const bool raw_bad = d1_ == 0 || d2_ == 0 || d1_ >= MS5803_ADC_MAX || d2_ >= MS5803_ADC_MAX;
  if (raw_bad || mbar < params_[P_SAFE_P_MIN] || mbar > params_[P_SAFE_P_MAX]) f |= F_PRESSURE;
  same_counts_ = (k_ > 0 && d1_ == prev_d1_ && d2_ == prev_d2_) ? same_counts_ + 1 : 0;
  const int frozen_n = params_.as_int(P_SAFE_FROZEN_N);
  if (frozen_n > 0 && same_counts_ >= frozen_n) f |= F_FROZEN;
  prev_d1_ = d1_;
  prev_d2_ = d2_;
  faults_ = f | (faults_ & F_PROM);  // the PROM fault stays for the report even when ignored
  if (!(f & (F_PRESSURE | F_FROZEN))) told_ &= static_cast<uint8_t>(~(F_PRESSURE | F_FROZEN));
}

void Firmware::safety(uint8_t fault, const char *text) {
  if (told_ & fault) return;  // once per onset
  told_ |= fault;
  status(text, MAV_SEVERITY_CRITICAL);
}

static void sensor_text(char *out, int cap, uint8_t f, int32_t p_pa, const char *action) {
  if (f & F_PROM) snprintf(out, cap, "SAFETY PROM CRC-4 mismatch: %s", action);
  else if (f & F_FROZEN) snprintf(out, cap, "SAFETY pressure frozen: %s", action);
  else snprintf(out, cap, "SAFETY pressure %ld mbar implausible: %s", static_cast<long>(p_pa / 100), action);
}

Mode Firmware::decide_mode() {
  if (state_ == ARMED) {
    if (homing_phase_ == 0 && !hal_.end_switch() &&
        static_cast<int32_t>(stepper_.down_pulses()) >= params_.as_int(P_SAFE_HOME_STEPS)) {
      faults_ |= F_END_SWITCH;
      told_ &= static_cast<uint8_t>(~F_END_SWITCH);
      safety(F_END_SWITCH, "SAFETY end switch not found: motor stopped");
      state_ = IDLE;
      stepper_.enable(false);
      return M_HELD;
    }
    if (homing_phase_ < 2) return M_HOMING;
    if (start_requested_ || (params_.as_int(P_DIVE_START) == 1 &&
                             last_p_pa_ >= 100.0 * static_cast<double>(params_[P_DIVE_START_P]))) {
      start_requested_ = true;
      if (++wait_ >= WAIT_AFTER_HOMING_LOOPS) {
        begin_dive();
        return M_DIVING;
      }
    }
    return M_HELD;
  }
  if (state_ == DIVING) return M_DIVING;
  if (state_ == SURFACING) return M_SURFACING;
  if (state_ == SURFACED) return M_FREE;
  return M_HELD;
}

// A sensor fault in this loop's reading: no dive starts, a dive ends (after the mode, as
// ada_ground/sim/agent.py decides it, so a dive due to start in this loop ends at once).
Mode Firmware::apply_sensor_faults(Mode mode) {
  const uint8_t sensor_fault =
      faults_ & (F_PRESSURE | F_FROZEN | (params_.as_int(P_SAFE_PROM_CRC) ? F_PROM : 0));
  if (!sensor_fault) return mode;
  char text[STATUSTEXT_LEN + 1];
  if (state_ == ARMED) {
    sensor_text(text, sizeof text, sensor_fault, tel_.p_pa, "no dive");
    safety(sensor_fault, text);
    state_ = IDLE;
    stepper_.enable(false);
    return M_HELD;
  }
  if (state_ == DIVING) {
    sensor_text(text, sizeof text, sensor_fault, tel_.p_pa, "surfacing");
    safety(sensor_fault, text);
    end_dive();
    return M_SURFACING;
  }
  return mode;
}

void Firmware::begin_dive() {
  if (cfg_.personality == PERS_AFFL_2017) p0_pending_ = true;  // depth 0 = the start point
  state_ = DIVING;
  dive_start_us_ = loop_start_us_;
  dive_k_ = 0;
  n_dive_ = n_dive_loops();
  ctl_.reset();
  clear_transfers();  // the EEPROM image is about to change
  logs_.begin(cfg_.personality, params_, static_cast<uint32_t>(k_) * 25u);
}

void Firmware::end_dive() {
  logs_.end();
  state_ = SURFACING;
  record_pending_ = false;
  end_requested_ = false;
}

int32_t Firmware::homing_steps(int32_t budget) {
  if (homing_phase_ == 0) {
    if (hal_.end_switch()) {
      homing_phase_ = 1;
      stepper_.zero();
    } else {
      return -budget;  // the train stops at the switch
    }
  }
  if (homing_phase_ == 1) {
    const int32_t left = HOME_COUNT - stepper_.count();
    if (left <= 0) {
      homing_phase_ = 2;
      return 0;
    }
    return left < budget ? left : budget;
  }
  return 0;
}

int32_t Firmware::surfacing_steps(int32_t budget) const {
  const int32_t left = SURFACE_COUNT - stepper_.count();
  if (left > 0) return left < budget ? left : budget;
  if (left < 0) return -(-left < budget ? -left : budget);
  return 0;
}

void Firmware::control_loop() {
  if (loop_open_) {  // the previous loop overran its period: its train ends here
    stepper_.plan(0, loop_start_us_);
    finish_loop();
  }
  loop_start_us_ = hal_.micros();
  have_loop_ = true;
  read_sensor();
  const Mode mode = apply_sensor_faults(decide_mode());
  mode_ = mode;
  const int32_t p_pa = tel_.p_pa;
  if (p0_pending_) {
    p0_pa_ = p_pa;
    p0_pending_ = false;
  }
  const int32_t k = mode == M_DIVING ? dive_k_ : static_cast<int32_t>(k_);
  const int32_t budget = step_budget(k, params_[P_ACT_STEP_RATE]);
  int32_t steps = 0;
  const float z_m = depth_of(p_pa);
  if (mode == M_DIVING) {
    steps = ada::control_loop(cfg_.personality, ctl_, params_, z_m, dive_k_, stepper_.count(), out_);
    rec_ = {z_m, out_.zdot_m_s, out_.alpha_cmd_deg, out_.sigma_m_s2, out_.d_hat_n_s, 0};
    record_pending_ = true;
  } else if (mode == M_HOMING) {
    steps = homing_steps(budget);
  } else if (mode == M_SURFACING) {
    steps = surfacing_steps(budget);
  }
  tel_.z_m = z_m;
  tel_.zdot_m_s = out_.zdot_m_s;
  tel_.zddot_m_s2 = out_.zddot_m_s2;
  tel_.z_d_m = out_.z_d_m;
  tel_.sigma_m_s2 = out_.sigma_m_s2;
  tel_.d_hat_n_s = out_.d_hat_n_s;
  tel_.alpha_cmd_deg = out_.alpha_cmd_deg;
  last_p_pa_ = p_pa;
  ++k_;
  tel_.t_ms = k_ * 25u;
  if (mode != M_HOMING && mode != M_SURFACING && mode != M_DIVING) stepper_.enable(false);
  const float rate = params_[P_ACT_STEP_RATE];
  const uint32_t min_spacing = rate > 0.0f ? static_cast<uint32_t>(1e6f / rate) : LOOP_US;
  stepper_.plan(steps, hal_.micros(), loop_start_us_ + LOOP_US, min_spacing);
  loop_open_ = true;
  if (!stepper_.busy()) finish_loop();
}

void Firmware::finish_loop() {
  loop_open_ = false;
  tel_.gamma_deg = gamma_of_count(stepper_.count());
  if (record_pending_) {
    record_pending_ = false;
    rec_.count = stepper_.count();
    logs_.add(rec_);
    ++dive_k_;
    char text[STATUSTEXT_LEN + 1];
    const float max_m = params_[P_SAFE_DEPTH_MAX];
    const uint32_t timeout_us =
        static_cast<uint32_t>(lround(static_cast<double>(params_[P_SAFE_TIMEOUT]) * 1e6));
    if (rec_.z_m > max_m) {
      snprintf(text, sizeof text, "SAFETY depth %ld mm > max %ld mm: surfacing",
               lroundf(rec_.z_m * 1000.0f), lroundf(max_m * 1000.0f));
      status(text, MAV_SEVERITY_CRITICAL);
      end_dive();
    } else if (loop_start_us_ - dive_start_us_ + LOOP_US >= timeout_us) {
      snprintf(text, sizeof text, "SAFETY dive timeout %ld s: surfacing",
               lround(static_cast<double>(params_[P_SAFE_TIMEOUT])));
      status(text, MAV_SEVERITY_CRITICAL);
      end_dive();
    } else if (dive_k_ >= n_dive_ || end_requested_) {
      end_dive();
    }
  } else if (mode_ == M_SURFACING && stepper_.count() == SURFACE_COUNT) {
    state_ = SURFACED;
    stepper_.enable(false);
  }
}

// --- commands (firmware_protocol.dive's table) -----------------------------------------------
void Firmware::refuse(Action a, char *why) const {
  snprintf(why, STATUSTEXT_LEN + 1, "%s refused while %s", ACTION_TEXT[a], STATE_TEXT[state_]);
}

bool Firmware::cmd_arm(char *why) {
  if (!allowed(A_ARM)) {
    refuse(A_ARM, why);
    return false;
  }
  const uint8_t sensor_fault =
      faults_ & (F_PRESSURE | F_FROZEN | (params_.as_int(P_SAFE_PROM_CRC) ? F_PROM : 0));
  if (sensor_fault) {
    sensor_text(why, STATUSTEXT_LEN + 1, sensor_fault, tel_.p_pa, "no dive");
    return false;
  }
  state_ = ARMED;
  homing_phase_ = 0;
  stepper_.reset_down_pulses();
  faults_ &= static_cast<uint8_t>(~F_END_SWITCH);
  told_ &= static_cast<uint8_t>(~F_END_SWITCH);
  wait_ = 0;
  start_requested_ = false;
  if (cfg_.personality != PERS_AFFL_2017) p0_pending_ = true;  // paper: depth 0 = the surface
  return true;
}

bool Firmware::cmd_disarm(char *why) {
  if (!allowed(A_DISARM)) {
    refuse(A_DISARM, why);
    return false;
  }
  state_ = IDLE;
  stepper_.enable(false);
  return true;
}

bool Firmware::cmd_start(char *why) {
  if (!allowed(A_START)) {
    refuse(A_START, why);
    return false;
  }
  start_requested_ = true;
  return true;
}

void Firmware::cmd_abort() {
  if (state_ == DIVING) {
    if (loop_open_ && record_pending_) end_requested_ = true;  // after this loop's record
    else end_dive();
  } else if (state_ == ARMED) {
    state_ = IDLE;
    stepper_.enable(false);
  }
}

}  // namespace ada
