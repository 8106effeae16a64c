// The damper's physics: flow laws, the hydraulic step, the algebraic dampers.
//
// Flow laws (seed eqs. 6-19, regularised).  An orifice passes
//     Q = k dp / (dp^2 + dp_t^2)^(1/4),   k = Cd A sqrt(2/rho),
// the turbulent square-root law above dp_t and linear (laminar) below it.
// A spring-loaded valve in series with its port solves
//     dp - p_cr = a Q^2 + b Q (opening),   dp = (a + p_m/q_m^2) Q^2 (open)
// in closed form.  A port shared by a bleed and a valve divides the flow at
// the node in front of the valve disc: dp = a_port Q^2 + s,
// Q = Q_bleed(s) + Q_valve(s), one scalar root in s.
//
// Hydraulics.  Absolute pressures (p_c, p_r, p_a) of the compression and
// rebound chambers and the reservoir gas; oil density rho0 e(p),
// e = exp((p - p_ref)/K).  The oil contents obey
//     d/dt [V_c e(p_c)] = F_p + F_b,  d/dt [V_r e(p_r)] = -F_p,  d/dt V_g = F_b,
// with F = e_up Q the content flow of each valve assembly (upstream density).
// Backward Euler over a step, Newton's method with the closed-form solution
// of the arrow-shaped 3x3 Jacobian; the coupled step carries the contents
// (m_c, m_r, V_g) and advances them by these balances, so that no oil is made
// or lost whatever the solve leaves.  The rod force (eq. 24) is
//     F = (p_r - p_atm) A_r - (p_c - p_atm) A_p + F_fric(v).

#include "dssa_core.h"

#include <math.h>
#include <string.h>

// fmax without the call into libm that the compiler emits for it (the same
// rule for NaN: the other argument).
static inline double max2(double a, double b) { return (a > b || b != b) ? a : b; }

//---------------------------------- flow laws -----------------------------------------------------

void dssa_orifice_flow(double dp, double k, double dp_t, double out[2]) {
  double s = dp * dp + dp_t * dp_t;
  double r = 1.0 / sqrt(sqrt(s));  // s^(-1/4)
  double r2 = r * r;
  out[0] = k * dp * r;
  out[1] = k * (0.5 * dp * dp + dp_t * dp_t) * (r * r2 * r2);  // r / s = r^5
}

void dssa_valve_flow(double dp, const double* law, double out[2]) {
  double e = dp - law[DSSA_P_CR];
  if (e <= 0.0) {
    out[0] = out[1] = 0.0;
    return;
  }
  if (dp <= law[DSSA_DP_FULL]) {
    double b = law[DSSA_B];
    double root = sqrt(b * b + 4.0 * law[DSSA_A] * e);
    out[0] = 2.0 * e / (b + root);
    out[1] = 1.0 / root;
    return;
  }
  double q = sqrt(dp / law[DSSA_R_FULL]);
  out[0] = q;
  out[1] = 0.5 * q / dp;
}

void dssa_ds_orifice_area(double x, double wh, double x_center, double z1, double z2,
                          double out[2]) {
  double s = x - x_center;
  double d = fabs(s);
  if (d <= z1) {
    out[0] = wh;
    out[1] = 0.0;
    return;
  }
  if (d >= z1 + z2) {
    out[0] = out[1] = 0.0;
    return;
  }
  double slope = -wh / z2;
  out[0] = wh * (1.0 - (d - z1) / z2);
  out[1] = s > 0.0 ? slope : -slope;
}

// The node drop's last Newton step that ends the shared port's solve, Pa (the
// flow takes that step to first order).  The solve starts from the last
// solution moved along ds/d(dp) (node_guess), mostly one step from the root,
// and converges quadratically where the valve law is smooth, so a larger last
// step does there (not across the valve's full opening, a kink):
//   NODE_TOL_PA        a flow on its own (dssa_shared_port_flow, the steady
//                      state);
//   NODE_TOL_SOLVE_PA  a flow inside a pressure solve (residual_at): from
//                      guesses 100 Pa to 30 kPa off, the node within 2e-3 Pa
//                      and the flow within 6e-10 of its largest on the default
//                      valves, far below what the solve's own tolerances
//                      leave.  Every bundled scenario's forces and pressures
//                      move by at most 5e-9 of their range (any column by
//                      2.4e-8); a damper-step takes 0.88-0.90 of the time.
static const double NODE_TOL_PA = 1e-2;
static const double NODE_TOL_SOLVE_PA = 100.0;

// dssa_shared_port_flow, with out[3] = ds/d(dp) of the node drop (0 if closed),
// ending on a last step under node_tol (Pa).
static void shared_port(double dp, double a_port, double k_bleed, const double* law,
                        double dp_t, double dp_open, double k_series, double s_guess,
                        double node_tol, double out[4]) {
  double f[2];
  if (dp <= dp_open) {
    dssa_orifice_flow(dp, k_series, dp_t, f);
    out[0] = f[0];
    out[1] = f[1];
    out[2] = -1.0;
    out[3] = 0.0;
    return;
  }
  double lo = law[DSSA_P_CR], hi = dp;
  double s = (lo < s_guess && s_guess < hi) ? s_guess : dp;
  double q = 0.0, dq = 0.0;
  for (int i = 0; i < 60; i++) {
    double fb[2], fv[2];
    dssa_orifice_flow(s, k_bleed, dp_t, fb);
    dssa_valve_flow(s, law, fv);
    q = fb[0] + fv[0];
    dq = fb[1] + fv[1];
    double g = s + a_port * q * q - dp;
    double dg = 1.0 + 2.0 * a_port * q * dq;
    if (g > 0.0) {
      hi = s;
    } else {
      lo = s;
    }
    double s_new = s - g / dg;
    // within the bracket, its ends included: at a root g may be exactly 0, and
    // s_new == lo there (a strict test bisected away from the root and
    // crawled back, halving some 25 times down to NODE_TOL_PA)
    if (!(lo <= s_new && s_new <= hi)) {
      s_new = 0.5 * (lo + hi);
    }
    // a step under node_tol ends the solve where the valve law is smooth
    // between s and s_new (not across its full opening), as in solve_step
    int smooth = (s > law[DSSA_DP_FULL]) == (s_new > law[DSSA_DP_FULL]);
    double step = fabs(s_new - s);
    if ((smooth && step < node_tol) || step < NODE_TOL_PA || hi - lo < NODE_TOL_PA) {
      // converged (quadratically): the last correction to first order
      q += dq * (s_new - s);
      s = s_new;
      break;
    }
    s = s_new;
  }
  double slope = 1.0 / (1.0 + 2.0 * a_port * q * dq);   // ds/d(dp)
  out[0] = q;
  out[1] = dq * slope;
  out[2] = s;
  out[3] = slope;
}

void dssa_shared_port_flow(double dp, double a_port, double k_bleed, const double* law,
                           double dp_t, double dp_open, double k_series, double s_guess,
                           double out[3]) {
  double r[4];
  shared_port(dp, a_port, k_bleed, law, dp_t, dp_open, k_series, s_guess, NODE_TOL_PA, r);
  out[0] = r[0];
  out[1] = r[1];
  out[2] = r[2];
}

//---------------------------------- hydraulics ----------------------------------------------------

// Below the vapour pressure a chamber holds vapour as well as oil: its content
// per chamber volume falls by this much per Pa.
static const double CAVITY_COMPLIANCE_PER_PA = 1e-4;
static const int MAX_ITER = 60;
// On the last Newton step: convergence is quadratic, so what it leaves is
// far below it (a step under 0.1 Pa leaves ~1e-8 Pa on pressures of MPa).
static const double TOL_PA = 0.1;
// Within one regime (regime() below) the residual is smooth and Newton's
// method converges quadratically, so a larger last step ends a solve:
//   TOL_SMOOTH_PA   a step from pressures (dssa_implicit_step), whose next
//                   step's contents come from its pressures: fluid conserved
//                   to 1e-13 of the rod volume over many cycles;
//   TOL_COMMIT_PA   the coupled step's committed step, whose contents follow
//                   the balances (conserved exactly): within 1 Pa of a full
//                   solve;
//   TOL_PREDICT_PA  its prediction, which sets the force's trapezoidal mean
//                   and its tangent (linear in its error) and starts the
//                   next solve.
// Every bundled road's force and pressures stay within 9e-6 of their range
// of solves to 1e-5 Pa, every column within 4.5e-5 (docs/damper_model.md);
// tests/test_hydraulics checks the solves against solves from afar.
static const double TOL_SMOOTH_PA = 1.0;
static const double TOL_COMMIT_PA = 100.0;
static const double TOL_PREDICT_PA = 3.0;
static const double P_MIN = -1e6;  // pressure floor of a Newton iterate, Pa

void dssa_ds_area(const dssa_hydraulic* c, double x, double out[2]) {
  if (c->ds_mode == DSSA_DS_STROKE) {
    dssa_ds_orifice_area(x, c->ds_wh, c->ds_center, c->ds_z1, c->ds_z2, out);
  } else if (c->ds_mode == DSSA_DS_OPEN) {
    out[0] = c->ds_wh;
    out[1] = 0.0;
  } else {
    out[0] = out[1] = 0.0;
  }
}

// A blow-off's node: its drop s (-1: closed) at the assembly's drop dp, and
// ds/d(dp) there; the start of its next solve, at another dp, moves along it.
typedef struct {
  double s, dp, slope;
} node;

static double node_guess(const node* n, double dp) {
  return n->s < 0.0 ? -1.0 : n->s + n->slope * (dp - n->dp);
}

// dssa_piston_flow from the blow-off's node n, which it updates, solved to
// node_tol (shared_port).
static void piston_flow(const dssa_hydraulic* c, double dp, double x, node* n, double node_tol,
                        double out[4]) {
  double q, g, s;
  if (dp > 0.0) {  // rebound: port, then bleed and blow-off (eqs. 13-15)
    double r[4];
    shared_port(dp, c->piston_port, c->piston_bleed_orifice, c->piston_rebound, c->dp_t,
                c->piston_open_dp, c->piston_bleed, node_guess(n, dp), node_tol, r);
    q = r[0];
    g = r[1];
    s = r[2];
    n->dp = dp;
    n->slope = r[3];
  } else {  // compression: bleed + port (eq. 6) and intake + its port (eq. 7)
    double f[2], v[2];
    dssa_orifice_flow(dp, c->piston_bleed, c->dp_t, f);
    dssa_valve_flow(-dp, c->piston_compression, v);
    q = f[0] - v[0];
    g = f[1] + v[1];
    s = -1.0;
  }
  n->s = s;
  double area[2];
  dssa_ds_area(c, x, area);
  if (area[0] > 0.0 || area[1] != 0.0) {
    double f[2];
    dssa_orifice_flow(dp, c->cd_k, c->dp_t, f);
    out[0] = q + area[0] * f[0];
    out[1] = g + area[0] * f[1];
    out[2] = area[1] * f[0];
    out[3] = s;
    return;
  }
  out[0] = q;
  out[1] = g;
  out[2] = 0.0;
  out[3] = s;
}

// Piston valve plus orifice flow from the rebound to the compression chamber,
// dp = p_r - p_c: (Q, dQ/d(dp), dQ/dx, the blow-off's node drop or -1).
void dssa_piston_flow(const dssa_hydraulic* c, double dp, double x, double s_guess,
                      double out[4]) {
  node n = {s_guess, dp, 0.0};
  piston_flow(c, dp, x, &n, NODE_TOL_PA, out);
}

// dssa_body_flow from the blow-off's node n (its drop p_c - p_a), which it updates,
// solved to node_tol (shared_port).
static void body_flow(const dssa_hydraulic* c, double dp, node* n, double node_tol,
                      double out[3]) {
  if (dp < 0.0) {  // compression: port, then bleed and blow-off (eqs. 10-12)
    double r[4];
    shared_port(-dp, c->body_port, c->body_bleed_orifice, c->body_compression, c->dp_t,
                c->body_open_dp, c->body_bleed, node_guess(n, -dp), node_tol, r);
    out[0] = -r[0];
    out[1] = r[1];
    out[2] = r[2];
    n->s = r[2];
    n->dp = -dp;
    n->slope = r[3];
    return;
  }
  double f[2], v[2];  // rebound: eqs. 18 and 19
  dssa_orifice_flow(dp, c->body_bleed, c->dp_t, f);
  dssa_valve_flow(dp, c->body_rebound, v);
  out[0] = f[0] + v[0];
  out[1] = f[1] + v[1];
  out[2] = -1.0;
  n->s = -1.0;
}

// Body valve flow from the reservoir to the compression chamber, dp = p_a - p_c:
// (Q, dQ/d(dp), the blow-off's node drop or -1).
void dssa_body_flow(const dssa_hydraulic* c, double dp, double s_guess, double out[3]) {
  node n = {s_guess, -dp, 0.0};
  body_flow(c, dp, &n, NODE_TOL_PA, out);
}

// Oil content per chamber volume e(p) = rho(p)/rho0 and de/dp; below the
// vapour pressure a steep linear continuation (the vapour cavity).
void dssa_density_ratio(const dssa_hydraulic* c, double p, double out[2]) {
  if (p >= c->p_vap) {
    double e = exp((p - c->p_ref) / c->bulk);
    out[0] = e;
    out[1] = e / c->bulk;
    return;
  }
  double e_v = exp((c->p_vap - c->p_ref) / c->bulk);
  double slope = e_v * CAVITY_COMPLIANCE_PER_PA;
  out[0] = e_v + (p - c->p_vap) * slope;
  out[1] = slope;
}

// e(p) of the liquid oil that leaves a chamber at pressure p (at the vapour
// pressure in a cavity), and de/dp.
void dssa_oil_density_ratio(const dssa_hydraulic* c, double p, double out[2]) {
  if (p >= c->p_vap) {
    double e = exp((p - c->p_ref) / c->bulk);
    out[0] = e;
    out[1] = e / c->bulk;
    return;
  }
  out[0] = exp((c->p_vap - c->p_ref) / c->bulk);
  out[1] = 0.0;
}

// Gas volume at reservoir pressure p_a (polytropic law), m^3.
double dssa_gas_volume(const dssa_hydraulic* c, double p_a) {
  // isothermal gas (n = 1, the default) without pow: pow(x, 1) is x exactly
  if (c->n_gas == 1.0) return c->v_g0 * (c->p_g0 / p_a);
  return c->v_g0 * pow(c->p_g0 / p_a, 1.0 / c->n_gas);
}

// Seal friction, tension positive: F_c tanh(v / v_s) + c_v v, and dF/dv.
void dssa_friction(const dssa_hydraulic* c, double v, double out[2]) {
  if (c->f_coulomb == 0.0) {
    out[0] = c->c_viscous * v;
    out[1] = c->c_viscous;
    return;
  }
  double t = tanh(v / c->v_smooth);
  out[0] = c->f_coulomb * t + c->c_viscous * v;
  out[1] = c->f_coulomb * (1.0 - t * t) / c->v_smooth + c->c_viscous;
}

// Rod force, tension positive (eq. 24 with gauge pressures, plus friction);
// a cavitating chamber pushes with p_vap.
// dssa_rod_force with the friction f_friction (N) given.
static double rod_force(const dssa_hydraulic* c, double p_c, double p_r, double f_friction) {
  p_c = max2(p_c, c->p_vap);
  p_r = max2(p_r, c->p_vap);
  return (p_r - c->p_atm) * c->a_r - (p_c - c->p_atm) * c->a_p + f_friction;
}

double dssa_rod_force(const dssa_hydraulic* c, double p_c, double p_r, double v) {
  double f[2];
  dssa_friction(c, v, f);
  return rod_force(c, p_c, p_r, f[0]);
}

// Content flow e_up Q of a volume flow Q from one chamber to another:
// (F, dF/dp_from, dF/dp_to).
static void content_flow(double q, double g, double e_from, double de_from, double e_to,
                         double de_to, double out[3]) {
  if (q >= 0.0) {
    out[0] = e_from * q;
    out[1] = de_from * q + e_from * g;
    out[2] = -e_from * g;
  } else {
    out[0] = e_to * q;
    out[1] = e_to * g;
    out[2] = de_to * q - e_to * g;
  }
}

// The residual of the backward-Euler balances and its arrow Jacobian.
typedef struct {
  double r_c, r_r, r_a;
  double j11, j12, j13, j21, j22, j31, j33;
  double dfx;   // d(F_p)/dx at fixed pressures
  double ec, er;
  node np, nb;                      // the blow-offs' nodes at this point
  double fp, fb;                    // content flows F_p (rebound -> compression), F_b
  double fp_c, fp_r, fb_c, fb_a;    // their derivatives: dF_p/dp_c, dF_p/dp_r, ...
  double i22, i33, i_schur;         // 1/j22, 1/j33, 1/(j11 - j12 j21/j22 - j13 j31/j33)
} residual;

typedef struct {
  double x1, dt, v_c1, v_r1, m_c0, m_r0, vg_0;
} step_data;

// A solved step: the pressures at its end and their sensitivities to its end
// stroke; the contents there (m_c, m_r, V_g) by the balances; the blow-offs'
// node drops; Newton's iterations and whether it converged.
typedef struct {
  double p[3], sens[3], m[3];
  node np, nb;
  int it, converged;
} solved;

static void residual_at(const dssa_hydraulic* c, double pc, double pr, double pa,
                        const step_data* s, const node* np, const node* nb, residual* r) {
  double pf[4], bf[3], ec[2], er[2], oc[2], orr[2], oa[2], fp[3], fb[3];
  r->np = *np;
  r->nb = *nb;
  piston_flow(c, pr - pc, s->x1, &r->np, NODE_TOL_SOLVE_PA, pf);
  body_flow(c, pa - pc, &r->nb, NODE_TOL_SOLVE_PA, bf);
  dssa_density_ratio(c, pc, ec);
  dssa_density_ratio(c, pr, er);
  // the oil leaving a chamber: its density, or at the vapour pressure in a cavity
  if (pc >= c->p_vap) {
    oc[0] = ec[0];
    oc[1] = ec[1];
  } else {
    dssa_oil_density_ratio(c, pc, oc);
  }
  if (pr >= c->p_vap) {
    orr[0] = er[0];
    orr[1] = er[1];
  } else {
    dssa_oil_density_ratio(c, pr, orr);
  }
  if (bf[0] > 0.0) {  // only if upstream
    dssa_oil_density_ratio(c, pa, oa);
  } else {
    oa[0] = 1.0;
    oa[1] = 0.0;
  }
  content_flow(pf[0], pf[1], orr[0], orr[1], oc[0], oc[1], fp);
  content_flow(bf[0], bf[1], oa[0], oa[1], oc[0], oc[1], fb);
  double vg = dssa_gas_volume(c, pa);
  double dt = s->dt;
  r->r_c = s->v_c1 * ec[0] - s->m_c0 - dt * (fp[0] + fb[0]);
  r->r_r = s->v_r1 * er[0] - s->m_r0 + dt * fp[0];
  r->r_a = s->vg_0 - vg + dt * fb[0];
  r->j11 = s->v_c1 * ec[1] - dt * (fp[2] + fb[2]);
  r->j12 = -dt * fp[1];
  r->j13 = -dt * fb[1];
  r->j21 = dt * fp[2];
  r->j22 = s->v_r1 * er[1] + dt * fp[1];
  r->j31 = dt * fb[2];
  r->j33 = vg / (c->n_gas * pa) + dt * fb[1];
  r->i22 = 1.0 / r->j22;
  r->i33 = 1.0 / r->j33;
  r->i_schur = 1.0 / (r->j11 - r->j12 * r->j21 * r->i22 - r->j13 * r->j31 * r->i33);
  double e_up = pf[0] >= 0.0 ? orr[0] : oc[0];   // the upstream density (content_flow)
  r->dfx = e_up * pf[2];
  r->ec = ec[0];
  r->er = er[0];
  r->fp = fp[0];
  r->fb = fb[0];
  r->fp_r = fp[1];
  r->fp_c = fp[2];
  r->fb_a = fb[1];
  r->fb_c = fb[2];
}

// The branch that each flow and density law takes at (p_c, p_r, p_a), as bits.
// Every branch's boundary is a level of p_r - p_c, p_a - p_c or one pressure,
// so the residual is smooth on the segment between two points of one regime.
static unsigned regime(const dssa_hydraulic* c, double pc, double pr, double pa) {
  double dp = pr - pc, db = pa - pc;
  unsigned r = (dp > 0.0) | (db > 0.0) << 1 | (pc >= c->p_vap) << 2 | (pr >= c->p_vap) << 3
               | (pa >= c->p_vap) << 4;
  if (dp > 0.0) {  // the rebound blow-off: cracked, fully open
    r |= (dp > c->piston_open_dp) << 5 | (dp > c->piston_full_dp) << 6;
  } else {         // the intake valve
    r |= (-dp > c->piston_compression[DSSA_P_CR]) << 5
         | (-dp > c->piston_compression[DSSA_DP_FULL]) << 6;
  }
  if (db < 0.0) {  // the body blow-off
    r |= (-db > c->body_open_dp) << 7 | (-db > c->body_full_dp) << 8;
  } else {         // the suction valve
    r |= (db > c->body_rebound[DSSA_P_CR]) << 7 | (db > c->body_rebound[DSSA_DP_FULL]) << 8;
  }
  return r;
}

// Solve [[j11, j12, j13], [j21, j22, 0], [j31, 0, j33]] y = b in closed form
// (residual_at keeps 1/j22, 1/j33 and the inverse of the Schur complement).
static void solve_arrow(const residual* r, double b1, double b2, double b3, double y[3]) {
  double u = b2 * r->i22, w = b3 * r->i33;
  y[0] = (b1 - r->j12 * u - r->j13 * w) * r->i_schur;
  y[1] = u - r->j21 * r->i22 * y[0];
  y[2] = w - r->j31 * r->i33 * y[0];
}

// One backward-Euler step from the contents m0 = (m_c, m_r, V_g) at its start
// to the stroke x1, by Newton's method from the pressures g, ending on a step
// under tol_smooth within one regime (or TOL_PA).  The contents at its end
// are the balances' m0 + dt (F_p + F_b, -F_p, F_b), with the flows at the
// accepted pressures (to first order from the last evaluation): the oil is
// conserved exactly, whatever the solve left.
//
// next (if not NULL): where the solve of the following step, from the
// contents m1 reached here to the stroke x1 + dx_next, starts.  That step's
// residual differs from this one's at fixed pressures by
// R_x dx_next + R_m (m1 - m0), so to first order (with this step's Jacobian
// J at its last evaluation) its pressures are
//     p + sens dx_next + J^-1 (dm_c, dm_r, -dV_g),
// Newton's first step of that solve, taken without evaluating its residual.
//
// Written in place through out (a returned struct is built on the stack and
// copied, and the copy's loads stall on its narrower stores).
static void solve_step(const dssa_hydraulic* c, const double m0[3], double x1, double dt,
                       const double g[3], node np, node nb, double tol_smooth,
                       double dx_next, double* next, solved* out) {
  step_data s;
  s.x1 = x1;
  s.dt = dt;
  s.v_c1 = c->a_p * (c->l_c + x1);
  s.v_r1 = c->a_r * (c->l_r - x1);
  s.m_c0 = m0[0];
  s.m_r0 = m0[1];
  s.vg_0 = m0[2];
  double pc = g[0], pr = g[1], pa = g[2];
  residual r;
  residual_at(c, pc, pr, pa, &s, &np, &nb, &r);
  double norm = fabs(r.r_c) + fabs(r.r_r) + fabs(r.r_a);
  int converged = 0;
  int it = 0;
  double at[3] = {pc, pr, pa};   // where the residual was last evaluated
  while (it < MAX_ITER) {
    it++;
    double d[3];
    solve_arrow(&r, -r.r_c, -r.r_r, -r.r_a, d);
    double full = max2(max2(fabs(d[0]), fabs(d[1])), fabs(d[2]));
    double nc = pc + d[0], nr = pr + d[1], na = pa + d[2];
    if (full < TOL_PA
        || (full < tol_smooth && nc > P_MIN && nr > P_MIN && na > 1.0
            && regime(c, nc, nr, na) == regime(c, pc, pr, pa))) {
      // converged: the last (small) Newton step without another residual
      at[0] = pc;
      at[1] = pr;
      at[2] = pa;
      pc = max2(nc, P_MIN);
      pr = max2(nr, P_MIN);
      pa = max2(na, 1.0);
      converged = isfinite(pc) && isfinite(pr) && isfinite(pa);
      break;
    }
    // backtrack while the residual grows (valve kinks), but always move
    double step = 1.0, npc = pc, npr = pr, npa = pa, new_norm = norm;
    for (int k = 0; k < 12; k++) {
      npc = max2(pc + step * d[0], P_MIN);
      npr = max2(pr + step * d[1], P_MIN);
      npa = max2(pa + step * d[2], 1.0);
      residual_at(c, npc, npr, npa, &s, &r.np, &r.nb, &r);
      new_norm = fabs(r.r_c) + fabs(r.r_r) + fabs(r.r_a);
      if (new_norm <= norm) {
        break;
      }
      step *= 0.5;
    }
    pc = npc;
    pr = npr;
    pa = npa;
    norm = new_norm;
  }
  // sensitivity d(p)/d(x1) = -J^-1 dR/dx1 at the solution
  solve_arrow(&r, -(c->a_p * r.ec - dt * r.dfx), -(-c->a_r * r.er + dt * r.dfx), 0.0, out->sens);
  out->p[0] = pc;
  out->p[1] = pr;
  out->p[2] = pa;
  // the flows at the accepted pressures (to first order from the last evaluation)
  double fp = r.fp + r.fp_c * (pc - at[0]) + r.fp_r * (pr - at[1]);
  double fb = r.fb + r.fb_c * (pc - at[0]) + r.fb_a * (pa - at[2]);
  out->m[0] = m0[0] + dt * (fp + fb);
  out->m[1] = m0[1] - dt * fp;
  out->m[2] = m0[2] + dt * fb;
  if (next) {
    double dm[3];
    solve_arrow(&r, out->m[0] - m0[0], out->m[1] - m0[1], -(out->m[2] - m0[2]), dm);
    next[0] = max2(pc + out->sens[0] * dx_next + dm[0], P_MIN);
    next[1] = max2(pr + out->sens[1] * dx_next + dm[1], P_MIN);
    next[2] = max2(pa + out->sens[2] * dx_next + dm[2], 1.0);
  }
  out->np = r.np;
  out->nb = r.nb;
  out->it = it;
  out->converged = converged;
}

// The oil contents (m_c, m_r, V_g) at pressures p and stroke x (equation of state).
static void contents(const dssa_hydraulic* c, const double p[3], double x, double m[3]) {
  double e[2];
  dssa_density_ratio(c, p[0], e);
  m[0] = c->a_p * (c->l_c + x) * e[0];
  dssa_density_ratio(c, p[1], e);
  m[1] = c->a_r * (c->l_r - x) * e[0];
  m[2] = dssa_gas_volume(c, p[2]);
}

void dssa_implicit_step(const dssa_hydraulic* c, double pc0, double pr0, double pa0,
                        double x0, double x1, double dt, double gc, double gr, double ga,
                        double sp, double sb, double out[10]) {
  double p0[3] = {pc0, pr0, pa0}, m0[3], g[3] = {gc, gr, ga};
  contents(c, p0, x0, m0);
  node np = {sp, 0.0, 0.0}, nb = {sb, 0.0, 0.0};
  solved a;
  solve_step(c, m0, x1, dt, g, np, nb, TOL_SMOOTH_PA, 0.0, NULL, &a);
  for (int i = 0; i < 3; i++) {
    out[i] = a.p[i];
    out[3 + i] = a.sens[i];
  }
  out[6] = a.it;
  out[7] = a.converged;
  out[8] = a.np.s;
  out[9] = a.nb.s;
}

// Commit the step x0 -> x1 and predict the next one, x1 -> x1 + v dt, in
// place on the workspace w (DSSA_W_*).  The committed step is solved from
// the contents at x0, starting from the last prediction moved along its
// sensitivities to the stroke actually reached; the prediction from the
// committed contents, starting from the committed step's first-order guess
// of it (solve_step's next: one residual evaluation fewer).  The contents
// follow the balances (solve_step): the oil is conserved exactly, so the
// committed step may end on a step under TOL_COMMIT_PA within one regime.
void dssa_coupled_step(const dssa_hydraulic* c, double* w, double x0, double x1, double v,
                       double dt) {
  (void)x0;  // the committed contents carry the step's start
  double g[3] = {w[DSSA_W_PC], w[DSSA_W_PR], w[DSSA_W_PA]};
  if (w[DSSA_W_X_PRED] == w[DSSA_W_X_PRED]) {  // not NaN: a prediction exists
    double dx = x1 - w[DSSA_W_X_PRED];
    g[0] = max2(w[DSSA_W_PRED] + w[DSSA_W_SENS] * dx, P_MIN);
    g[1] = max2(w[DSSA_W_PRED + 1] + w[DSSA_W_SENS + 1] * dx, P_MIN);
    g[2] = max2(w[DSSA_W_PRED + 2] + w[DSSA_W_SENS + 2] * dx, 1.0);
  }
  double* wn = w + DSSA_W_NODE;
  node np = {wn[0], wn[1], wn[2]}, nb = {wn[3], wn[4], wn[5]};
  solved a, b;
  double next[3];
  solve_step(c, w + DSSA_W_M, x1, dt, g, np, nb, TOL_COMMIT_PA, v * dt, next, &a);
  double x2 = x1 + v * dt, f[2];
  solve_step(c, a.m, x2, dt, next, a.np, a.nb, TOL_PREDICT_PA, 0.0, NULL, &b);
  double pc = a.p[0], pr = a.p[1], qc = b.p[0], qr = b.p[1];
  for (int i = 0; i < 3; i++) {
    w[DSSA_W_PC + i] = a.p[i];
    w[DSSA_W_M + i] = a.m[i];
    w[DSSA_W_PRED + i] = b.p[i];
    w[DSSA_W_SENS + i] = b.sens[i];
  }
  wn[0] = a.np.s;
  wn[1] = a.np.dp;
  wn[2] = a.np.slope;
  wn[3] = a.nb.s;
  wn[4] = a.nb.dp;
  wn[5] = a.nb.slope;
  dssa_friction(c, v, f);      // once: the force now and the predicted one share v
  w[DSSA_W_FORCE] = rod_force(c, pc, pr, f[0]);
  w[DSSA_W_F_PRED] = rod_force(c, qc, qr, f[0]);
  // a cavitating chamber's pressure no longer follows the stroke
  w[DSSA_W_TANGENT] = dt * ((qr > c->p_vap ? c->a_r * b.sens[1] : 0.0)
                            - (qc > c->p_vap ? c->a_p * b.sens[0] : 0.0)) + f[1];
  w[DSSA_W_CAV] = (pc < c->p_vap || pr < c->p_vap) ? 1.0 : 0.0;
  w[DSSA_W_X_PRED] = x2;
  w[DSSA_W_STATUS] = (a.converged && b.converged) ? 0.0 : 1.0;
}

//---------------------------------- any damper ----------------------------------------------------

// F = F0 + c v, c = c_rebound (v > 0) or c_compression; a = (c_reb, c_comp, F0).
static void linear_force(const double* a, double v, double out[2]) {
  double c = v > 0.0 ? a[0] : a[1];
  out[0] = a[2] + c * v;
  out[1] = c;
}

// Three lines per direction through (0, F0) (seed Fig. 9A);
// a = (F0, knee1_r, knee2_r, s1_r, s2_r, s3_r, knee1_c, knee2_c, s1_c, s2_c, s3_c).
static void piecewise_force(const double* a, double v, double out[2]) {
  int o = v > 0.0 ? 1 : 6;
  double sign = v > 0.0 ? 1.0 : -1.0;
  double s = fabs(v);
  double k1 = a[o], k2 = a[o + 1], s1 = a[o + 2], s2 = a[o + 3], s3 = a[o + 4];
  if (s < k1) {
    out[0] = a[0] + sign * s1 * s;
    out[1] = s1;
  } else if (s < k2) {
    out[0] = a[0] + sign * (s1 * k1 + s2 * (s - k1));
    out[1] = s2;
  } else {
    out[0] = a[0] + sign * (s1 * k1 + s2 * (k2 - k1) + s3 * (s - k2));
    out[1] = s3;
  }
}

// Linear interpolation of (tv, tf), the end slopes carried on outside.
static void table_force(const double* tv, const double* tf, int64_t n, double v,
                        double out[2]) {
  // the last i with tv[i] <= v (numpy's searchsorted, side='right', minus one)
  int64_t lo = 0, hi = n;
  while (lo < hi) {
    int64_t mid = (lo + hi) / 2;
    if (tv[mid] <= v) {
      lo = mid + 1;
    } else {
      hi = mid;
    }
  }
  int64_t i = lo - 1;
  if (i > n - 2) i = n - 2;
  if (i < 0) i = 0;
  double slope = (tf[i + 1] - tf[i]) / (tv[i + 1] - tv[i]);
  out[0] = tf[i] + slope * (v - tv[i]);
  out[1] = slope;
}

void dssa_rest_state(const dssa_damper* d, double* w, double x) {
  memset(w, 0, DSSA_WORKSPACE * sizeof(double));
  if (d->kind == DSSA_HYDRAULIC) {
    // the gas has taken up the rod volume: p = p_g0 (V_g0 / (V_g0 + A_rod x))^n
    const dssa_hydraulic* c = &d->h;
    double p0 = c->p_g0 * pow(c->v_g0 / (c->v_g0 + c->a_rod * x), c->n_gas);
    w[DSSA_W_PC] = w[DSSA_W_PR] = w[DSSA_W_PA] = p0;
    w[DSSA_W_PRED] = w[DSSA_W_PRED + 1] = w[DSSA_W_PRED + 2] = p0;
    w[DSSA_W_X_PRED] = NAN;
    w[DSSA_W_NODE] = w[DSSA_W_NODE + 3] = -1.0;   // the blow-offs closed
    contents(c, w + DSSA_W_PC, x, w + DSSA_W_M);
  }
}

dssa_step_result dssa_damper_step(const dssa_damper* d, double* w, double x0, double x1,
                                  double v, double dt) {
  dssa_step_result r;
  double f[2];
  if (d->kind == DSSA_HYDRAULIC) {
    dssa_coupled_step(&d->h, w, x0, x1, v, dt);
    r.force = w[DSSA_W_FORCE];
    r.force_pred = w[DSSA_W_F_PRED];
    r.tangent = w[DSSA_W_TANGENT];
    r.ok = w[DSSA_W_STATUS] == 0.0;
    return r;
  }
  if (d->kind == DSSA_LINEAR) {
    linear_force(d->a, v, f);
  } else if (d->kind == DSSA_PIECEWISE) {
    piecewise_force(d->a, v, f);
  } else {
    table_force(d->tv, d->tf, d->ntable, v, f);
  }
  r.force = r.force_pred = f[0];
  r.tangent = f[1];
  r.ok = 1;
  return r;
}

int dssa_damper_step_out(const dssa_damper* d, double* w, double x0, double x1, double v,
                         double dt, double out[3]) {
  dssa_step_result r = dssa_damper_step(d, w, x0, x1, v, dt);
  out[0] = r.force;
  out[1] = r.force_pred;
  out[2] = r.tangent;
  return r.ok;
}

int dssa_drive_stroke(const dssa_damper* d, const double* x, int64_t n, double dt,
                      double* force, double* p_c, double* p_r, double* p_a, double* cav,
                      int64_t* done) {
  double w[DSSA_WORKSPACE];
  int hydraulic = d->kind == DSSA_HYDRAULIC;
  *done = 0;
  if (n <= 0) return 1;
  dssa_rest_state(d, w, x[0]);
  for (int64_t k = 0; k < n; k++) {
    double x0 = k > 0 ? x[k - 1] : x[0];
    dssa_step_result r = dssa_damper_step(d, w, x0, x[k], (x[k] - x0) / dt, dt);
    force[k] = r.force;
    if (hydraulic) {
      p_c[k] = max2(w[DSSA_W_PC], d->h.p_vap);
      p_r[k] = max2(w[DSSA_W_PR], d->h.p_vap);
      p_a[k] = w[DSSA_W_PA];
      cav[k] = w[DSSA_W_CAV];
    } else {
      p_c[k] = p_r[k] = p_a[k] = NAN;
      cav[k] = 0.0;
    }
    *done = k + 1;
    if (!r.ok) return 0;
  }
  return 1;
}

int dssa_drive_hydraulic(const dssa_hydraulic* c, double* w, const double* x, int64_t n,
                         double dt, double* force) {
  int ok = 1;
  for (int64_t k = 0; k < n; k++) {
    double x0 = k > 0 ? x[k - 1] : x[0];
    dssa_coupled_step(c, w, x0, x[k], (x[k] - x0) / dt, dt);
    force[k] = w[DSSA_W_FORCE];
    ok = ok && w[DSSA_W_STATUS] == 0.0;
  }
  return ok;
}

void dssa_ds_area_many(const dssa_hydraulic* c, const double* x, int64_t n, double* area) {
  double out[2];
  for (int64_t k = 0; k < n; k++) {
    dssa_ds_area(c, x[k], out);
    area[k] = out[0];
  }
}

//---------------------------------- quasi-static state --------------------------------------------

// Brent's root finder on [xa, xb] (the algorithm of SciPy's brentq): a root of
// f, or NAN if f does not change sign.
typedef double (*scalar_fn)(double x, const void* ctx);

static double brent(scalar_fn f, const void* ctx, double xa, double xb, double xtol,
                    double rtol, int iterations) {
  double xpre = xa, xcur = xb, xblk = 0.0, fblk = 0.0, spre = 0.0, scur = 0.0;
  double fpre = f(xpre, ctx), fcur = f(xcur, ctx);
  if (fpre == 0.0) return xpre;
  if (fcur == 0.0) return xcur;
  if (signbit(fpre) == signbit(fcur)) return NAN;
  for (int i = 0; i < iterations; i++) {
    if (fpre != 0.0 && fcur != 0.0 && signbit(fpre) != signbit(fcur)) {
      xblk = xpre;
      fblk = fpre;
      spre = scur = xcur - xpre;
    }
    if (fabs(fblk) < fabs(fcur)) {
      xpre = xcur;
      xcur = xblk;
      xblk = xpre;
      fpre = fcur;
      fcur = fblk;
      fblk = fpre;
    }
    double delta = (xtol + rtol * fabs(xcur)) / 2;
    double sbis = (xblk - xcur) / 2;
    if (fcur == 0.0 || fabs(sbis) < delta) return xcur;
    if (fabs(spre) > delta && fabs(fcur) < fabs(fpre)) {
      double stry;
      if (xpre == xblk) {  // interpolate
        stry = -fcur * (xcur - xpre) / (fcur - fpre);
      } else {             // extrapolate
        double dpre = (fpre - fcur) / (xpre - xcur);
        double dblk = (fblk - fcur) / (xblk - xcur);
        stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre));
      }
      if (2 * fabs(stry) < fmin(fabs(spre), 3 * fabs(sbis) - delta)) {
        spre = scur;  // a good short step
        scur = stry;
      } else {
        spre = sbis;  // bisect
        scur = sbis;
      }
    } else {
      spre = sbis;
      scur = sbis;
    }
    xpre = xcur;
    fpre = fcur;
    xcur += fabs(scur) > delta ? scur : (sbis > 0 ? delta : -delta);
    fcur = f(xcur, ctx);
  }
  return xcur;
}

typedef struct {
  const dssa_hydraulic* c;
  double x, q, v, p_a, p_vap;
} steady_ctx;

static double oil_e(const dssa_hydraulic* c, double p) {
  double e[2];
  dssa_oil_density_ratio(c, p, e);
  return e[0];
}

static double body_minus(double dp, const void* ctx) {
  const steady_ctx* s = ctx;
  double out[3];
  dssa_body_flow(s->c, dp, -1.0, out);
  return out[0] - s->q;
}

static double piston_minus(double dp, const void* ctx) {
  const steady_ctx* s = ctx;
  double out[4];
  dssa_piston_flow(s->c, dp, s->x, -1.0, out);
  return out[0] - s->q;
}

// The compression chamber's balance when the rebound chamber cavitates.
static double cavity_balance(double pc, const void* ctx) {
  const steady_ctx* s = ctx;
  double pf[4], bf[3];
  dssa_piston_flow(s->c, s->p_vap - pc, s->x, -1.0, pf);
  dssa_body_flow(s->c, s->p_a - pc, -1.0, bf);
  double fp = pf[0] * (pf[0] > 0 ? oil_e(s->c, s->p_vap) : oil_e(s->c, pc));
  double fb = bf[0] * (bf[0] > 0 ? oil_e(s->c, s->p_a) : oil_e(s->c, pc));
  return fp + fb - s->c->a_p * s->v * oil_e(s->c, pc);
}

// Quasi-static pressures at stroke velocity v and stroke x (the Python
// package's hydraulics.steady_state documents the balances).
void dssa_steady_state(const dssa_hydraulic* c, double v, double x, double out[3]) {
  const double XTOL = 1e-9, RTOL = 1e-14, LO = -1e9, HI = 1e9;
  const int ITER = 500;
  double p_vap = c->p_vap, a_p = c->a_p, a_r = c->a_r, e[2];
  double p_a = c->p_g0 * pow(c->v_g0 / (c->v_g0 + c->a_rod * x), c->n_gas);
  double v_c = c->a_p * (c->l_c + x), v_r = c->a_r * (c->l_r - x);
  double p0 = c->p_g0;
  dssa_density_ratio(c, p0, e);
  double content0 = c->a_p * (c->l_c + 0.0) * e[0] + c->a_r * (c->l_r - 0.0) * e[0]
                    - dssa_gas_volume(c, p0);
  steady_ctx s = {c, x, 0.0, v, p_a, p_vap};
  double p_c = p_a, p_r = p_a;
  for (int it = 0; it < 50; it++) {
    double e_c = oil_e(c, p_c), e_r = oil_e(c, p_r), e_a = oil_e(c, p_a);
    double q_p = a_r * v * e_r / (v > 0 ? e_r : e_c);
    double f_b = v * (a_p * e_c - a_r * e_r);
    double q_b = f_b / (f_b > 0 ? e_a : e_c);
    s.p_a = p_a;
    s.q = q_b;
    double new_c = p_a - brent(body_minus, &s, LO, HI, XTOL, RTOL, ITER);
    if (new_c < p_vap) new_c = p_vap;  // the compression chamber cavitates
    s.q = q_p;
    double new_r = new_c + brent(piston_minus, &s, LO, HI, XTOL, RTOL, ITER);
    if (new_r < p_vap) {               // the rebound chamber cavitates
      new_r = p_vap;
      new_c = brent(cavity_balance, &s, p_vap, 1e9, XTOL, RTOL, ITER);
    }
    double ec[2], er[2];
    dssa_density_ratio(c, max2(new_c, p_vap), ec);
    dssa_density_ratio(c, max2(new_r, p_vap), er);
    double v_g = v_c * ec[0] + v_r * er[0] - content0;
    double new_a = c->p_g0 * pow(c->v_g0 / v_g, c->n_gas);
    int done = fabs(new_c - p_c) + fabs(new_r - p_r) + fabs(new_a - p_a) < 1e-6;
    p_c = new_c;
    p_r = new_r;
    p_a = new_a;
    if (done) break;
  }
  out[0] = p_c;
  out[1] = p_r;
  out[2] = p_a;
}

//---------------------------------- signal filtering ----------------------------------------------

void dssa_sosfilt(const double* sos, int64_t nsec, const double* x, int64_t n, double* zi,
                  double* y) {
  // a cascade of biquads, direct form II transposed; zi (nsec x 2) carries the state
  for (int64_t k = 0; k < n; k++) {
    double v = x[k];
    for (int64_t i = 0; i < nsec; i++) {
      const double* s = sos + 6 * i;  // b0 b1 b2 a0 a1 a2, a0 = 1
      double out = s[0] * v + zi[2 * i];
      zi[2 * i] = s[1] * v - s[4] * out + zi[2 * i + 1];
      zi[2 * i + 1] = s[2] * v - s[5] * out;
      v = out;
    }
    y[k] = v;
  }
}
