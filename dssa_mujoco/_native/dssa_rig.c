// The stepping loop of a vehicle on its road: MuJoCo's mj_step, with the
// road's input set before each step and the raw state recorded.
//
// A vehicle has corners.  Each corner either stands on a tire (a unilateral
// spring-damper between the road and the wheel, through three actuators whose
// controls are its force, stiffness and damping) or is driven by the road
// through one input actuator (the rig's base).  Before each step:
//
//   tire:   contact = kt (z_r - z_w + delta0) + ct (v_r - v_w) > 0;
//           ctrl[force] = kt (z_r + delta0) + ct v_r - ct_e v_w,
//           ctrl[stiffness] = -kt, ctrl[damping] = -ct_i    (zero without contact)
//   input:  ctrl[input] = kd z_r + cd v_r
//
// with the wheel's height z_w = row . qpos and rate v_w = row . qvel; and
// qfrc_applied = E qvel, the explicit half of the linear elements' trapezoidal
// forces (dssa_mujoco.mj.stepper).  The dampers step inside mj_step (the
// dssa.damper plugin).  Every `every` steps a sample is recorded: qpos and
// qvel before the step, qvel after it, and per corner the tire's force
// control, the contact flag and the damper's plugin-state block after it.
//
// Nothing is written into the model.

#include <math.h>
#include <string.h>

#include <mujoco/mujoco.h>

#include "dssa_core.h"

enum { RIG_OK, RIG_BOTTOMED, RIG_SOLVER, RIG_DIVERGED };
// A corner's constants.
enum { K_KT, K_CT, K_CT_I, K_CT_E, K_DELTA0, K_KD, K_CD, NK };
// A damper's block of plugin_state (dssa_plugin.c): the status field.
enum { B_STATUS = 7, B_BLOCK = 8 + DSSA_WORKSPACE };

static const double MAX_SPEED = 100.0;     // m/s of any coordinate: the run diverged
static const double MAX_EXCURSION = 10.0;  // m (or rad) from the reference pose

typedef struct {
  int64_t ncorner;
  int64_t every;            // steps between samples
  int64_t nsteps;           // length of the road arrays
  const double* explicit_;  // nv x nv
  const int64_t* act;       // ncorner x 3: tire force, stiffness, damping (or input, -1, -1)
  const int64_t* has_tire;  // ncorner
  const double* k;          // ncorner x NK
  const double* wheel;      // ncorner x nv: the wheel's height row
  const double* stroke;     // ncorner x nv: the damper's stroke-rate row
  const int64_t* block;     // ncorner: offset of the damper's block in plugin_state
  const double* zr;         // ncorner x nsteps: road height under each corner, m
  const double* vr;         // ncorner x nsteps: its rate, m/s
} dssa_rig;

static double dot(const double* a, const double* x, int n) {
  double s = 0.0;
  for (int j = 0; j < n; j++) s += a[j] * x[j];
  return s;
}

DSSA_API int64_t dssa_rig_sample_size(const mjModel* m, const dssa_rig* rig) {
  return m->nq + 2 * m->nv + rig->ncorner * (2 + B_BLOCK);
}

// Steps n0 .. n1-1.  rec receives the samples (dssa_rig_sample_size each),
// *nrec counts them; energy[i] accumulates corner i's damper work F v dt.
// Returns RIG_* and the step at which it stopped in *stop (n1 if none), the
// corner in *corner.
DSSA_API int dssa_rig_run(const mjModel* m, mjData* d, const dssa_rig* rig, int64_t n0,
                          int64_t n1, double* rec, int64_t* nrec, double* energy, int64_t* stop,
                          int64_t* corner) {
  int nq = m->nq, nv = m->nv;
  double dt = m->opt.timestep;
  int64_t nc = rig->ncorner, width = dssa_rig_sample_size(m, rig);
  double v0[nv > 0 ? nv : 1];
  int contact[nc > 0 ? nc : 1];
  double* row = rec + *nrec * width;
  for (int64_t n = n0; n < n1; n++) {
    for (int64_t i = 0; i < nc; i++) {
      const double* k = rig->k + NK * i;
      const int64_t* a = rig->act + 3 * i;
      double z_road = rig->zr[i * rig->nsteps + n], v_road = rig->vr[i * rig->nsteps + n];
      if (rig->has_tire[i]) {
        double zw = dot(rig->wheel + nv * i, d->qpos, nv);
        double vw = dot(rig->wheel + nv * i, d->qvel, nv);
        contact[i] = k[K_KT] * (z_road - zw + k[K_DELTA0]) + k[K_CT] * (v_road - vw) > 0.0;
        if (contact[i]) {
          d->ctrl[a[0]] = k[K_KT] * (z_road + k[K_DELTA0]) + k[K_CT] * v_road - k[K_CT_E] * vw;
          d->ctrl[a[1]] = -k[K_KT];
          d->ctrl[a[2]] = -k[K_CT_I];
        } else {
          d->ctrl[a[0]] = d->ctrl[a[1]] = d->ctrl[a[2]] = 0.0;
        }
      } else {
        contact[i] = 0;
        d->ctrl[a[0]] = k[K_KD] * z_road + k[K_CD] * v_road;
      }
    }
    memcpy(v0, d->qvel, nv * sizeof(double));
    for (int j = 0; j < nv; j++) d->qfrc_applied[j] = dot(rig->explicit_ + nv * j, v0, nv);
    int record = n % rig->every == 0;
    if (record) {
      memcpy(row, d->qpos, nq * sizeof(double));
      memcpy(row + nq, v0, nv * sizeof(double));
    }
    mj_step(m, d);
    for (int64_t i = 0; i < nc; i++) {
      double status = d->plugin_state[rig->block[i] + B_STATUS];
      if (status != 0.0) {
        *stop = n;
        *corner = i;
        return status == 1.0 ? RIG_BOTTOMED : RIG_SOLVER;
      }
    }
    for (int j = 0; j < nv; j++) {
      if (!(fabs(d->qvel[j]) < MAX_SPEED && fabs(d->qpos[j]) < MAX_EXCURSION)) {
        *stop = n;
        *corner = -1;
        return RIG_DIVERGED;
      }
    }
    for (int64_t i = 0; i < nc; i++) {
      const double* b = d->plugin_state + rig->block[i];
      double v1 = dot(rig->stroke + nv * i, d->qvel, nv);
      double f = b[4] + 0.5 * b[5] * (v1 - b[3]);  // B_F0 + (B_C / 2)(v' - B_V)
      energy[i] += f * v1 * dt;
    }
    if (record) {
      memcpy(row + nq + nv, d->qvel, nv * sizeof(double));
      double* c = row + nq + 2 * nv;
      for (int64_t i = 0; i < nc; i++) {
        c[0] = d->ctrl[rig->act[3 * i]];
        c[1] = contact[i];
        memcpy(c + 2, d->plugin_state + rig->block[i], B_BLOCK * sizeof(double));
        c += 2 + B_BLOCK;
      }
      row += width;
      (*nrec)++;
    }
  }
  *stop = n1;
  *corner = -1;
  return RIG_OK;
}
