// dssa.damper: the damper as a MuJoCo engine plugin (an actuator plugin).
//
//   <extension><plugin plugin="dssa.damper">
//     <instance name="front_left"><config key="mode" value="dssa"/></instance>
//   </plugin></extension>
//   <actuator>
//     <plugin name="fl_damper" plugin="dssa.damper" instance="front_left" joint="fl_susp"/>
//   </actuator>
//
// Each actuator of an instance is one damper.  Its stroke x is the actuator's
// length (extension positive) from its length in the ride pose (qpos0, or the
// keyframe named by config ride_keyframe); its force is minus the damper's
// tension.  Inside every mj_step, in the actuation stage (actuator lengths and
// velocities current), the plugin commits the step just taken, x_last -> x,
// and predicts the coming one (dssa_core.c): F_n now, F_pred at the step's
// end, c = dF_pred/dv.  Over the step the damper applies the trapezoidal mean
//     (F_n + F_pred)/2 + (c/2)(v' - v),
// implicit in the end-of-step stroke rate v'.  The explicit part is the
// actuator's force; the tangent -c/2 is the actuator's ctrl, which MuJoCo's
// implicitfast and implicit integrators take as the actuator's velocity
// derivative when the actuator has gaintype="affine" gainprm="0 0 1" (the
// default class of the MJCF helper, docs/plugin.md).  Without that gain the
// tangent cannot reach the integrator: the plugin warns once and the coupling
// is explicit.
//
// End stops (config bump_stop.* and rebound_stop.*; none unless configured):
// elastomer stops between the damper's ends, progressive,
//     F = k d + k3 d^3 + c d'   (d the stop's deflection beyond its free travel
//                                from the ride pose, F >= 0 pushing the ends apart
//                                at the bump stop, pulling them together at the
//                                rebound stop),
// stepped by the trapezoidal rule as the model's linear elements are
// (stepper.trapezoidal_model), implicit in the end-of-step stroke rate v':
// the stop applies F(x, v) + (K h/4 + C/2)(v' - v), with K = dF/dx and
// C = dF/dv, so that a stiff stop stays stable and second-order accurate at
// the step of the rest of the model.  The explicit part and the tangent join
// the damper's in the actuator's force and ctrl.
//
// State (plugin_state, BLOCK numbers per actuator, dssa_block.h): whether live, the time and
// stroke of the last commit, its stroke rate, the force parts, the status,
// the end stops' explicit force and tangent, then the damper's workspace.
// The state advances once per step: a second evaluation at the same time
// changes nothing; a time that goes back or jumps restarts the damper at rest
// at the current stroke.

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mjplugin.h>
#include <mujoco/mujoco.h>

#include "dssa_block.h"
#include "dssa_core.h"
#include "dssa_keys.h"

// Configuration attributes: the special keys, then every key of dssa_keys.h.
enum { A_MODE, A_FILE, A_RIDE_KEYFRAME, A_TABLE_VEL, A_TABLE_FORCE, A_TABLE_PATH,
       A_BUMP_TRAVEL, A_BUMP_K, A_BUMP_K3, A_BUMP_C, A_REBOUND_TRAVEL, A_REBOUND_K,
       A_REBOUND_K3, A_REBOUND_C, A_NSPECIAL };
// The end stops' keys, from A_BUMP_TRAVEL on, and the smallest value of each.
enum { NSTOP = A_NSPECIAL - A_BUMP_TRAVEL };

// An end stop: free travel from the ride pose (m), stiffness (N/m), cubic
// stiffness (N/m^3), damping (N s/m).
typedef struct {
  double travel, k, k3, c;
} end_stop;
static const char* attributes[A_NSPECIAL + DSSA_NKEY];

typedef struct {
  dssa_damper damper;
  double lo, hi;          // travel of the stroke, m
  int nact;
  int* act;               // the instance's actuators
  double* l0;             // their lengths in the ride pose
  int* implicit;          // whether each one's tangent reaches the integrator
  double* table;          // the table mode's velocities and forces
  end_stop bump, rebound; // travel INFINITY: no stop
} instance;

//---------------------------------- configuration -------------------------------------------------

static const char* config(const mjModel* m, int id, int attr) {
  const char* s = mj_getPluginConfig(m, id, attributes[attr]);
  return s ? s : "";
}

static const char* instance_name(const mjModel* m, int id) {
  const char* name = mj_id2name(m, mjOBJ_PLUGIN, id);
  return name ? name : "(unnamed)";
}

// Numbers of a space- or comma-separated list; returns the count, or -1.
static int parse_numbers(const char* s, double* out, int max) {
  int n = 0;
  while (*s) {
    while (*s == ' ' || *s == ',' || *s == '\t' || *s == '\n') s++;
    if (!*s) break;
    char* end;
    double x = strtod(s, &end);
    if (end == s || n >= max) return -1;
    out[n++] = x;
    s = end;
  }
  return n;
}

// Reads a table CSV with columns vel_mps, force_N (any order, '#' comments).
static int read_table_csv(const char* path, double** v, double** f, int* n, char* err,
                          int size) {
  FILE* file = fopen(path, "r");
  if (!file) {
    snprintf(err, size, "table.path = '%s': cannot be read", path);
    return -1;
  }
  char line[1024];
  int iv = -1, iforce = -1, cap = 0;
  *n = 0;
  *v = *f = NULL;
  while (fgets(line, sizeof(line), file)) {
    if (line[0] == '#' || line[0] == '\n' || line[0] == '\r') continue;
    if (iv < 0) {  // the header
      int col = 0;
      for (char* tok = strtok(line, ",\r\n"); tok; tok = strtok(NULL, ",\r\n"), col++) {
        while (*tok == ' ') tok++;
        if (!strncmp(tok, "vel_mps", 7)) iv = col;
        if (!strncmp(tok, "force_N", 7)) iforce = col;
      }
      if (iv < 0 || iforce < 0) {
        snprintf(err, size, "table.path = '%s': needs columns vel_mps, force_N", path);
        fclose(file);
        return -1;
      }
      continue;
    }
    double x = NAN, y = NAN;
    int col = 0;
    for (char* tok = strtok(line, ",\r\n"); tok; tok = strtok(NULL, ",\r\n"), col++) {
      char* end;
      double value = strtod(tok, &end);
      if (end == tok) value = NAN;
      if (col == iv) x = value;
      if (col == iforce) y = value;
    }
    if (!isfinite(x) || !isfinite(y)) {
      snprintf(err, size, "table.path = '%s': row %d has a value that is not a number", path,
               *n + 1);
      fclose(file);
      return -1;
    }
    if (*n == cap) {
      cap = cap ? 2 * cap : 64;
      *v = realloc(*v, cap * sizeof(double));
      *f = realloc(*f, cap * sizeof(double));
    }
    (*v)[*n] = x;
    (*f)[*n] = y;
    (*n)++;
  }
  fclose(file);
  return 0;
}

// Sorts the table by velocity and checks it: at least two rows, no repeats.
static int check_table(double* v, double* f, int n, char* err, int size) {
  for (int i = 1; i < n; i++) {  // insertion sort: tables are short
    double x = v[i], y = f[i];
    int j = i - 1;
    for (; j >= 0 && v[j] > x; j--) {
      v[j + 1] = v[j];
      f[j + 1] = f[j];
    }
    v[j + 1] = x;
    f[j + 1] = y;
  }
  if (n < 2) {
    snprintf(err, size, "the table damper needs at least two rows of vel_mps, force_N");
    return -1;
  }
  for (int i = 1; i < n; i++) {
    if (v[i] == v[i - 1]) {
      snprintf(err, size, "the damper table has the velocity %g twice", v[i]);
      return -1;
    }
  }
  return 0;
}

// Reads and checks an instance's configuration into `out` (table owned by it).
static int configure(const mjModel* m, int id, instance* out, char* err, int size) {
  double values[DSSA_NPARAM];
  uint8_t given[DSSA_NPARAM];
  char why[256];
  memset(out, 0, sizeof(*out));
  memset(given, 0, sizeof(given));
  dssa_param_defaults(values);

  const char* mode_name = config(m, id, A_MODE);
  int mode = -1;
  if (!*mode_name) mode_name = "dssa";
  for (int i = 0; i < DSSA_NMODE; i++) {
    if (!strcmp(mode_name, dssa_mode_names[i])) mode = i;
  }
  if (mode < 0) {
    snprintf(err, size, "mode = '%s' is not a damper mode (dssa, passive, soft, hard, linear, "
             "piecewise, table)", mode_name);
    return -1;
  }
  if (*config(m, id, A_FILE)) {
    snprintf(err, size, "file = '%s': a [damper] TOML file is read by the Python package "
             "(DamperPlugin.prepare or dssa_mujoco.load_model); in the model give its keys as "
             "config", config(m, id, A_FILE));
    return -1;
  }
  for (int k = 0; k < DSSA_NKEY; k++) {
    const char* s = config(m, id, A_NSPECIAL + k);
    if (!*s) continue;
    const dssa_key_info* key = &dssa_keys[k];
    double parsed[3];
    int n = parse_numbers(s, parsed, 3);
    if (n != key->count) {
      snprintf(err, size, "%s = '%s' must be %d number%s", key->name, s, key->count,
               key->count > 1 ? "s" : "");
      return -1;
    }
    for (int j = 0; j < n; j++) {
      values[key->index + j] = parsed[j];
      given[key->index + j] = 1;
    }
  }
  if (dssa_build_damper(mode, values, given, &out->damper, why, sizeof(why))) {
    snprintf(err, size, "%s", why);
    return -1;
  }
  double stop[NSTOP] = {INFINITY, 0.0, 0.0, 0.0, INFINITY, 0.0, 0.0, 0.0};
  for (int k = 0; k < NSTOP; k++) {
    const char* s = config(m, id, A_BUMP_TRAVEL + k);
    if (!*s) continue;
    double x;
    if (parse_numbers(s, &x, 1) != 1 || !(x >= 0.0) || !isfinite(x)) {
      snprintf(err, size, "%s = '%s' must be a number >= 0", attributes[A_BUMP_TRAVEL + k], s);
      return -1;
    }
    stop[k] = x;
  }
  out->bump = (end_stop){stop[0], stop[1], stop[2], stop[3]};
  out->rebound = (end_stop){stop[4], stop[5], stop[6], stop[7]};
  out->lo = -INFINITY;
  out->hi = INFINITY;
  if (out->damper.kind == DSSA_HYDRAULIC) {
    // 2 % of each chamber is left when the damper is taken to bottom out
    out->lo = -0.98 * out->damper.h.l_c;
    out->hi = 0.98 * out->damper.h.l_r;
  }
  if (mode == DSSA_MODE_TABLE) {
    double *v = NULL, *f = NULL;
    int n = 0;
    const char *sv = config(m, id, A_TABLE_VEL), *sf = config(m, id, A_TABLE_FORCE);
    const char* path = config(m, id, A_TABLE_PATH);
    if (*sv || *sf) {
      int cap = 1;
      for (const char* p = sv; *p; p++) cap += (*p == ' ' || *p == ',');
      v = malloc(cap * sizeof(double));
      f = malloc(cap * sizeof(double));
      n = parse_numbers(sv, v, cap);
      if (n < 0 || parse_numbers(sf, f, cap) != n) {
        snprintf(err, size, "table.vel_mps and table.force_N must be lists of numbers of one "
                 "length");
        free(v);
        free(f);
        return -1;
      }
    } else if (*path) {
      if (read_table_csv(path, &v, &f, &n, err, size)) {
        free(v);
        free(f);
        return -1;
      }
    } else {
      snprintf(err, size, "mode = 'table' needs table.path (a CSV with columns vel_mps, "
               "force_N) or table.vel_mps and table.force_N");
      return -1;
    }
    if (check_table(v, f, n, err, size)) {
      free(v);
      free(f);
      return -1;
    }
    out->table = malloc(2 * n * sizeof(double));
    memcpy(out->table, v, n * sizeof(double));
    memcpy(out->table + n, f, n * sizeof(double));
    free(v);
    free(f);
    out->damper.ntable = n;
    out->damper.tv = out->table;
    out->damper.tf = out->table + n;
  }
  return 0;
}

// Length of actuator a at the positions qpos (a scalar transmission: slide or
// hinge joint, or a fixed tendon), or NAN for another transmission.
static double actuator_length_at(const mjModel* m, int a, const mjtNum* qpos) {
  double gear = m->actuator_gear[6 * a];
  int target = m->actuator_trnid[2 * a];
  if (m->actuator_trntype[a] == mjTRN_JOINT) {
    int type = m->jnt_type[target];
    if (type == mjJNT_SLIDE || type == mjJNT_HINGE) return gear * qpos[m->jnt_qposadr[target]];
    return NAN;
  }
  if (m->actuator_trntype[a] == mjTRN_TENDON) {
    int adr = m->tendon_adr[target], num = m->tendon_num[target];
    double length = 0.0;
    for (int i = adr; i < adr + num; i++) {
      if (m->wrap_type[i] != mjWRAP_JOINT) return NAN;
      length += m->wrap_prm[i] * qpos[m->jnt_qposadr[m->wrap_objid[i]]];
    }
    return gear * length;
  }
  return NAN;
}

static int count_actuators(const mjModel* m, int id) {
  int n = 0;
  for (int a = 0; a < m->nu; a++) n += m->actuator_plugin[a] == id;
  return n;
}

static void release(instance* inst) {
  if (!inst) return;
  free(inst->act);
  free(inst->l0);
  free(inst->implicit);
  free(inst->table);
  free(inst);
}

// The instance's configuration and actuators, or NULL with a message.
static instance* make_instance(const mjModel* m, int id, char* err, int size) {
  instance* inst = calloc(1, sizeof(instance));
  char why[512];
  if (configure(m, id, inst, why, sizeof(why))) {
    snprintf(err, size, "dssa.damper instance '%s': %s", instance_name(m, id), why);
    free(inst);
    return NULL;
  }
  const mjtNum* ride = m->qpos0;
  const char* key = config(m, id, A_RIDE_KEYFRAME);
  if (*key) {
    int k = mj_name2id(m, mjOBJ_KEY, key);
    if (k < 0) {
      snprintf(err, size, "dssa.damper instance '%s': ride_keyframe = '%s' is not a keyframe "
               "of the model", instance_name(m, id), key);
      release(inst);
      return NULL;
    }
    ride = m->key_qpos + k * m->nq;
  }
  inst->nact = count_actuators(m, id);
  inst->act = calloc(inst->nact + 1, sizeof(int));
  inst->l0 = calloc(inst->nact + 1, sizeof(double));
  inst->implicit = calloc(inst->nact + 1, sizeof(int));
  int j = 0;
  for (int a = 0; a < m->nu; a++) {
    if (m->actuator_plugin[a] != id) continue;
    double l0 = actuator_length_at(m, a, ride);
    const char* name = mj_id2name(m, mjOBJ_ACTUATOR, a);
    if (isnan(l0)) {
      snprintf(err, size, "dssa.damper actuator '%s': its transmission is not a scalar length; "
               "a damper needs a slide or hinge joint or a fixed tendon", name ? name : "");
      release(inst);
      return NULL;
    }
    const mjtNum* g = m->actuator_gainprm + mjNGAIN * a;
    inst->act[j] = a;
    inst->l0[j] = l0;
    inst->implicit[j] = m->actuator_gaintype[a] == mjGAIN_AFFINE && g[0] == 0 && g[1] == 0
                        && g[2] == 1 && m->actuator_dyntype[a] == mjDYN_NONE;
    j++;
  }
  return inst;
}

//---------------------------------- callbacks -----------------------------------------------------

static int nstate(const mjModel* m, int id) {
  // called while the model compiles: a bad configuration fails the compilation
  char err[640];
  instance* inst = make_instance(m, id, err, sizeof(err));
  if (!inst) {
    mju_error("%s", err);
    return 0;
  }
  int n = inst->nact;
  release(inst);
  return BLOCK * n;
}

static void reset(const mjModel* m, mjtNum* state, void* data, int id) {
  int n = count_actuators(m, id);
  // not live: the first evaluation starts each damper at rest at its stroke
  memset(state, 0, BLOCK * n * sizeof(mjtNum));
}

static int init(const mjModel* m, mjData* d, int id) {
  char err[640];
  instance* inst = make_instance(m, id, err, sizeof(err));
  if (!inst) {
    mju_warning("%s", err);
    return -1;
  }
  if (m->opt.integrator != mjINT_IMPLICITFAST && m->opt.integrator != mjINT_IMPLICIT) {
    mju_warning("dssa.damper instance '%s': the integrator must be implicitfast or implicit "
                "(the damper's tangent is applied implicitly; Euler and RK4 would treat it "
                "explicitly or evaluate it several times a step)", instance_name(m, id));
    release(inst);
    return -1;
  }
  // warnings once per process (a rollout makes many data of one model)
  static int warned_explicit = 0, warned_hinge = 0;
  for (int j = 0; j < inst->nact; j++) {
    int a = inst->act[j];
    const char* name = mj_id2name(m, mjOBJ_ACTUATOR, a);
    if (!inst->implicit[j] && !warned_explicit) {
      warned_explicit = 1;
      mju_warning("dssa.damper actuator '%s': without gaintype=\"affine\" gainprm=\"0 0 1\" "
                  "the damper's tangent cannot reach the implicit integrator; it is coupled "
                  "explicitly (see the plugin's documentation)", name ? name : "");
    }
    int target = m->actuator_trnid[2 * a];
    if (m->actuator_trntype[a] == mjTRN_JOINT && m->jnt_type[target] == mjJNT_HINGE
        && m->actuator_gear[6 * a] == 1.0 && !warned_hinge) {
      warned_hinge = 1;
      mju_warning("dssa.damper actuator '%s': on a hinge the stroke is the angle times gear "
                  "(m/rad); with gear 1 an angle in radians is taken as metres of stroke: give "
                  "gear the lever arm from the hinge to the damper", name ? name : "");
    }
  }
  d->plugin_data[id] = (uintptr_t)inst;
  reset(m, d->plugin_state + m->plugin_stateadr[id], inst, id);
  return 0;
}

static void destroy(mjData* d, int id) {
  release((instance*)d->plugin_data[id]);
  d->plugin_data[id] = 0;
}

// The end stops' force at stroke x and rate v, pushing the ends apart, with
// its derivatives in x and v (see the top).
static double stop_force(const instance* inst, double x, double v, double* dfdx, double* dfdv) {
  *dfdx = *dfdv = 0.0;
  const end_stop* b = &inst->bump;
  const end_stop* r = &inst->rebound;
  double d = -x - b->travel;     // the bump stop's deflection
  if (d > 0.0) {
    double f = b->k * d + b->k3 * d * d * d - b->c * v;
    if (f <= 0.0) return 0.0;
    *dfdx = -(b->k + 3.0 * b->k3 * d * d);
    *dfdv = -b->c;
    return f;
  }
  d = x - r->travel;             // the rebound stop's
  if (d > 0.0) {
    double f = r->k * d + r->k3 * d * d * d + r->c * v;
    if (f <= 0.0) return 0.0;
    *dfdx = -(r->k + 3.0 * r->k3 * d * d);
    *dfdv = -r->c;
    return -f;
  }
  return 0.0;
}

// The end stops' parts of block b at stroke x and rate v: the explicit force
// and the tangent over the coming step (implicit: whether the tangent reaches
// the integrator; if not, the stop is explicit).
static void stop_step(const instance* inst, mjtNum* b, double x, double v, double dt,
                      int implicit) {
  double dfdx, dfdv;
  double f = stop_force(inst, x, v, &dfdx, &dfdv);
  b[B_STOP] = f;
  b[B_STOP_C] = implicit ? 0.25 * dfdx * dt + 0.5 * dfdv : 0.0;
}

// Brings one damper's block b to time t at stroke x and rate v (see the top).
static void tick(const instance* inst, mjtNum* b, double t, double x, double v, double dt,
                 int implicit) {
  double t_last = b[B_T];
  dssa_step_result r = {0.0, 0.0, 0.0, 1};
  if (b[B_LIVE] == 0.0 || t < t_last || t > t_last + 1.5 * dt) {
    dssa_rest_state(&inst->damper, b + B_W, x);
    b[B_LIVE] = 1.0;
    b[B_X] = x;
    b[B_STATUS] = LIVE;
  } else if (t == t_last) {
    return;
  }
  b[B_T] = t;
  if (b[B_STATUS] == LIVE) {
    if (!(inst->lo < x && x < inst->hi)) {
      b[B_STATUS] = BOTTOMED;
    } else {
      r = dssa_damper_step(&inst->damper, b + B_W, b[B_X], x, v, dt);
      if (!r.ok) b[B_STATUS] = SOLVER;
    }
  }
  b[B_X] = x;
  b[B_V] = v;
  stop_step(inst, b, x, v, dt, implicit);
  if (b[B_STATUS] != LIVE) {
    b[B_F0] = b[B_C] = b[B_FORCE] = 0.0;
    return;
  }
  b[B_F0] = 0.5 * (r.force + r.force_pred);
  b[B_C] = r.tangent;
  b[B_FORCE] = r.force;
}

static void compute(const mjModel* m, mjData* d, int id, int capability) {
  const instance* inst = (const instance*)d->plugin_data[id];
  mjtNum* state = d->plugin_state + m->plugin_stateadr[id];
  double dt = m->opt.timestep;
  for (int j = 0; j < inst->nact; j++) {
    int a = inst->act[j];
    mjtNum* b = state + BLOCK * j;
    tick(inst, b, d->time, d->actuator_length[a] - inst->l0[j], d->actuator_velocity[a], dt,
         inst->implicit[j]);
    // the actuator pushes the stroke apart: minus the damper's tension, plus
    // the end stops' push
    d->actuator_force[a] = -b[B_F0] + b[B_STOP];
    if (inst->implicit[j]) d->ctrl[m->actuator_ctrladr[a]] = -0.5 * b[B_C] + b[B_STOP_C];
  }
}

mjPLUGIN_LIB_INIT(dssa_damper) {
  static const char* special[A_NSPECIAL] = {
      "mode", "file", "ride_keyframe", "table.vel_mps", "table.force_N", "table.path",
      "bump_stop.travel_m", "bump_stop.k_N_per_m", "bump_stop.k3_N_per_m3",
      "bump_stop.c_Ns_per_m", "rebound_stop.travel_m", "rebound_stop.k_N_per_m",
      "rebound_stop.k3_N_per_m3", "rebound_stop.c_Ns_per_m"};
  for (int i = 0; i < A_NSPECIAL; i++) attributes[i] = special[i];
  for (int i = 0; i < DSSA_NKEY; i++) attributes[A_NSPECIAL + i] = dssa_keys[i].name;
  mjpPlugin plugin;
  mjp_defaultPlugin(&plugin);
  plugin.name = "dssa.damper";
  plugin.capabilityflags |= mjPLUGIN_ACTUATOR;
  plugin.nattribute = A_NSPECIAL + DSSA_NKEY;
  plugin.attributes = attributes;
  plugin.nstate = nstate;
  plugin.init = init;
  plugin.destroy = destroy;
  plugin.reset = reset;
  plugin.compute = compute;
  mjp_registerPlugin(&plugin);
}

// For hosts that need the layout of the state (the Python package checks it).
DSSA_API int dssa_plugin_block_size(void) { return BLOCK; }

// The slot MuJoCo registered dssa.damper in (-1 if none), and the names of
// its configuration attributes, so that a host can read an instance's
// configuration from mjModel.plugin_attr.
DSSA_API int dssa_plugin_slot(void) {
  int slot = -1;
  mjp_getPlugin("dssa.damper", &slot);
  return slot;
}

DSSA_API int dssa_plugin_nattribute(void) { return A_NSPECIAL + DSSA_NKEY; }

DSSA_API const char* dssa_plugin_attribute(int i) {
  return (i >= 0 && i < A_NSPECIAL + DSSA_NKEY) ? attributes[i] : NULL;
}
