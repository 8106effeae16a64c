"""Exact linear theory of the full car: M, C, K of the same elements, and its
frequency response.

Coordinates ``q`` are the model's ``qpos`` (``full_car_model``): heave,
pitch, roll, then per corner mount, stroke, bush (the 7 degrees of freedom
of the classic full-car ride model, heave, pitch, roll and four wheel
heights, plus each corner's tube and piston on their mounts).  Each part's
height is a row ``a`` with ``z = a @ q`` (``full_car_model.corner_heights``),
so with Lagrange's equations::

    T = 1/2 (m_b heave'^2 + I_pitch pitch'^2 + I_roll roll'^2
             + sum over the corners' wheel, tube, piston of m (a q')^2)
    E = 1/2 sum_e k_e (j_e q)^2 + 1/2 sum_c k_t,c (a_wheel,c q - z_r,c)^2
    D = 1/2 sum_e c_e (j_e q')^2 + 1/2 sum_c c_t,c (a_wheel,c q' - z_r,c')^2

with elements ``e``: per corner the bush (``j`` = bush), the coil spring
(stroke + mount), the washers (-mount) and a linear damper of coefficient
``c`` (stroke); per axle the anti-roll bar (left minus right deflection,
mount + stroke + bush).  Hence ``M q'' + C q' + K q = B_k z_r + B_c z_r'``
and, for road inputs ``z_r = u e^{i w t}``, ``q = (K - w^2 M + i w C)^-1
(B_k + i w B_c) u``.
"""

from __future__ import annotations

import numpy as np

from .full_car_model import CORNER_JOINTS, corner_heights
from .full_car_params import CORNERS, FullCarParams

DOFS = ('heave', 'pitch', 'roll') + tuple(f'{c}_{j}' for c in CORNERS for j in CORNER_JOINTS)
Q = {name: i for i, name in enumerate(DOFS)}


def _unit(*terms) -> np.ndarray:
    j = np.zeros(len(DOFS))
    for name, coef in terms:
        j[Q[name]] += coef
    return j


def matrices(v: FullCarParams, c_damper: dict):
    """(M, C, K, B_k, B_c) of the full car with linear dampers ``c_damper[corner]`` (N s/m).

    ``B_k``, ``B_c`` have one column per corner (``CORNERS`` order).
    """
    n = len(DOFS)
    M = np.diag([v.body_mass_kg, v.body_pitch_inertia_kg_m2, v.body_roll_inertia_kg_m2]
                + [0.0] * (n - 3))
    K, C = np.zeros((n, n)), np.zeros((n, n))
    B_k, B_c = np.zeros((n, 4)), np.zeros((n, 4))

    def element(j, k, c):
        K[:] += k * np.outer(j, j)
        C[:] += c * np.outer(j, j)

    for i, corner in enumerate(CORNERS):
        p = v.corner(corner)
        rows = corner_heights(v, corner, n, Q)      # wheel, tube, piston, body
        for row, mass in zip(rows[:3], (p.wheel_mass_kg, p.tube_mass_kg, p.piston_mass_kg)):
            M += mass * np.outer(row, row)
        element(rows[0], p.tire_k_N_per_m, p.tire_c_Ns_per_m)
        B_k[:, i] = p.tire_k_N_per_m * rows[0]
        B_c[:, i] = p.tire_c_Ns_per_m * rows[0]
        element(_unit((f'{corner}_bush', 1.0)), p.bush_k_N_per_m, p.bush_c_Ns_per_m)
        element(_unit((f'{corner}_stroke', 1.0), (f'{corner}_mount', 1.0)),
                p.spring_k_N_per_m, 0.0)
        element(_unit((f'{corner}_mount', -1.0)),
                p.washer_upper_k_N_per_m + p.washer_lower_k_N_per_m,
                p.washer_upper_c_Ns_per_m + p.washer_lower_c_Ns_per_m)
        element(_unit((f'{corner}_stroke', 1.0)), 0.0, c_damper[corner])
    for axle, (left, right) in (('front', ('fl', 'fr')), ('rear', ('rl', 'rr'))):
        j = _unit(*[(f'{left}_{jn}', 1.0) for jn in CORNER_JOINTS],
                  *[(f'{right}_{jn}', -1.0) for jn in CORNER_JOINTS])
        element(j, v.anti_roll_k_N_per_m(axle), 0.0)
    return M, C, K, B_k, B_c


def response(v: FullCarParams, c_damper: dict, f_hz, inputs) -> np.ndarray:
    """Complex amplitudes of ``q`` (rows: frequencies) for road inputs
    ``inputs`` (four complex amplitudes, one per corner, m) at ``f_hz``."""
    M, C, K, B_k, B_c = matrices(v, c_damper)
    u = np.asarray(inputs, dtype=complex)
    out = []
    for f in np.atleast_1d(f_hz):
        w = 2 * np.pi * f
        out.append(np.linalg.solve(K - w * w * M + 1j * w * C, (B_k + 1j * w * B_c) @ u))
    return np.array(out)


HEAVE_INPUT = (1.0, 1.0, 1.0, 1.0)      # all four wheels together
PITCH_INPUT = (1.0, 1.0, -1.0, -1.0)    # front up while the rear goes down
ROLL_INPUT = (1.0, -1.0, 1.0, -1.0)     # left up while the right goes down


def stepped_sine(car, dampers, f_hz, inputs, amplitude_m: float, dt: float, *,
                 settle_cycles: int = 6, cycles: int = 4, min_settle_s: float = 4.0,
                 fade_s: float = 1.0, reference=None):
    """Simulated complex amplitudes of (heave, pitch, roll) per unit input.

    Each frequency: the four wheels driven by ``amplitude_m inputs[i]
    sin(2 pi f t)`` (faded in over ``fade_s`` or a cycle, whichever is longer,
    so as not to ring the body's modes), the steady state fitted
    over ``cycles`` whole cycles after ``settle_cycles`` (at least
    ``min_settle_s``) by least squares on sin and cos.

    ``reference``: if given, ``reference(t, z, zd)`` gives another response
    (samples x (heave, pitch, roll)) to the same input (height ``z`` and rate
    ``zd`` of a unit input pattern, m and m/s), read by the same fit; then
    (simulated, reference) amplitudes are returned.  Where the reference is
    the exact solution of the same equations, what is left of the fit's
    transient is the same in both.
    """
    from .full_car import run
    u = np.asarray(inputs, dtype=float)[:, None]
    out, ref = [], []
    for f in np.atleast_1d(f_hz):
        w = 2 * np.pi * f
        t_fade = max(fade_s, 1.0 / f)
        settle = max(settle_cycles / f, min_settle_s, t_fade + 2.0)
        n = int(round((settle + cycles / f) / dt))
        t = np.arange(n) * dt
        ramp = np.clip(t / t_fade, 0.0, 1.0)
        fade = 0.5 * (1 - np.cos(np.pi * ramp))
        dfade = np.where(ramp < 1.0, 0.5 * np.pi / t_fade * np.sin(np.pi * ramp), 0.0)
        z = amplitude_m * fade * np.sin(w * t)
        zd = amplitude_m * (fade * w * np.cos(w * t) + dfade * np.sin(w * t))
        rec = run(car, dampers, u * z, u * zd, dt)
        if rec.failure is not None:
            raise rec.failure
        tt = rec['t_s']
        keep = tt >= tt[-1] - cycles / f + 0.5 * dt
        basis = np.column_stack([np.sin(w * tt[keep]), np.cos(w * tt[keep])])

        def fit(y):
            (s, c), *_ = np.linalg.lstsq(basis, y[keep], rcond=None)
            return (s + 1j * c) / amplitude_m
        out.append([fit(rec[col]) for col in ('body_z_m', 'body_pitch_rad', 'body_roll_rad')])
        if reference is not None:
            y = reference(tt, z[:len(tt)], zd[:len(tt)])
            ref.append([fit(y[:, j]) for j in range(3)])
    return (np.array(out), np.array(ref)) if reference is not None else np.array(out)

