// Every fixed-size buffer of the core, sized here with its byte budget (no heap).
//
//   RAM log          RAMLOG_CAPACITY x (float z + uint16 step count)     15 360 B
//   v1 record buffer V1_RECORDS x (float zdot + float alpha)               1 024 B
//   reply ring       REPLY_RING_BYTES (packed frames waiting to go out)    1 024 B
//   log requests     MAX_LOG_REQUESTS x 12 B                                 384 B
//   MAVLink parser   2 x mavlink_message_t (291 B) + status                 ~640 B
//   TX staging       one mavlink_message_t + one packed frame (280 B)       ~580 B
//   store image      STORE_SLOT_BYTES (built on the stack only while saving)  512 B
//   signing streams  MAVLINK_MAX_SIGNING_STREAMS (8) x 9 B                    74 B
//   telemetry, parameters, controller and dive state                       ~400 B
//   total                                                             ~20 KB of 64 KB
#pragma once

#include <stdint.h>

#include "ada_facts.h"  // generated at build time from firmware_protocol and ada_ground.control

namespace ada {

constexpr uint32_t LOOP_US = 25000;                 // the 40 Hz loop
constexpr int RAMLOG_CAPACITY = facts::LOG_CAPACITY_LOOPS;  // 2560 samples, 64 s
constexpr int V1_RECORDS = facts::V1_N_RECORDS;    // 128
constexpr int EEPROM_BYTES = 2048;
constexpr int REPLY_RING_BYTES = 1024;
constexpr int MAX_LOG_REQUESTS = facts::MAX_LOG_REQUESTS;  // 32
constexpr int STORE_SLOT_BYTES = 512;
constexpr int MAX_SIGNING_STREAMS = 8;
constexpr int STATUSTEXT_LEN = 50;

// Floating constants that are not exact in a float are written as long double literals
// (L) and kept in doubles: Teensyduino compiles with -fsingle-precision-constant, which
// makes every literal without a suffix a float (M_PI among them), so the board would
// compute other values than the SITL. A double's value is exact in a long double.
constexpr double PI = 0x1.921fb54442d18p+1L;  // the double nearest pi, M_PI's value

}  // namespace ada
