"""The damper: its physics, its bench and its fitting.

``valves`` holds the flow laws of the orifices and valves, ``hydraulics`` the
twin-tube model (state, continuity, implicit step, force; Lee & Moon),
``damper_params`` the damper's parameters and their defaults, ``dampers`` one
interface (pure functions of explicit state) for every damper mode; ``dyno``
strokes a damper on the simulated test bench and ``fit`` fits a damper's
parameters to measured forces.
"""
