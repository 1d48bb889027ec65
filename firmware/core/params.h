// The parameter table (generated from firmware_protocol/params.py) and its checks.
#pragma once

#include <stdint.h>

#include "config.h"

namespace ada {

using facts::N_PARAMS;

enum class ParamCheck : uint8_t { OK, NOT_FINITE, NOT_WHOLE, NOT_ALLOWED, OUT_OF_RANGE, LOG_RATE };

// check_value of firmware_protocol.params: finite, whole and one of the choices for INT32,
// within [min, max] (in double), and LOG_RATE dividing the 40 Hz loop.
ParamCheck param_check(int index, float value);

// "NAME: why" (the Python ParamError text), at most `cap` bytes with the NUL.
void param_reason(int index, float value, ParamCheck why, char *out, int cap);

// Index of `name` (up to 16 bytes, NUL-padded or not), or -1.
int param_index(const char *name, int len);

struct Params {
  float v[N_PARAMS];
  void set_defaults(bool affl_2017);  // the table, with the ada-affl-2017 overlay
  float operator[](int i) const { return v[i]; }
  int as_int(int i) const { return static_cast<int>(v[i]); }
  int log_decimation() const;       // 40 / LOG_RATE (20 at 2 Hz)
};

}  // namespace ada
