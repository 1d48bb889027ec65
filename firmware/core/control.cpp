#include "control.h"

#include <math.h>

namespace ada {

using namespace facts;

void CtlState::reset() {
  x1 = x2 = y1 = y2 = 0.0f;
  for (float &v : d) v = 0.0f;
}

Desired desired(int kind, double t_s, double depth_m, double ampl_m, double period_s) {
  if (kind == 1) {  // sine
    const double w = 2.0 * PI / period_s;
    const double s = sin(w * t_s);
    const double c = cos(w * t_s);
    return {depth_m + ampl_m * s, ampl_m * w * c, -ampl_m * w * w * s, -ampl_m * w * w * w * c};
  }
  if (kind == 2) {  // steps
    const double phase = fmod(t_s, period_s) / period_s;
    return {depth_m + (phase >= 0.5 ? ampl_m : 0.0), 0.0, 0.0, 0.0};
  }
  return {depth_m, 0.0, 0.0, 0.0};  // hold, isobar
}

int32_t step_budget(int32_t k_loop, float rate_steps_s) {
  const double r = rate_steps_s;
  return static_cast<int32_t>(floor((k_loop + 1) * r * DT_S) - floor(k_loop * r * DT_S));
}

float gamma_of_count(int32_t count) { return static_cast<float>(count) * STEP_DEG - ALPHA_MAX_DEG; }

static inline float clampf(float x, float lo, float hi) { return x < lo ? lo : (x > hi ? hi : x); }

// --- paper (float) -----------------------------------------------------------------------
static void smo_stage(float &x1, float &x2, float x, float rho, float tau, float dt) {
  const float sat = clampf(x1 - x, -1.0f, 1.0f);
  x1 = x1 - dt * rho * sat;
  x2 = x2 + (dt / tau) * (-x2 - rho * sat);
}

static void memberships_paper(float sigma, float width, int n, float *psi) {
  const float step = 4.0f * width / static_cast<float>(n - 1);
  for (int i = 0; i < n; ++i) psi[i] = 0.0f;
  const float pos = (sigma + 2.0f * width) / step;
  if (!(pos > 0.0f)) {  // also a NaN sigma: the first shoulder, never an index from NaN
    psi[0] = 1.0f;
    return;
  }
  if (pos >= static_cast<float>(n - 1)) {
    psi[n - 1] = 1.0f;
    return;
  }
  const int i = static_cast<int>(pos);
  const float frac = pos - static_cast<float>(i);
  const float w_lo = 1.0f - frac;
  const float total = w_lo + frac;
  psi[i] = w_lo / total;
  if (i + 1 < n) psi[i + 1] = frac / total;
}

// eq. 11 with the projection of eq. 13 (ada_ground/control/adaptive.py)
static void adapt_projected(float *d, const float *psi, int n, float phi, float sigma, float delta,
                            float dt) {
  float norm2 = 0.0f, dot = 0.0f;
  for (int i = 0; i < n; ++i) {
    norm2 += d[i] * d[i];
    dot += d[i] * psi[i];
  }
  const float g = phi * sigma;
  const bool project = delta > 0.0f && norm2 >= delta * delta && g * dot > 0.0f;
  const float coef = project ? dot / norm2 : 0.0f;
  for (int i = 0; i < n; ++i) d[i] += dt * g * (psi[i] - coef * d[i]);
  if (delta > 0.0f) {
    norm2 = 0.0f;
    for (int i = 0; i < n; ++i) norm2 += d[i] * d[i];
    if (norm2 > delta * delta) {
      const float scale = delta / sqrtf(norm2);
      for (int i = 0; i < n; ++i) d[i] *= scale;
    }
  }
}

static int32_t law_paper(CtlState &cs, const Params &p, float z_m, const Desired &des, float gamma,
                         int32_t count, int32_t budget, CtlOut &out) {
  const float dt = static_cast<float>(DT_S);
  const float zd = static_cast<float>(des.z), zd1 = static_cast<float>(des.z1);
  const float zd2 = static_cast<float>(des.z2), zd3 = static_cast<float>(des.z3);
  smo_stage(cs.x1, cs.x2, z_m, p[P_OBS_RHO], p[P_OBS_TAU], dt);
  smo_stage(cs.y1, cs.y2, cs.x2, p[P_OBS_RHO], p[P_OBS_TAU], dt);
  const float lam = p[P_CTRL_LAMBDA];
  const float e0 = z_m - zd, e1 = cs.x2 - zd1, e2 = cs.y2 - zd2;
  const float sigma = e2 + 2.0f * lam * e1 + lam * lam * e0;  // eq. 7
  float d_hat = 0.0f;
  if (p.as_int(P_CTRL_KIND) == 1) {
    const int n = p.as_int(P_CTRL_FUZZ_N);
    float psi[MAX_FUZZY];
    memberships_paper(sigma, p[P_CTRL_FUZZ_W], n, psi);
    for (int i = 0; i < n; ++i) d_hat += cs.d[i] * psi[i];  // eq. 6
    adapt_projected(cs.d, psi, n, p[P_CTRL_PHI], sigma, p[P_CTRL_DELTA], dt);
  }
  const float m = p[P_MODEL_MASS];
  const float arg = p[P_CTRL_ALPHA] * p[P_MODEL_RHO] * G_M_S2;
  const float v = V_STROKE_M3 * gamma / ALPHA_MAX_DEG;
  const float u = v + (-m * (zd3 - 3.0f * lam * e2 - 3.0f * lam * lam * e1 - lam * lam * lam * e0) +
                       d_hat) / arg;  // eq. 4
  const float alpha = clampf(u / V_STROKE_M3 * ALPHA_MAX_DEG, -ALPHA_MAX_DEG, ALPHA_MAX_DEG);
  out = {cs.x2, cs.y2, zd, sigma, d_hat, alpha};
  // the nearest whole number of steps towards the target, at most the budget
  if (!(alpha == alpha)) return 0;  // NaN (a NaN gain or depth): the motor holds
  if (alpha <= -ALPHA_MAX_DEG) return -(count < budget ? count : budget);
  const int32_t n = static_cast<int32_t>(nearbyintf(fabsf(alpha - gamma) / STEP_DEG));
  const int32_t k = n < budget ? n : budget;
  return alpha > gamma ? k : -k;
}

// --- ada-affl-2017 (float, the sketch's order of operations) --------------------------------
static void smo_stage_2017(float &x1, float &x2, float x, float rho, float tau, float dt) {
  float sat = clampf(x1 - x, -1.0f, 1.0f);
  x1 = x1 - dt * rho * sat;
  sat = clampf(x1 - x, -1.0f, 1.0f);  // the sketch updates x2 with the new x1
  x2 = x2 + (dt / tau) * (-x2 - rho * sat);
}

static void memberships_2017(float s, float width, float *psi) {
  float dc[11];
  for (int i = 0; i < 11; ++i) dc[i] = width * DC_2017[i];
  if (dc[0] < s && s < dc[1]) psi[0] = (s - dc[0]) / (dc[1] - dc[0]);
  else if (dc[1] <= s && s <= dc[2]) psi[0] = 1.0f;
  else if (dc[2] < s && s < dc[3]) psi[0] = (dc[3] - s) / (dc[3] - dc[2]);
  else psi[0] = 0.0f;
  for (int n = 1; n < 6; ++n) {
    const float a = dc[n + 1], b = dc[n + 2], c = dc[n + 3];
    if (a < s && s <= b) psi[n] = (s - a) / (b - a);
    else if (b < s && s < c) psi[n] = (c - s) / (c - b);
    else psi[n] = 0.0f;
  }
  if (dc[7] < s && s < dc[8]) psi[6] = (s - dc[7]) / (dc[8] - dc[7]);
  else if (dc[8] <= s && s <= dc[9]) psi[6] = 1.0f;
  else if (dc[9] < s && s < dc[10]) psi[6] = (dc[10] - s) / (dc[10] - dc[9]);
  else psi[6] = 0.0f;
}

static int32_t law_2017(CtlState &cs, const Params &p, float z_m, const Desired &des, float gamma,
                        int32_t count, int32_t budget, CtlOut &out) {
  const float dt = 0.025f;
  const float zd = static_cast<float>(des.z), zd1 = static_cast<float>(des.z1);
  const float zd2 = static_cast<float>(des.z2), zd3 = static_cast<float>(des.z3);
  smo_stage_2017(cs.x1, cs.x2, z_m, p[P_OBS_RHO], p[P_OBS_TAU], dt);
  smo_stage_2017(cs.y1, cs.y2, cs.x2, p[P_OBS_RHO], p[P_OBS_TAU], dt);
  const float lam = p[P_CTRL_LAMBDA];
  const float e = z_m - zd, ed = cs.x2 - zd1, edd = cs.y2 - zd2;
  const float s = edd + 2.0f * lam * ed + lam * lam * e;
  float d_hat = 0.0f;
  const float m = p[P_MODEL_MASS];
  if (p[P_CTRL_KIND] == 1.0f) {
    float psi[N_2017];
    memberships_2017(s, p[P_CTRL_FUZZ_W], psi);
    const float phi_s = p[P_CTRL_PHI] / m;
    for (int i = 0; i < N_2017; ++i) d_hat += psi[i] * cs.d[i];
    for (int i = 0; i < N_2017; ++i) cs.d[i] = cs.d[i] - dt * phi_s * s * psi[i];
  }
  const float stroke = A_MEMBRANE_M2 * H_MAX_M;
  const float amax = ALPHA_MAX_DEG;
  const float v_act = stroke * gamma / amax;
  const float v_w = v_act - (m / (p[P_CTRL_ALPHA] * p[P_MODEL_RHO] * G_M_S2)) *
                                (zd3 - 3.0f * lam * edd - 3.0f * lam * lam * ed - lam * lam * lam * e +
                                 d_hat);
  float alpha = v_w / stroke;  // a fraction of the stroke, then used as degrees (the quirk)
  alpha = alpha < -amax ? -amax : (alpha > amax ? amax : alpha);
  out = {cs.x2, cs.y2, zd, s, static_cast<float>(-static_cast<double>(m) * d_hat), alpha};
  // the sketch's stepping rule: n = 6 floor(|alpha - gamma| 256 / 18), then n + 1 steps
  if (!(alpha == alpha)) return 0;
  if (alpha <= -amax) return -(count < budget ? count : budget);
  if (alpha == gamma) return 0;
  const int32_t n = 6 * static_cast<int32_t>(floorf(fabsf(alpha - gamma) * 256.0f / 18.0f));
  const int32_t k = (n + 1) < budget ? (n + 1) : budget;
  return alpha > gamma ? k : -k;
}

int32_t control_loop(Personality pers, CtlState &cs, const Params &p, float z_m, int32_t k_loop,
                     int32_t count, CtlOut &out) {
  const Desired des = desired(p.as_int(P_PROF_KIND), k_loop * DT_S, p[P_PROF_DEPTH], p[P_PROF_AMPL],
                              p[P_PROF_PERIOD]);
  const int32_t budget = step_budget(k_loop, p[P_ACT_STEP_RATE]);
  const float gamma = gamma_of_count(count);
  if (pers == PERS_AFFL_2017) return law_2017(cs, p, z_m, des, gamma, count, budget, out);
  return law_paper(cs, p, z_m, des, gamma, count, budget, out);
}

}  // namespace ada
