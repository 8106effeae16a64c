// The damper's physics in C: Lee & Moon's twin-tube fluid-flow model in
// corrected form, and the algebraic dampers.  The only implementation of the
// hydraulic step: the engine plugin (dssa_plugin.c) steps it inside MuJoCo
// and the Python package calls it through ctypes (dssa_mujoco.damper._core).
//
// Units are SI throughout: m, s, N, Pa, m^3/s.  Strokes are positive in
// extension, forces tension positive.  docs/damper_model.md derives the
// equations; each function names the seed's equations it implements.

#ifndef DSSA_CORE_H_
#define DSSA_CORE_H_

#include <stdint.h>

#if defined(_WIN32)
#define DSSA_API __declspec(dllexport)
#else
#define DSSA_API __attribute__((visibility("default")))
#endif

// A valve law (valve_flow): cracking pressure, opening slope, port
// coefficient, total drop at full opening, fully-open coefficient.
enum { DSSA_P_CR, DSSA_B, DSSA_A, DSSA_DP_FULL, DSSA_R_FULL, DSSA_NVALVE };

// Modes of the displacement-sensitive orifice.
enum { DSSA_DS_CLOSED, DSSA_DS_STROKE, DSSA_DS_OPEN };

// The hydraulic model's constants; the same layout as the Python package's
// numpy dtype dssa_mujoco.damper.hydraulics.CONSTANTS.
typedef struct {
  double a_p;                  // piston area, m^2
  double a_r;                  // annular rebound-side area A_p - A_rod, m^2
  double a_rod;                // rod area, m^2
  double l_c;                  // compression chamber length at x = 0, m
  double l_r;                  // rebound chamber length at x = 0, m
  double bulk;                 // effective bulk modulus K, Pa
  double p_ref;                // reference pressure of the density law, Pa
  double dp_t;                 // laminar-turbulent transition pressure, Pa
  double p_vap;                // vapour pressure (cavitation floor), Pa
  double p_atm;                // atmospheric pressure, Pa
  double p_g0;                 // gas precharge at x = 0, Pa
  double v_g0;                 // gas volume at x = 0, m^3
  double n_gas;                // polytropic index
  double cd_k;                 // Cd sqrt(2 / rho), m/s per sqrt(Pa)
  double piston_bleed;         // Cd A_eff sqrt(2/rho) of the piston bleed path
  double piston_bleed_orifice; // Cd A_pb sqrt(2/rho) of the bleed orifice alone
  double piston_port;          // rho/(2 Cd^2 A_d1^2) of the shared rebound port
  double piston_open_dp;       // p_r - p_c at which the blow-off cracks, Pa
  double piston_rebound[DSSA_NVALVE];      // blow-off valve (opens for p_r > p_c)
  double piston_compression[DSSA_NVALVE];  // intake valve (opens for p_c > p_r)
  double body_bleed;           // Cd A_eff sqrt(2/rho) of the body bleed path
  double body_bleed_orifice;   // Cd A_bb sqrt(2/rho) of the bleed orifice alone
  double body_port;            // rho/(2 Cd^2 A_d3^2) of the shared compression port
  double body_open_dp;         // p_c - p_a at which the body blow-off cracks, Pa
  double body_rebound[DSSA_NVALVE];        // suction valve (opens for p_a > p_c)
  double body_compression[DSSA_NVALVE];    // body blow-off (opens for p_c > p_a)
  int64_t ds_mode;             // DSSA_DS_*
  double ds_wh;                // orifice full area w h, m^2
  double ds_center;            // orifice zone centre, m of stroke
  double ds_z1;                // soft half length z1, m
  double ds_z2;                // taper length z2, m
  double f_coulomb;            // Coulomb friction, N
  double c_viscous;            // viscous friction, N s/m
  double v_smooth;             // friction smoothing velocity, m/s
  double piston_full_dp;       // p_r - p_c at which the blow-off is fully open, Pa
  double body_full_dp;         // p_c - p_a at which the body blow-off is fully open, Pa
} dssa_hydraulic;

// Layout of the hydraulic workspace (coupled_step).
enum {
  DSSA_W_PC, DSSA_W_PR, DSSA_W_PA,  // committed pressures, Pa
  DSSA_W_FORCE,                     // rod force now, N
  DSSA_W_F_PRED,                    // predicted rod force at the next step's end, N
  DSSA_W_TANGENT,                   // d(F_pred)/dv, N s/m
  DSSA_W_CAV,                       // 1 while a chamber cavitates
  DSSA_W_PRED = 7,                  // predicted pressures (3)
  DSSA_W_SENS = 10,                 // their sensitivities to the stroke (3)
  DSSA_W_X_PRED = 13,               // stroke the prediction was made for (NaN: none)
  DSSA_W_STATUS = 14,               // 0 ok, 1 a pressure solve failed
  DSSA_W_NODE = 15,                 // the blow-offs' last nodes: drop s (-1: closed), the
                                    // assembly's drop, ds/d(dp); piston then body (6)
  DSSA_W_M = 21,                    // committed oil contents m_c, m_r and gas volume V_g (3)
  DSSA_WORKSPACE = 24
};

// Damper kinds.
enum { DSSA_HYDRAULIC, DSSA_LINEAR, DSSA_PIECEWISE, DSSA_TABLE };

// Any damper: its kind and what its force law needs.
typedef struct {
  int64_t kind;
  dssa_hydraulic h;        // DSSA_HYDRAULIC
  double a[11];            // DSSA_LINEAR: c_reb, c_comp, F0; DSSA_PIECEWISE: see core
  int64_t ntable;          // DSSA_TABLE: points of (tv, tf), tv increasing
  const double* tv;
  const double* tf;
} dssa_damper;

// Results of one step of a damper.
typedef struct {
  double force;            // rod force now, N
  double force_pred;       // predicted force at the coming step's end, N
  double tangent;          // d(force_pred)/dv, N s/m
  int ok;                  // 0 if a pressure solve failed
} dssa_step_result;

#ifdef __cplusplus
extern "C" {
#endif

// Flow laws (the valves module of the Python package documents them).
DSSA_API void dssa_orifice_flow(double dp, double k, double dp_t, double out[2]);
DSSA_API void dssa_valve_flow(double dp, const double* law, double out[2]);
DSSA_API void dssa_ds_orifice_area(double x, double wh, double x_center, double z1,
                                   double z2, double out[2]);
DSSA_API void dssa_shared_port_flow(double dp, double a_port, double k_bleed,
                                    const double* law, double dp_t, double dp_open,
                                    double k_series, double s_guess, double out[3]);

// Hydraulics.
DSSA_API void dssa_ds_area(const dssa_hydraulic* c, double x, double out[2]);
// The orifice area at each of the strokes x[0..n), m^2.
DSSA_API void dssa_ds_area_many(const dssa_hydraulic* c, const double* x, int64_t n,
                                double* area);
DSSA_API void dssa_piston_flow(const dssa_hydraulic* c, double dp, double x, double s_guess,
                               double out[4]);
DSSA_API void dssa_body_flow(const dssa_hydraulic* c, double dp, double s_guess,
                             double out[3]);
DSSA_API void dssa_density_ratio(const dssa_hydraulic* c, double p, double out[2]);
DSSA_API void dssa_oil_density_ratio(const dssa_hydraulic* c, double p, double out[2]);
DSSA_API double dssa_gas_volume(const dssa_hydraulic* c, double p_a);
DSSA_API double dssa_rod_force(const dssa_hydraulic* c, double p_c, double p_r, double v);
DSSA_API void dssa_friction(const dssa_hydraulic* c, double v, double out[2]);
// out: p_c, p_r, p_a, dpc/dx1, dpr/dx1, dpa/dx1, iterations, converged, s_p, s_b.
DSSA_API void dssa_implicit_step(const dssa_hydraulic* c, double pc0, double pr0, double pa0,
                                 double x0, double x1, double dt, double gc, double gr,
                                 double ga, double sp, double sb, double out[10]);
DSSA_API void dssa_coupled_step(const dssa_hydraulic* c, double* w, double x0, double x1,
                                double v, double dt);

// Drive the hydraulic damper through the stroke samples x[0..n) (step dt)
// from the workspace w; force[k] the rod force at each sample, the stroke
// rate of each step its backward difference.  Returns 0 if a solve failed.
DSSA_API int dssa_drive_hydraulic(const dssa_hydraulic* c, double* w, const double* x,
                                  int64_t n, double dt, double* force);

// Quasi-static pressures (p_c, p_r, p_a) at stroke velocity v and stroke x.
DSSA_API void dssa_steady_state(const dssa_hydraulic* c, double v, double x, double out[3]);

// Any damper.
DSSA_API void dssa_rest_state(const dssa_damper* d, double* w, double x);
DSSA_API dssa_step_result dssa_damper_step(const dssa_damper* d, double* w, double x0,
                                           double x1, double v, double dt);
// The same, for callers without the struct return (ctypes): out = force,
// force_pred, tangent; returns ok.
DSSA_API int dssa_damper_step_out(const dssa_damper* d, double* w, double x0, double x1,
                                  double v, double dt, double out[3]);
// Drive a damper through the stroke samples x[0..n) (step dt) from rest at
// x[0]; per sample: force, p_c, p_r, p_a (NaN without hydraulics), cavitating.
// Returns 0 if a pressure solve failed (the samples stop there: *done).
DSSA_API int dssa_drive_stroke(const dssa_damper* d, const double* x, int64_t n, double dt,
                               double* force, double* p_c, double* p_r, double* p_a,
                               double* cav, int64_t* done);

// A cascade of biquads (rows b0 b1 b2 1 a1 a2), direct form II transposed,
// over x[0..n) into y; zi (nsec x 2) is the state, updated in place.
DSSA_API void dssa_sosfilt(const double* sos, int64_t nsec, const double* x, int64_t n,
                           double* zi, double* y);

// Parameters (dssa_params.c): a parameter vector of DSSA_NPARAM values in the
// order of dssa_keys.h.
DSSA_API int dssa_param_count(void);
DSSA_API void dssa_param_defaults(double* values);
// Builds the damper of a mode from a checked parameter vector (``given``
// flags which passive.* keys were given); returns 0, or -1 with a message.
DSSA_API int dssa_build_damper(int mode, const double* values, const uint8_t* given,
                               dssa_damper* out, char* error, int error_size);
// The hydraulic constants of a hydraulic mode from the block of the
// hydraulic.* values alone (in the order of dssa_keys.h); 0, or -1 with a message.
DSSA_API int dssa_hydraulic_constants(int mode, const double* hydraulic, dssa_hydraulic* out,
                                      char* error, int error_size);
// Checks a parameter vector (passive.* not given take the hydraulic.* values).
DSSA_API int dssa_check_params(int mode, const double* values, const uint8_t* given,
                               char* error, int error_size);

#ifdef __cplusplus
}
#endif

#endif  // DSSA_CORE_H_
