"""Linear models of the quarter car and the rig: M, C, K from the parameters.

Derived from the energy functions (kinetic T, potential E, dissipation D)
with Lagrange's equations, for a linear damper of coefficient ``c``::

    M x'' + C x' + K x = b_k x0 + b_c x0'

Rig (seed section F, coordinates x1 body, x2 tube, x3 piston)::

    T = 1/2 (m1 x1'^2 + m2 x2'^2 + m3 x3'^2)
    E = 1/2 k (x2 - x1)^2 + 1/2 (ku + kl)(x3 - x1)^2 + 1/2 kd (x2 - x0)^2
    D = 1/2 (cu + cl)(x3' - x1')^2 + 1/2 c (x3' - x2')^2 + 1/2 cd (x2' - x0')^2

so K = [[k + ku + kl, -k, -(ku + kl)], [-k, k + kd, 0], [-(ku + kl), 0, ku + kl]],
C = [[cu + cl, 0, -(cu + cl)], [0, c + cd, -c], [-(cu + cl), -c, c + cu + cl]],
b_k = (0, kd, 0), b_c = (0, cd, 0).  The quarter car adds the wheel between
the bush and the tire (coordinates wheel, tube, piston, body).
"""

from __future__ import annotations

import numpy as np


def _assemble(n: int, elements, masses):
    """Elements are (i, j, k, c) with j = None for the ground (road/base)."""
    M = np.diag(masses).astype(float)
    K = np.zeros((n, n))
    C = np.zeros((n, n))
    b_k = np.zeros(n)
    b_c = np.zeros(n)
    for i, j, k, c in elements:
        for A, val, b in ((K, k, b_k), (C, c, b_c)):
            A[i, i] += val
            if j is None:
                b[i] += val
            else:
                A[j, j] += val
                A[i, j] -= val
                A[j, i] -= val
    return M, C, K, b_k, b_c


def rig_matrices(v, c_damper: float):
    """(M, C, K, b_k, b_c) of the 3-DOF rig; dofs (body, tube, piston)."""
    body, tube, piston = 0, 1, 2
    kw = v.washer_upper_k_N_per_m + v.washer_lower_k_N_per_m
    cw = v.washer_upper_c_Ns_per_m + v.washer_lower_c_Ns_per_m
    elements = [(body, tube, v.spring_k_N_per_m, 0.0), (piston, body, kw, cw),
                (piston, tube, 0.0, c_damper), (tube, None, v.bush_k_N_per_m, v.bush_c_Ns_per_m)]
    return _assemble(3, elements, [v.body_mass_kg, v.tube_mass_kg, v.piston_mass_kg])


def quarter_car_matrices(v, c_damper: float):
    """(M, C, K, b_k, b_c) of the quarter car; dofs (wheel, tube, piston, body)."""
    wheel, tube, piston, body = 0, 1, 2, 3
    kw = v.washer_upper_k_N_per_m + v.washer_lower_k_N_per_m
    cw = v.washer_upper_c_Ns_per_m + v.washer_lower_c_Ns_per_m
    elements = [(wheel, None, v.tire_k_N_per_m, v.tire_c_Ns_per_m),
                (tube, wheel, v.bush_k_N_per_m, v.bush_c_Ns_per_m),
                (body, tube, v.spring_k_N_per_m, 0.0), (piston, body, kw, cw),
                (piston, tube, 0.0, c_damper)]
    return _assemble(4, elements, [v.wheel_mass_kg, v.tube_mass_kg, v.piston_mass_kg,
                                   v.body_mass_kg])


def time_response(M, C, K, b_k, b_c, t: np.ndarray, x0: np.ndarray,
                  v0: np.ndarray) -> np.ndarray:
    """Exact response x(t) of ``M x'' + C x' + K x = b_k x0 + b_c x0'`` from rest.

    The state ``(x, x')`` starts at zero (the static equilibrium) and the
    input height ``x0`` and rate ``v0`` (m, m/s, sampled at the uniform times
    ``t``, s) are taken as linear between samples; each interval is then
    solved exactly by the matrix exponential of the first-order system
    (``scipy.signal.lsim``), so stiff mount modes need no small step.

    Returns an array (len(t), ndof) of displacements from equilibrium, m.
    """
    from scipy import signal
    n = M.shape[0]
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ C]])
    B = np.vstack([np.zeros((n, 2)), np.column_stack([Mi @ b_k, Mi @ b_c])])
    out = np.hstack([np.eye(n), np.zeros((n, n))])
    system = signal.StateSpace(A, B, out, np.zeros((n, 2)))
    _, x, _ = signal.lsim(system, np.column_stack([x0, v0]), t, interp=True)
    return np.asarray(x).reshape(len(t), n)


def modes(M, C, K) -> tuple[np.ndarray, np.ndarray]:
    """Natural frequencies (Hz) and damping ratios of the damped system, lowest first.

    From the eigenvalues ``lambda`` of the first-order system: frequency
    ``|lambda| / 2 pi``, damping ratio ``-Re(lambda) / |lambda|``; one entry
    per oscillating mode (a complex pair), overdamped modes left out.
    """
    n = M.shape[0]
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ C]])
    lam = np.linalg.eigvals(A)
    lam = lam[lam.imag > 0]
    order = np.argsort(np.abs(lam))
    lam = lam[order]
    return np.abs(lam) / (2 * np.pi), -lam.real / np.abs(lam)
