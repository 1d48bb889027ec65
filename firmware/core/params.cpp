#include "params.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

namespace ada {

using facts::PARAMS;

ParamCheck param_check(int index, float value) {
  const facts::ParamRow &p = PARAMS[index];
  const double v = value;
  if (!isfinite(v)) return ParamCheck::NOT_FINITE;
  if (p.is_int) {
    // compared in double: converting a float beyond the integer's range is undefined
    if (trunc(v) != v) return ParamCheck::NOT_WHOLE;
    if (p.n_choices) {
      bool found = false;
      for (int i = 0; i < p.n_choices; ++i) found |= (static_cast<double>(p.choices[i]) == v);
      if (!found) return ParamCheck::NOT_ALLOWED;
    }
  }
  if (!(p.min <= v && v <= p.max)) return ParamCheck::OUT_OF_RANGE;
  if (index == facts::P_LOG_RATE) {
    const double q = facts::LOOP_RATE_HZ / v;
    if (fabs(q - nearbyint(q)) > static_cast<double>(1) / 1000000) return ParamCheck::LOG_RATE;
  }
  return ParamCheck::OK;
}

void param_reason(int index, float value, ParamCheck why, char *out, int cap) {
  const facts::ParamRow &p = PARAMS[index];
  const char *what = "is out of range";
  switch (why) {
    case ParamCheck::NOT_FINITE: what = "is not finite"; break;
    case ParamCheck::NOT_WHOLE: what = "is not a whole number"; break;
    case ParamCheck::NOT_ALLOWED: what = "is not allowed"; break;
    case ParamCheck::LOG_RATE: what = "does not divide the 40 Hz loop"; break;
    default: break;
  }
  // integers and thousandths only: the board's printf may lack %f
  long milli = isfinite(value) ? lround(static_cast<double>(value) * 1000.0) : 0;
  const char *sign = milli < 0 ? "-" : "";
  milli = labs(milli);
  snprintf(out, cap, "%s: %s%ld.%03ld %s", p.name, sign, milli / 1000, milli % 1000, what);
}

int param_index(const char *name, int len) {
  int n = 0;
  while (n < len && n < 16 && name[n] != '\0') ++n;
  for (int i = 0; i < N_PARAMS; ++i) {
    if (static_cast<int>(strlen(PARAMS[i].name)) == n && memcmp(PARAMS[i].name, name, n) == 0)
      return i;
  }
  return -1;
}

void Params::set_defaults(bool affl_2017) {
  for (int i = 0; i < N_PARAMS; ++i) v[i] = PARAMS[i].def;
  if (affl_2017) {
    for (int i = 0; i < facts::N_FACTORY_2017; ++i)
      v[facts::FACTORY_2017[i].index] = facts::FACTORY_2017[i].value;
  }
}

int Params::log_decimation() const {
  return static_cast<int>(lround(facts::LOOP_RATE_HZ / static_cast<double>(v[facts::P_LOG_RATE])));
}

}  // namespace ada
