"""The MuJoCo side: the engine plugin, the models and the stepper.

``library`` finds and loads the engine plugin ``dssa.damper`` (the compiled
core's shared library); ``plugin`` is ``DamperPlugin`` (also
``dssa_mujoco.DamperPlugin``), the Python front that adds the plugin to an
``MjSpec`` and reads each damper's state; ``models`` builds the bundled MJCF
models with a scenario's parameters; ``stepper`` is the compiled loop that
steps a vehicle on its road, and ``simulation`` records one run of the
quarter car or the rig with it; ``dyno_bench`` is the damper test bench (its
load cell, and a ``damper.dyno`` programme run on it).
"""
