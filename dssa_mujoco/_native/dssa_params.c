// From the [damper] table's numbers to a damper: the checks and the derived
// constants.  The keys, defaults and valid ranges are those of the Python
// parameter classes (dssa_keys.h is generated from them); the derivation
// mirrors HydraulicParams's documentation in dssa_mujoco/damper/damper_params.py.

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "dssa_core.h"
#include "dssa_keys.h"

int dssa_param_count(void) { return DSSA_NPARAM; }

void dssa_param_defaults(double* values) {
  for (int i = 0; i < DSSA_NKEY; i++) {
    for (int j = 0; j < dssa_keys[i].count; j++) {
      values[dssa_keys[i].index + j] = dssa_keys[i].defaults[j];
    }
  }
}

// Offsets within a block of hydraulic keys (hydraulic.* or passive.*).
#define H(key) (DSSA_K_HYDRAULIC_##key - DSSA_K_HYDRAULIC_PISTON_DIAMETER_M)
#define PASSIVE_OFFSET (DSSA_K_PASSIVE_PISTON_DIAMETER_M - DSSA_K_HYDRAULIC_PISTON_DIAMETER_M)
#define NHYDRAULIC (DSSA_K_LINEAR_C_REBOUND_NS_PER_M - DSSA_K_HYDRAULIC_PISTON_DIAMETER_M)

static int fail(char* error, int size, const char* key, double value, const char* why) {
  if (error && size > 0) {
    snprintf(error, size, "%s = %.15g %s", key, value, why);
  }
  return -1;
}

// Each value of the keys [first, first + count) of the vector within its
// valid range; v holds those values from index `first`.
static int check_ranges(const double* v, int first, int count, char* error, int size) {
  for (int i = 0; i < DSSA_NKEY; i++) {
    const dssa_key_info* k = &dssa_keys[i];
    if (k->index < first || k->index >= first + count) continue;
    for (int j = 0; j < k->count; j++) {
      double x = v[k->index - first + j];
      char why[96];
      if (!isfinite(x)) {
        return fail(error, size, k->name, x, "must be finite");
      }
      if (k->lo_open ? !(x > k->lo) : !(x >= k->lo)) {
        snprintf(why, sizeof(why), "must be %s %.15g", k->lo_open ? ">" : ">=", k->lo);
        return fail(error, size, k->name, x, why);
      }
      if (k->hi_open ? !(x < k->hi) : !(x <= k->hi)) {
        snprintf(why, sizeof(why), "must be %s %.15g", k->hi_open ? "<" : "<=", k->hi);
        return fail(error, size, k->name, x, why);
      }
      if (fabs(x) > DSSA_MAGNITUDE_MAX) {
        return fail(error, size, k->name, x, "is beyond any vehicle (|value| <= 1e12)");
      }
    }
  }
  return 0;
}

// The checks that involve several keys of one block of hydraulic values
// (HydraulicParams.problems and ValveParams.problems).
static int check_hydraulic(const double* h, const char* prefix, char* error, int size) {
  char key[128];
  static const struct {
    int crack;
    const char* name;
  } valves[] = {
    {H(PISTON_VALVE_REBOUND_CRACK_PA), "piston_valve.rebound"},
    {H(PISTON_VALVE_COMPRESSION_CRACK_PA), "piston_valve.compression"},
    {H(BODY_VALVE_REBOUND_CRACK_PA), "body_valve.rebound"},
    {H(BODY_VALVE_COMPRESSION_CRACK_PA), "body_valve.compression"},
  };
  if (h[H(ROD_DIAMETER_M)] >= h[H(PISTON_DIAMETER_M)]) {
    snprintf(key, sizeof(key), "%s.rod_diameter_m", prefix);
    return fail(error, size, key, h[H(ROD_DIAMETER_M)],
                "must be smaller than piston_diameter_m");
  }
  if (h[H(GAS_PRECHARGE_PA)] <= h[H(ATMOSPHERIC_PRESSURE_PA)]) {
    snprintf(key, sizeof(key), "%s.gas_precharge_Pa", prefix);
    return fail(error, size, key, h[H(GAS_PRECHARGE_PA)],
                "must exceed the atmospheric pressure (absolute pressures)");
  }
  double rod = M_PI / 4 * (h[H(ROD_DIAMETER_M)] * h[H(ROD_DIAMETER_M)])
               * h[H(COMPRESSION_CHAMBER_LENGTH_M)];
  if (h[H(GAS_VOLUME_M3)] <= rod) {
    snprintf(key, sizeof(key), "%s.gas_volume_m3", prefix);
    return fail(error, size, key, h[H(GAS_VOLUME_M3)],
                "is smaller than the rod volume of a full compression stroke");
  }
  for (int i = 0; i < 4; i++) {
    int c = valves[i].crack;
    if (h[c + 1] <= h[c]) {  // full_open_Pa follows crack_Pa
      snprintf(key, sizeof(key), "%s.%s.full_open_Pa", prefix, valves[i].name);
      return fail(error, size, key, h[c + 1], "must exceed crack_Pa");
    }
  }
  return 0;
}

static int check_piecewise(const double* v, char* error, int size) {
  static const struct {
    int knees;
    const char* name;
  } sides[] = {
    {DSSA_K_PIECEWISE_REBOUND_KNEES_MPS, "piecewise.rebound_knees_mps"},
    {DSSA_K_PIECEWISE_COMPRESSION_KNEES_MPS, "piecewise.compression_knees_mps"},
  };
  for (int i = 0; i < 2; i++) {
    const double* k = v + sides[i].knees;
    if (!(k[0] < k[1])) {
      return fail(error, size, sides[i].name, k[1], "must be two increasing velocities");
    }
  }
  return 0;
}

int dssa_check_params(int mode, const double* values, const uint8_t* given, char* error,
                      int size) {
  double v[DSSA_NPARAM];
  if (mode < 0 || mode >= DSSA_NMODE) {
    return fail(error, size, "mode", mode, "is not a damper mode");
  }
  memcpy(v, values, sizeof(v));
  for (int i = 0; i < NHYDRAULIC; i++) {  // passive.* not given: the hydraulic value
    int p = DSSA_K_PASSIVE_PISTON_DIAMETER_M + i;
    if (!given || !given[p]) v[p] = v[DSSA_K_HYDRAULIC_PISTON_DIAMETER_M + i];
  }
  if (check_ranges(v, 0, DSSA_NPARAM, error, size)) return -1;
  if (check_hydraulic(v + DSSA_K_HYDRAULIC_PISTON_DIAMETER_M, "hydraulic", error, size)) {
    return -1;
  }
  if (mode == DSSA_MODE_PASSIVE
      && check_hydraulic(v + DSSA_K_PASSIVE_PISTON_DIAMETER_M, "passive", error, size)) {
    return -1;
  }
  return check_piecewise(v, error, size);
}

// rho / (2 Cd^2 A_port^2) of a port, Pa s^2/m^6.
static double port_coefficient(double area, double rho, double cd) {
  return rho / (2.0 * cd * cd * (area * area));
}

// A valve law (dssa_valve_flow) from crack_Pa, full_open_Pa, max_flow_m3ps,
// port_area_m2; with_port = 0: the valve alone (its port shared with a bleed).
static void valve_law(const double* p, double rho, double cd, int with_port, double* law) {
  double crack = p[0], full = p[1], q_m = p[2];
  double a = with_port ? port_coefficient(p[3], rho, cd) : 0.0;
  law[DSSA_P_CR] = crack;
  law[DSSA_B] = (full - crack) / q_m;
  law[DSSA_A] = a;
  law[DSSA_DP_FULL] = full + a * (q_m * q_m);
  law[DSSA_R_FULL] = a + full / (q_m * q_m);
}

// Effective area of two turbulent orifices in series: 1/A^2 = 1/A1^2 + 1/A2^2.
static double series_area(double a1, double a2) {
  if (a1 <= 0.0 || a2 <= 0.0) return 0.0;
  return a1 * a2 / sqrt(a1 * a1 + a2 * a2);
}

// The constants of the hydraulic kernels (HydraulicParams.constants).
static void hydraulic_constants(const double* h, int mode, dssa_hydraulic* c) {
  double rho = h[H(OIL_DENSITY_KG_PER_M3)], cd = h[H(DISCHARGE_COEFFICIENT)];
  double cd_k = cd * sqrt(2.0 / rho);
  double dp = h[H(PISTON_DIAMETER_M)], dr = h[H(ROD_DIAMETER_M)];
  double a_p = M_PI / 4 * (dp * dp), a_rod = M_PI / 4 * (dr * dr);
  double dp_t = h[H(LAMINAR_TRANSITION_PA)];
  memset(c, 0, sizeof(*c));
  c->a_p = a_p;
  c->a_r = a_p - a_rod;
  c->a_rod = a_rod;
  c->l_c = h[H(COMPRESSION_CHAMBER_LENGTH_M)];
  c->l_r = h[H(REBOUND_CHAMBER_LENGTH_M)];
  c->bulk = h[H(BULK_MODULUS_PA)];
  c->p_ref = h[H(GAS_PRECHARGE_PA)];
  c->dp_t = dp_t;
  c->p_vap = h[H(VAPOUR_PRESSURE_PA)];
  c->p_atm = h[H(ATMOSPHERIC_PRESSURE_PA)];
  c->p_g0 = h[H(GAS_PRECHARGE_PA)];
  c->v_g0 = h[H(GAS_VOLUME_M3)];
  c->n_gas = h[H(GAS_POLYTROPIC_INDEX)];
  c->cd_k = cd_k;
  valve_law(h + H(PISTON_VALVE_REBOUND_CRACK_PA), rho, cd, 0, c->piston_rebound);
  valve_law(h + H(PISTON_VALVE_COMPRESSION_CRACK_PA), rho, cd, 1, c->piston_compression);
  valve_law(h + H(BODY_VALVE_REBOUND_CRACK_PA), rho, cd, 1, c->body_rebound);
  valve_law(h + H(BODY_VALVE_COMPRESSION_CRACK_PA), rho, cd, 0, c->body_compression);
  c->ds_mode = mode == DSSA_MODE_DSSA ? DSSA_DS_STROKE
               : mode == DSSA_MODE_SOFT ? DSSA_DS_OPEN : DSSA_DS_CLOSED;
  c->ds_wh = h[H(ORIFICE_WIDTH_M)] * h[H(ORIFICE_HEIGHT_M)];
  c->ds_center = h[H(ORIFICE_CENTER_M)];
  c->ds_z1 = h[H(ORIFICE_SOFT_HALF_LENGTH_M)];
  c->ds_z2 = h[H(ORIFICE_TAPER_LENGTH_M)];
  c->f_coulomb = h[H(FRICTION_COULOMB_N)];
  c->c_viscous = h[H(FRICTION_VISCOUS_NS_PER_M)];
  c->v_smooth = h[H(FRICTION_SMOOTHING_MPS)];
  // each assembly: a bleed (orifice + its port) beside a valve, behind a shared port
  struct {
    int bleed, bleed_port, shared;
    double *k_bleed, *k_orifice, *port, *open_dp, *full_dp;
  } assembly[2] = {
    {H(PISTON_VALVE_BLEED_AREA_M2), H(PISTON_VALVE_BLEED_PORT_AREA_M2),
     H(PISTON_VALVE_REBOUND_CRACK_PA), &c->piston_bleed, &c->piston_bleed_orifice,
     &c->piston_port, &c->piston_open_dp, &c->piston_full_dp},
    {H(BODY_VALVE_BLEED_AREA_M2), H(BODY_VALVE_BLEED_PORT_AREA_M2),
     H(BODY_VALVE_COMPRESSION_CRACK_PA), &c->body_bleed, &c->body_bleed_orifice,
     &c->body_port, &c->body_open_dp, &c->body_full_dp},
  };
  for (int i = 0; i < 2; i++) {
    const double* shared = h + assembly[i].shared;  // crack, full open, max flow, port area
    double bleed = series_area(h[assembly[i].bleed], h[assembly[i].bleed_port]);
    double a_port = port_coefficient(shared[3], rho, cd);
    double q[2];
    dssa_orifice_flow(shared[0], cd_k * bleed, dp_t, q);
    *assembly[i].k_bleed = cd_k * series_area(bleed, shared[3]);
    *assembly[i].k_orifice = cd_k * bleed;
    *assembly[i].port = a_port;
    *assembly[i].open_dp = shared[0] + a_port * (q[0] * q[0]);
    // fully open: the node drop at the valve's full opening, its flow and the bleed's
    // through the shared port
    dssa_orifice_flow(shared[1], cd_k * bleed, dp_t, q);
    double q_full = q[0] + shared[2];
    *assembly[i].full_dp = shared[1] + a_port * (q_full * q_full);
  }
}

int dssa_hydraulic_constants(int mode, const double* h, dssa_hydraulic* out, char* error,
                             int size) {
  if (mode != DSSA_MODE_DSSA && mode != DSSA_MODE_PASSIVE && mode != DSSA_MODE_SOFT
      && mode != DSSA_MODE_HARD) {
    return fail(error, size, "mode", mode, "is not a hydraulic mode");
  }
  if (check_ranges(h, DSSA_K_HYDRAULIC_PISTON_DIAMETER_M, NHYDRAULIC, error, size)
      || check_hydraulic(h, "hydraulic", error, size)) {
    return -1;
  }
  hydraulic_constants(h, mode, out);
  return 0;
}

int dssa_build_damper(int mode, const double* values, const uint8_t* given, dssa_damper* out,
                      char* error, int size) {
  double v[DSSA_NPARAM];
  if (dssa_check_params(mode, values, given, error, size)) return -1;
  memcpy(v, values, sizeof(v));
  for (int i = 0; i < NHYDRAULIC; i++) {
    int p = DSSA_K_PASSIVE_PISTON_DIAMETER_M + i;
    if (!given || !given[p]) v[p] = v[DSSA_K_HYDRAULIC_PISTON_DIAMETER_M + i];
  }
  const double* lin = v + DSSA_K_LINEAR_C_REBOUND_NS_PER_M;
  memset(out, 0, sizeof(*out));
  switch (mode) {
    case DSSA_MODE_DSSA:
    case DSSA_MODE_SOFT:
    case DSSA_MODE_HARD:
      out->kind = DSSA_HYDRAULIC;
      hydraulic_constants(v + DSSA_K_HYDRAULIC_PISTON_DIAMETER_M, mode, &out->h);
      break;
    case DSSA_MODE_PASSIVE:
      out->kind = DSSA_HYDRAULIC;
      hydraulic_constants(v + DSSA_K_PASSIVE_PISTON_DIAMETER_M, mode, &out->h);
      break;
    case DSSA_MODE_LINEAR:
      out->kind = DSSA_LINEAR;
      out->a[0] = lin[0];
      out->a[1] = lin[1];
      out->a[2] = lin[2];
      break;
    case DSSA_MODE_PIECEWISE:
      out->kind = DSSA_PIECEWISE;
      out->a[0] = v[DSSA_K_PIECEWISE_STATIC_FORCE_N];
      memcpy(out->a + 1, v + DSSA_K_PIECEWISE_REBOUND_KNEES_MPS, 5 * sizeof(double));
      memcpy(out->a + 6, v + DSSA_K_PIECEWISE_COMPRESSION_KNEES_MPS, 5 * sizeof(double));
      break;
    default:  // DSSA_MODE_TABLE: the caller sets the table
      out->kind = DSSA_TABLE;
  }
  return 0;
}
