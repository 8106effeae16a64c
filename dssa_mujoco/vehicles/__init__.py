"""Roads and vehicles: what the damper is fitted to and driven over.

``roads`` makes the road profiles (ISO 8608 random roads, bumps, sines,
tracks), ``vehicle`` holds the quarter car's parameters and static loads, and
the ``full_car*`` modules the full car's parameters, model, step, linear
theory and the commands' full-car parts.
"""
