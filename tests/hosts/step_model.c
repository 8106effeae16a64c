// A MuJoCo host in C that knows nothing of dssa_mujoco but its plugin
// library: loads it, loads a model file that declares dssa.damper, steps it
// from a given initial velocity and prints every actuator force per step.
//
//   step_model PLUGIN_LIBRARY MODEL_XML STEPS V0
#include <stdio.h>
#include <stdlib.h>

#include <mujoco/mujoco.h>

int main(int argc, char** argv) {
  if (argc != 5) {
    fprintf(stderr, "usage: %s PLUGIN_LIBRARY MODEL_XML STEPS V0\n", argv[0]);
    return 2;
  }
  mj_loadPluginLibrary(argv[1]);
  char error[1000] = "";
  mjModel* m = mj_loadXML(argv[2], NULL, error, sizeof(error));
  if (!m) {
    fprintf(stderr, "%s\n", error);
    return 1;
  }
  mjData* d = mj_makeData(m);
  int steps = atoi(argv[3]);
  for (int i = 0; i < m->nv; i++) d->qvel[i] = atof(argv[4]);
  for (int n = 0; n < steps; n++) {
    mj_step(m, d);
    for (int a = 0; a < m->nu; a++) printf("%.17g%c", d->actuator_force[a], a + 1 < m->nu ? ' ' : '\n');
  }
  mj_deleteData(d);
  mj_deleteModel(m);
  return 0;
}
