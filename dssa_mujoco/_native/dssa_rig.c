// The stepping loop of a vehicle on its road: MuJoCo's mj_step, with the
// road's input set before each step and the raw state recorded.
//
// A vehicle has corners.  Each corner stands on a tire (a unilateral
// spring-damper between the road and the wheel, through three actuators whose
// controls are its force, stiffness and damping), is driven by the road
// through one input actuator (the rig's base), or stands on a post (a mocap
// body that the road moves vertically; the model's own contacts and tendons
// carry the wheel).  Before each step:
//
//   tire:   contact = z_r - z_w + delta0 > 0 and kt (z_r - z_w + delta0) + ct (v_r - v_w) > 0;
//           ctrl[force] = kt (z_r + delta0) + ct v_r - ct_e v_w,
//           ctrl[stiffness] = -kt, ctrl[damping] = -ct_i    (zero without contact)
//   input:  ctrl[input] = kd z_r + cd v_r
//   post:   mocap_pos[post].z = z0 + z_r
//
// with the wheel's height z_w = row . qpos and rate v_w = row . qvel; and
// qfrc_applied = E qvel, the explicit half of the linear elements' trapezoidal
// forces (dssa_mujoco.mj.stepper).  The dampers step inside mj_step (the
// dssa.damper plugin).  Every `every` steps a sample is recorded: qpos and
// qvel before the step, qvel after it, and per corner the tire's force
// control (a post: the vertical load it carries, post_load), the contact flag,
// the damper's stroke rate and the head of its plugin-state block after it
// (B_RECORDED); and per site its height, from its height z0 in the ride pose,
// and its vertical velocity before and after the step (the site's Jacobian at
// the step's start); and per row r of the linear outputs r . qpos (where
// nq = nv) and r . qvel before and after it.
//
// Nothing is written into the model.

#include <math.h>
#include <string.h>

#include <mujoco/mujoco.h>

#include "dssa_block.h"
#include "dssa_core.h"

enum { RIG_OK, RIG_BOTTOMED, RIG_SOLVER, RIG_DIVERGED };
// A corner's constants.
enum { K_KT, K_CT, K_CT_I, K_CT_E, K_DELTA0, K_KD, K_CD, K_Z0, NK };
// What a corner stands on.
enum { C_TIRE, C_INPUT, C_POST };
// The head of a damper's block (dssa_block.h) that a sample records: the
// block's own fields and the workspace's pressures, forces and cavity flag
// (DSSA_W_PC .. DSSA_W_CAV), all that the columns read (the rest is the
// solver's state).
enum { B_RECORDED = B_W + DSSA_W_CAV + 1 };

static const double MAX_SPEED = 100.0;     // m/s of any coordinate: the run diverged
static const double MAX_EXCURSION = 10.0;  // m (or rad) from the reference pose

// Rows of a sparse matrix: row i's entries are value[k] in column index[k]
// for k in start[i] .. start[i+1]-1.  The loop's linear maps (the explicit
// forces, the wheels' heights, the strokes, the recorded rows) have a few
// entries in each row of nv.
typedef struct {
  const int64_t* start;
  const int64_t* index;
  const double* value;
} sparse_rows;

typedef struct {
  int64_t ncorner;
  int64_t every;            // steps between samples
  int64_t nsteps;           // length of the road arrays
  sparse_rows explicit_;    // nv x nv
  const int64_t* act;       // ncorner x 3: tire force, stiffness, damping actuators;
                            // input actuator, -1, -1; post's mocap index, body, -1
  const int64_t* type;      // ncorner: C_*
  const double* k;          // ncorner x NK
  sparse_rows wheel;        // ncorner x nv: the wheel's height row
  sparse_rows stroke;       // ncorner x nv: the damper's stroke-rate row
  const int64_t* block;     // ncorner: offset of the damper's block in plugin_state
  const double* zr;         // ncorner x nsteps: road height under each corner, m
  const double* vr;         // ncorner x nsteps: its rate, m/s
  int64_t nsite;
  const int64_t* site;      // nsite: sites whose height is recorded
  const double* site_z0;    // nsite: their heights in the ride pose, m
  int64_t nrow;
  sparse_rows rows;         // nrow x nv: linear outputs r . qpos (if nq = nv), r . qvel
} dssa_rig;

static double dot(const double* a, const double* x, int n) {
  double s = 0.0;
  for (int j = 0; j < n; j++) s += a[j] * x[j];
  return s;
}

// Row i of a times x, summed in the order of the columns: the dense row's dot
// product bit for bit (its zeros add nothing to a finite sum).
static double dot_row(const sparse_rows* a, int64_t i, const double* x) {
  double s = 0.0;
  for (int64_t k = a->start[i]; k < a->start[i + 1]; k++) s += a->value[k] * x[a->index[k]];
  return s;
}

// Row i of a times x, y and z in one pass: three independent sums, each in
// dot_row's order (bit for bit), whose additions overlap.
static void dot_row3(const sparse_rows* a, int64_t i, const double* x, const double* y,
                     const double* z, double out[3]) {
  double sx = 0.0, sy = 0.0, sz = 0.0;
  for (int64_t k = a->start[i]; k < a->start[i + 1]; k++) {
    double v = a->value[k];
    int64_t j = a->index[k];
    sx += v * x[j];
    sy += v * y[j];
    sz += v * z[j];
  }
  out[0] = sx;
  out[1] = sy;
  out[2] = sz;
}

// MuJoCo's stage-timer callback, mjcb_time, for a host that suspends it while
// it steps (dssa_mujoco.mj.timers): through this library, which links MuJoCo,
// on every platform.
DSSA_API mjfTime dssa_timer_callback(void) { return mjcb_time; }
DSSA_API void dssa_set_timer_callback(mjfTime f) { mjcb_time = f; }

// For the host that reads the samples (mj/stepper.py checks it).
DSSA_API int64_t dssa_rig_recorded_block(void) { return B_RECORDED; }

DSSA_API int64_t dssa_rig_sample_size(const mjModel* m, const dssa_rig* rig) {
  return m->nq + 2 * m->nv + rig->ncorner * (3 + B_RECORDED) + 3 * rig->nsite + 3 * rig->nrow;
}

// Tension of tendon t, N: its spring beyond the dead band [lo, hi] of its
// spring length, and its damper (MuJoCo's passive tendon force, negated).
static double tendon_tension(const mjModel* m, const mjData* d, int t) {
  double length = d->ten_length[t], lo = m->tendon_lengthspring[2 * t];
  double hi = m->tendon_lengthspring[2 * t + 1], k = m->tendon_stiffness[t];
  double spring = length > hi ? k * (length - hi) : length < lo ? k * (length - lo) : 0.0;
  return spring + m->tendon_damping[t] * d->ten_velocity[t];
}

// The vertical load (N, downward positive) that body `post` carries from the
// model's contacts and from the springs and dampers of the spatial tendons
// that end at one of its sites, at the positions of the last mj_forward.
DSSA_API double dssa_post_load(const mjModel* m, const mjData* d, int post) {
  double up = 0.0;     // vertical force on the post
  for (int t = 0; t < m->ntendon; t++) {
    int adr = m->tendon_adr[t], num = m->tendon_num[t];
    int wadr = d->ten_wrapadr[t], wnum = d->ten_wrapnum[t];
    if (num < 2 || wnum < 2 || m->wrap_type[adr] != mjWRAP_SITE) continue;
    if (m->tendon_stiffness[t] == 0.0 && m->tendon_damping[t] == 0.0) continue;
    double tension = tendon_tension(m, d, t);
    for (int end = 0; end < 2; end++) {
      int w = end ? adr + num - 1 : adr;
      if (m->wrap_type[w] != mjWRAP_SITE || m->site_bodyid[m->wrap_objid[w]] != post) continue;
      const double* at = d->wrap_xpos + 3 * (end ? wadr + wnum - 1 : wadr);
      const double* next = d->wrap_xpos + 3 * (end ? wadr + wnum - 2 : wadr + 1);
      double dx[3] = {next[0] - at[0], next[1] - at[1], next[2] - at[2]};
      double length = mju_norm3(dx);
      if (length > 0.0) up += tension * dx[2] / length;   // the tendon pulls toward next
    }
  }
  for (int i = 0; i < d->ncon; i++) {
    const mjContact* c = d->contact + i;
    int b1 = m->geom_bodyid[c->geom[0]], b2 = m->geom_bodyid[c->geom[1]];
    if (b1 != post && b2 != post) continue;
    double f[6], z = 0.0;
    mj_contactForce(m, d, i, f);
    for (int k = 0; k < 3; k++) z += f[k] * c->frame[3 * k + 2];   // world z of the force on geom 2
    if (b2 == post) up += z;
    if (b1 == post) up -= z;
  }
  return -up;
}

// Samples are gathered in a tile of `tile_rows` samples before they go to
// rec, so that each field's samples go out together: a flush touches each
// field's page once per tile, where every sample touched every field's page
// (a full car's 179 fields lie cap * 8 bytes apart, and the scattered stores
// missed the TLB).  TILE_DOUBLES (128 KiB) bounds the tile on the stack.
enum { TILE = 16, TILE_DOUBLES = 16384 };

// Writes the tile's first `count` samples (tile[j * width + f]: field f of
// the j-th) to rec from sample *nrec on, and counts them.
static void flush_tile(const double* tile, int64_t count, int64_t width, double* rec,
                       int64_t cap, int64_t* nrec) {
  double* to = rec + *nrec;
  if (count == TILE) {   // a full tile: a loop of known length
    for (int64_t f = 0; f < width; f++) {
      for (int j = 0; j < TILE; j++) to[f * cap + j] = tile[j * width + f];
    }
  } else {
    for (int64_t f = 0; f < width; f++) {
      for (int64_t j = 0; j < count; j++) to[f * cap + j] = tile[j * width + f];
    }
  }
  *nrec += count;
}

// Steps n0 .. n1-1.  rec receives the samples field by field: field f of
// sample j at rec[f * cap + j] (dssa_rig_sample_size fields, cap samples at
// most), so that each field's samples are contiguous for the host; *nrec
// counts them (every sample recorded is in rec when this returns).  energy[i]
// accumulates corner i's damper work F v dt.
// Returns RIG_* and the step at which it stopped in *stop (n1 if none), the
// corner in *corner.
DSSA_API int dssa_rig_run(const mjModel* m, mjData* d, const dssa_rig* rig, int64_t n0,
                          int64_t n1, double* rec, int64_t cap, int64_t* nrec, double* energy,
                          int64_t* stop, int64_t* corner) {
  int nq = m->nq, nv = m->nv;
  double dt = m->opt.timestep;
  int64_t nc = rig->ncorner, width = dssa_rig_sample_size(m, rig);
  double v0[nv > 0 ? nv : 1], jac[3 * (nv > 0 ? nv : 1)];
  int contact[nc > 0 ? nc : 1];
  double v1[nc > 0 ? nc : 1];          // each damper's stroke rate after the step
  int64_t tile_rows = width * TILE <= TILE_DOUBLES ? TILE : 1;
  double tile[tile_rows * (width > 0 ? width : 1)];   // samples not yet in rec (flush_tile)
  int64_t pending = 0;     // samples in the tile
  double* row = tile;      // the sample being recorded: the tile's next
  for (int64_t n = n0; n < n1; n++) {
    for (int64_t i = 0; i < nc; i++) {
      const double* k = rig->k + NK * i;
      const int64_t* a = rig->act + 3 * i;
      double z_road = rig->zr[i * rig->nsteps + n], v_road = rig->vr[i * rig->nsteps + n];
      if (rig->type[i] == C_POST) {
        contact[i] = 0;
        d->mocap_pos[3 * a[0] + 2] = k[K_Z0] + z_road;
      } else if (rig->type[i] == C_TIRE) {
        double zw = dot_row(&rig->wheel, i, d->qpos);
        double vw = dot_row(&rig->wheel, i, d->qvel);
        // In contact where the tire is compressed and pushes: not while the
        // road, rising fast, has not reached the wheel yet; nor pulling.
        double pen = z_road - zw + k[K_DELTA0];
        contact[i] = pen > 0.0 && k[K_KT] * pen + k[K_CT] * (v_road - vw) > 0.0;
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
    for (int j = 0; j < nv; j++) d->qfrc_applied[j] = dot_row(&rig->explicit_, j, v0);
    int record = n % rig->every == 0;
    if (record) {
      row = tile + pending * width;
      memcpy(row, d->qpos, nq * sizeof(double));
      memcpy(row + nq, v0, nv * sizeof(double));
    }
    mj_step(m, d);
    for (int64_t i = 0; i < nc; i++) {
      double status = d->plugin_state[rig->block[i] + B_STATUS];
      if (status != LIVE) {
        flush_tile(tile, pending, width, rec, cap, nrec);
        *stop = n;
        *corner = i;
        return status == BOTTOMED ? RIG_BOTTOMED : RIG_SOLVER;
      }
    }
    for (int j = 0; j < nv; j++) {
      if (!(fabs(d->qvel[j]) < MAX_SPEED && fabs(d->qpos[j]) < MAX_EXCURSION)) {
        flush_tile(tile, pending, width, rec, cap, nrec);
        *stop = n;
        *corner = -1;
        return RIG_DIVERGED;
      }
    }
    for (int64_t i = 0; i < nc; i++) {
      const double* b = d->plugin_state + rig->block[i];
      v1[i] = dot_row(&rig->stroke, i, d->qvel);
      double f = b[B_F0] + 0.5 * b[B_C] * (v1[i] - b[B_V]);
      energy[i] += f * v1[i] * dt;
    }
    if (record) {
      memcpy(row + nq + nv, d->qvel, nv * sizeof(double));
      double* c = row + nq + 2 * nv;
      for (int64_t i = 0; i < nc; i++) {
        if (rig->type[i] == C_POST) {
          c[0] = dssa_post_load(m, d, (int)rig->act[3 * i + 1]);
          c[1] = c[0] > 0.0;
        } else {
          c[0] = d->ctrl[rig->act[3 * i]];
          c[1] = contact[i];
        }
        c[2] = v1[i];
        memcpy(c + 3, d->plugin_state + rig->block[i], B_RECORDED * sizeof(double));
        c += 3 + B_RECORDED;
      }
      for (int64_t s = 0; s < rig->nsite; s++) {
        int id = (int)rig->site[s];
        mj_jacSite(m, d, jac, NULL, id);
        c[0] = d->site_xpos[3 * id + 2] - rig->site_z0[s];
        c[1] = dot(jac + 2 * nv, v0, nv);
        c[2] = dot(jac + 2 * nv, d->qvel, nv);
        c += 3;
      }
      for (int64_t r = 0; r < rig->nrow; r++) {
        // qpos at the step's start is the sample's head
        dot_row3(&rig->rows, r, row, v0, d->qvel, c);
        if (nq != nv) c[0] = NAN;
        c += 3;
      }
      if (++pending == tile_rows) {
        flush_tile(tile, pending, width, rec, cap, nrec);
        pending = 0;
      }
    }
  }
  flush_tile(tile, pending, width, rec, cap, nrec);
  *stop = n1;
  *corner = -1;
  return RIG_OK;
}
