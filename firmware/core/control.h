// The depth controller, in the two arithmetic flavours (ada_ground/control is the reference):
//
//   paper          eqs. 4, 6, 7, 11, 13 as printed; normalised memberships; projection.
//                  The Python reference computes in float64, this firmware in float.
//   ada-affl-2017  the published sketch's arithmetic in float, operation for operation
//                  as ada_ground/control/law.py law_2017 (bit for bit on IEEE single).
//
// The desired profile and the step budget are computed in double, as the reference does
// (a handful of soft-double operations per loop).
#pragma once

#include <stdint.h>

#include "params.h"

namespace ada {

enum Personality : uint8_t { PERS_PAPER = 0, PERS_AFFL_2017 = 1 };

constexpr int MAX_FUZZY = 15;

struct CtlState {
  float x1, x2;  // observer on z: x1 ~ z, x2 ~ z'
  float y1, y2;  // observer on z': y2 ~ z''
  float d[MAX_FUZZY];  // D (paper: N/s; 2017: the sketch's m/s^3)
  void reset();
};

struct CtlOut {
  float zdot_m_s, zddot_m_s2, z_d_m, sigma_m_s2;
  float d_hat_n_s;  // the paper's d_hat of eq. 6
  float alpha_cmd_deg;
};

struct Desired {
  double z, z1, z2, z3;  // z_d and its first three derivatives
};
Desired desired(int kind, double t_s, double depth_m, double ampl_m, double period_s);

// Steps that fit into loop k at `rate` steps/s (62 or 63 at 2500/s).
int32_t step_budget(int32_t k_loop, float rate_steps_s);

// Gear angle [deg] of the step counter (exact in float).
float gamma_of_count(int32_t count);

// One control loop of a dive (dive loop k_loop) on depth z_m with the motor at `count`;
// returns the signed motor steps for this loop and fills `out`.
int32_t control_loop(Personality pers, CtlState &cs, const Params &p, float z_m, int32_t k_loop,
                     int32_t count, CtlOut &out);

}  // namespace ada
