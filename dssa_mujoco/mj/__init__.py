"""The MuJoCo side: the damper plugin, the models and the coupled step.

``plugin`` is ``DamperPlugin`` (also ``dssa_mujoco.DamperPlugin``), which puts
any damper of the ``damper`` layer on actuators of a MuJoCo model through the
compiled control callback of ``_callback``; ``_mjc`` calls MuJoCo's C step
directly; ``models`` builds the bundled MJCF models with a scenario's
parameters; ``simulation`` is the coupled step of MuJoCo, damper and road
input that records one run.
"""
