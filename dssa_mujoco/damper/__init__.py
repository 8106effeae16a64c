"""The damper: its physics, its bench and its fitting.

``valves`` holds the flow laws of the orifices and valves, ``hydraulics`` the
twin-tube model (state, continuity, implicit step, force; Lee & Moon),
``damper_params`` the damper's parameters and their defaults, ``damper_keys``
the same parameters as the C core's vector, ``dampers`` one interface (pure
functions of explicit state) for every damper mode; ``_core`` calls the C core
(``_native/dssa_core.c``), the one implementation of these laws; ``dyno``
strokes a damper on the simulated test bench and ``fit`` fits a damper's
parameters to measured forces.
"""
