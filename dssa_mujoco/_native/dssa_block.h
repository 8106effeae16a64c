// The layout of a damper's block of plugin_state: written by the engine
// plugin (dssa_plugin.c), read by the vehicle loop (dssa_rig.c) and, through
// dssa_plugin_block_size, checked by the Python package (mj/plugin.py, B_*).
//
// Whether live, the time and stroke of the last commit, its stroke rate, the
// force parts (F0 + C (v' - v) over the coming step), the rod force now, the
// status, the end stops' explicit force and tangent, then the damper's
// workspace (dssa_core.h, DSSA_W_*).

#ifndef DSSA_BLOCK_H_
#define DSSA_BLOCK_H_

#include "dssa_core.h"

enum { B_LIVE, B_T, B_X, B_V, B_F0, B_C, B_FORCE, B_STATUS, B_STOP, B_STOP_C, B_W,
       BLOCK = B_W + DSSA_WORKSPACE };

// Values of B_STATUS.
enum { LIVE, BOTTOMED, SOLVER };

#endif  // DSSA_BLOCK_H_
