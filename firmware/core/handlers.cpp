// The MAVLink responder's handlers (firmware_protocol/SPEC.md; ada_ground/link/responder.py
// is the Python reference): parameters, commands with ACKs, signing set-up, the log
// protocol. What each dive state allows is firmware_protocol.dive's table (ada_facts.h).
#include <stdio.h>
#include <string.h>

#include "firmware.h"
#include "common/mavlink.h"

namespace ada {

using namespace facts;

static bool for_us(uint8_t sys, uint8_t comp) {
  return (sys == 0 || sys == AGENT_SYSID) && (comp == 0 || comp == AGENT_COMPID);
}

// --- handlers -------------------------------------------------------------------------------
void Firmware::on_message(const mavlink_message_t &msg) {
  switch (msg.msgid) {
    case MAVLINK_MSG_ID_PARAM_REQUEST_LIST: {
      mavlink_param_request_list_t r;
      mavlink_msg_param_request_list_decode(&msg, &r);
      if (for_us(r.target_system, r.target_component)) param_cursor_ = 0;
      break;
    }
    case MAVLINK_MSG_ID_PARAM_REQUEST_READ: on_param_read(msg); break;
    case MAVLINK_MSG_ID_PARAM_SET: on_param_set(msg); break;
    case MAVLINK_MSG_ID_COMMAND_LONG: on_command(msg); break;
    case MAVLINK_MSG_ID_SETUP_SIGNING: on_setup_signing(msg); break;
    case MAVLINK_MSG_ID_LOG_REQUEST_LIST: on_log_request_list(msg); break;
    case MAVLINK_MSG_ID_LOG_REQUEST_DATA: on_log_request_data(msg); break;
    case MAVLINK_MSG_ID_LOG_REQUEST_END: {
      mavlink_log_request_end_t r;
      mavlink_msg_log_request_end_decode(&msg, &r);
      if (for_us(r.target_system, r.target_component)) clear_transfers();
      break;
    }
    case MAVLINK_MSG_ID_LOG_ERASE: {
      mavlink_log_erase_t r;
      mavlink_msg_log_erase_decode(&msg, &r);
      if (!for_us(r.target_system, r.target_component)) break;
      if (!allowed(A_LOG_ERASE)) {
        char why[STATUSTEXT_LEN + 1];
        refuse(A_LOG_ERASE, why);
        status(why, MAV_SEVERITY_WARNING);
        break;
      }
      clear_transfers();
      logs_.erase();
      status("logs erased", MAV_SEVERITY_INFO);
      break;
    }
    default: break;
  }
}

void Firmware::on_param_read(const mavlink_message_t &msg) {
  mavlink_param_request_read_t r;
  mavlink_msg_param_request_read_decode(&msg, &r);
  if (!for_us(r.target_system, r.target_component)) return;
  char text[STATUSTEXT_LEN + 1];
  int index = r.param_index;
  if (index >= 0) {
    if (index >= N_PARAMS) {
      snprintf(text, sizeof text, "parameter #%d: index out of range 0 .. %d", index, N_PARAMS - 1);
      status(text, MAV_SEVERITY_WARNING);
      return;
    }
  } else {
    index = param_index(r.param_id, sizeof r.param_id);
    if (index < 0) {
      snprintf(text, sizeof text, "parameter %.16s: unknown parameter", r.param_id);
      status(text, MAV_SEVERITY_WARNING);
      return;
    }
  }
  mavlink_message_t out;
  param_value(index, out);
  reply(out);
}

void Firmware::on_param_set(const mavlink_message_t &msg) {
  mavlink_param_set_t r;
  mavlink_msg_param_set_decode(&msg, &r);
  if (!for_us(r.target_system, r.target_component)) return;
  char text[STATUSTEXT_LEN + 1];
  const int index = param_index(r.param_id, sizeof r.param_id);
  if (index < 0) {
    snprintf(text, sizeof text, "parameter %.16s: unknown parameter", r.param_id);
    status(text, MAV_SEVERITY_WARNING);
    return;
  }
  if (!allowed(A_PARAM_WRITE)) {
    char why[STATUSTEXT_LEN + 1];
    refuse(A_PARAM_WRITE, why);
    snprintf(text, sizeof text, "%s: %s", PARAMS[index].name, why);
    status(text, MAV_SEVERITY_WARNING);
  } else {
    const ParamCheck why = param_check(index, r.param_value);  // the table's type decides
    if (why == ParamCheck::OK) {
      params_.v[index] = PARAMS[index].is_int ? static_cast<float>(static_cast<int32_t>(r.param_value))
                                               : r.param_value;
      persist();
    } else {
      param_reason(index, r.param_value, why, text, sizeof text);
      status(text, MAV_SEVERITY_WARNING);
    }
  }
  mavlink_message_t out;
  param_value(index, out);
  reply(out);
}

uint8_t Firmware::command(uint16_t cmd, float param1, char *why, int *after) {
  why[0] = '\0';
  *after = 0;
  switch (cmd) {
    case MAV_CMD_COMPONENT_ARM_DISARM:
      return (param1 >= 0.5f ? cmd_arm(why) : cmd_disarm(why)) ? MAV_RESULT_ACCEPTED
                                                             : MAV_RESULT_TEMPORARILY_REJECTED;
    case MAV_CMD_MISSION_START:
      return cmd_start(why) ? MAV_RESULT_ACCEPTED : MAV_RESULT_TEMPORARILY_REJECTED;
    case MAV_CMD_NAV_RETURN_TO_LAUNCH:
      cmd_abort();
      return MAV_RESULT_ACCEPTED;
    case MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN:
      if (static_cast<int>(param1) != 1) return MAV_RESULT_UNSUPPORTED;
      if (!allowed(A_REBOOT)) {
        refuse(A_REBOOT, why);
        return MAV_RESULT_TEMPORARILY_REJECTED;
      }
      reboot_pending_ = true;  // once the ACK has left
      return MAV_RESULT_ACCEPTED;
    case MAV_CMD_REQUEST_MESSAGE:
      if (static_cast<int>(param1) == MAVLINK_MSG_ID_AUTOPILOT_VERSION) *after = 1;
      else if (static_cast<int>(param1) == MAVLINK_MSG_ID_HEARTBEAT) *after = 2;
      else return MAV_RESULT_UNSUPPORTED;
      return MAV_RESULT_ACCEPTED;
    case MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
      *after = 1;
      return MAV_RESULT_ACCEPTED;
    default:
      return MAV_RESULT_UNSUPPORTED;
  }
}

void Firmware::on_command(const mavlink_message_t &msg) {
  mavlink_command_long_t c;
  mavlink_msg_command_long_decode(&msg, &c);
  if (!for_us(c.target_system, c.target_component)) return;
  char why[STATUSTEXT_LEN + 1];
  int after = 0;
  const uint8_t result = command(c.command, c.param1, why, &after);
  if (why[0]) status(why, MAV_SEVERITY_WARNING);
  mavlink_command_ack_t ack{};
  ack.command = c.command;
  ack.result = result;
  ack.target_system = msg.sysid;
  ack.target_component = msg.compid;
  mavlink_message_t out;
  mavlink_msg_command_ack_encode_status(AGENT_SYSID, AGENT_COMPID, &tx_status_, &out, &ack);
  reply(out);
  if (after == 1) autopilot_version();
  else if (after == 2) heartbeat();
}

void Firmware::on_setup_signing(const mavlink_message_t &msg) {
  mavlink_setup_signing_t s;
  mavlink_msg_setup_signing_decode(&msg, &s);
  if (!for_us(s.target_system, s.target_component)) return;
  if (!allowed(A_SIGNING_SETUP)) {
    char why[STATUSTEXT_LEN + 1];
    refuse(A_SIGNING_SETUP, why);
    status(why, MAV_SEVERITY_WARNING);
    return;
  }
  bool zero = true;
  for (uint8_t b : s.secret_key) zero &= b == 0;
  if (zero) {
    signing_off();
    persist();
    status("signing disabled", MAV_SEVERITY_INFO);
    return;
  }
  const uint64_t ts = s.initial_timestamp > signing_.timestamp ? s.initial_timestamp : signing_.timestamp;
  signing_on(s.secret_key, ts);
  persist();
  status("signing key installed", MAV_SEVERITY_INFO);
}

void Firmware::on_log_request_list(const mavlink_message_t &msg) {
  mavlink_log_request_list_t r;
  mavlink_msg_log_request_list_decode(&msg, &r);
  if (!for_us(r.target_system, r.target_component)) return;
  uint32_t sizes[3] = {0, logs_.size(1), logs_.size(2)};
  uint16_t n = 0, last = 0;
  for (uint16_t id = 1; id <= 2; ++id)
    if (sizes[id]) { ++n; last = id; }
  mavlink_message_t out;
  mavlink_log_entry_t e{};
  if (n == 0) {
    mavlink_msg_log_entry_encode_status(AGENT_SYSID, AGENT_COMPID, &tx_status_, &out, &e);
    reply(out);
    return;
  }
  for (uint16_t id = 1; id <= 2; ++id) {
    if (!sizes[id] || id < r.start || id > r.end) continue;
    e.id = id;
    e.num_logs = n;
    e.last_log_num = last;
    e.size = sizes[id];
    mavlink_msg_log_entry_encode_status(AGENT_SYSID, AGENT_COMPID, &tx_status_, &out, &e);
    reply(out);
  }
}

void Firmware::on_log_request_data(const mavlink_message_t &msg) {
  mavlink_log_request_data_t r;
  mavlink_msg_log_request_data_decode(&msg, &r);
  if (!for_us(r.target_system, r.target_component)) return;
  if (!allowed(A_LOG_READ)) {
    char why[STATUSTEXT_LEN + 1];
    refuse(A_LOG_READ, why);
    status(why, MAV_SEVERITY_WARNING);
    return;
  }
  if ((r.id != 1 && r.id != 2) || logs_.size(r.id) == 0) {
    char text[STATUSTEXT_LEN + 1];
    snprintf(text, sizeof text, "no log %u", static_cast<unsigned>(r.id));
    status(text, MAV_SEVERITY_WARNING);
    return;
  }
  if (n_requests_ >= ada::MAX_LOG_REQUESTS) return;
  const uint64_t end = static_cast<uint64_t>(r.ofs) + r.count;
  LogRequest &q = requests_[(req_head_ + n_requests_) % ada::MAX_LOG_REQUESTS];
  q.id = r.id;
  q.ofs = r.ofs;
  q.end = end > 0xFFFFFFFFull ? 0xFFFFFFFFu : static_cast<uint32_t>(end);
  ++n_requests_;
  tel_next_ = -1;  // no telemetry during a transfer
}

}  // namespace ada
