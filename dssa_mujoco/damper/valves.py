"""Flow laws of the damper's restrictions: orifices, spring-loaded valves, the
displacement-sensitive orifice.

Every function is a pure function of floats and returns the flow together with
its derivative, because the implicit pressure solver needs both.  Flows are
volume flows in m^3/s, pressure differences in Pa, areas in m^2.

Orifice (seed eqs. 6, 8, 11, 14, 16, 18, regularised)::

    Q = Cd A sqrt(2/rho) dp / (dp^2 + dp_t^2)^(1/4)

For |dp| >> dp_t this is the turbulent square-root law
Q = Cd A sqrt(2 |dp| / rho) sign(dp); below dp_t the flow becomes linear in dp
(laminar), so dQ/d(dp) stays finite at dp = 0.

Valve in series with its port restriction (seed eqs. 7, 12, 15, 19).  The
valve opens at the cracking pressure ``p_cr`` and is fully open at ``p_m`` with
flow ``q_m``; in between its flow is linear in its own pressure drop.  Beyond
full opening the disc rests on its stop and the valve is a fixed orifice that
passes ``q_m`` at ``p_m``.  The port is a turbulent orifice with
``dp_port = a Q^2``, ``a = rho / (2 Cd^2 A_port^2)``.  The series pair has the
exact closed-form solution::

    dp - p_cr = a Q^2 + b Q,  b = (p_m - p_cr)/q_m   (opening)
    dp        = (a + p_m/q_m^2) Q^2                  (fully open)

solved for Q without iteration.

Port shared by a bleed and a valve (seed eqs. 10-12, 13-15): the flow passes
the port to the node in front of the valve disc and divides there,
``dp = a Q^2 + s``, ``Q = Q_bleed(s) + Q_valve(s)``; one scalar root in the
node drop ``s`` (``shared_port_flow``).

The laws are those of the C core (``_native/dssa_core.c``); these are its
Python entry points, for tests, fits and the quasi-static characteristic.
"""

from __future__ import annotations

import math

import numpy as np

from . import _core

# Fields of a valve law array (see ``ValveParams.law``).
P_CR, B, A, DP_FULL, R_FULL = range(5)

_lib = _core.lib


def orifice_flow(dp: float, k: float, dp_t: float) -> tuple[float, float]:
    """Regularised orifice flow and its derivative.

    Args:
      dp: pressure difference across the orifice, Pa (sign gives direction).
      k: ``Cd * A * sqrt(2 / rho)``, m^3/s per sqrt(Pa).
      dp_t: laminar-turbulent transition pressure, Pa (> 0).

    Returns:
      (Q in m^3/s, dQ/d(dp) in m^3/(s Pa)).
    """
    out = _core.doubles(2)
    _lib.dssa_orifice_flow(dp, k, dp_t, out)
    return out[0], out[1]


def series_area(a1: float, a2: float) -> float:
    """Effective area of two turbulent orifices in series, m^2.

    From dp = dp1 + dp2 with dp_i = rho Q^2 / (2 Cd^2 A_i^2):
    1/A^2 = 1/A1^2 + 1/A2^2.  A zero area closes the path.
    """
    if a1 <= 0.0 or a2 <= 0.0:
        return 0.0
    return a1 * a2 / math.sqrt(a1 * a1 + a2 * a2)


def _law(law) -> np.ndarray:
    return np.ascontiguousarray(law, dtype=float)


def valve_flow(dp: float, law) -> tuple[float, float]:
    """One-way spring-loaded valve in series with its port, forward direction.

    Args:
      dp: pressure difference across valve and port together, Pa.
      law: array of the valve constants, indexed by
        ``P_CR``: cracking pressure, Pa;
        ``B``: opening slope (p_m - p_cr) / q_m, Pa s/m^3;
        ``A``: port coefficient rho / (2 Cd^2 A_port^2), Pa s^2/m^6;
        ``DP_FULL``: total pressure difference at full opening, p_m + a q_m^2;
        ``R_FULL``: fully-open coefficient a + p_m / q_m^2, Pa s^2/m^6.

    Returns:
      (Q >= 0 in m^3/s, dQ/d(dp)).  Zero below the cracking pressure.
    """
    out = _core.doubles(2)
    _lib.dssa_valve_flow(dp, _core.ptr(_law(law)), out)
    return out[0], out[1]


def ds_orifice_area(x: float, wh: float, x_center: float, z1: float,
                    z2: float) -> tuple[float, float]:
    """Area of the displacement-sensitive orifice in the cylinder wall (eq. 9).

    Soft zone ``|x - x_center| <= z1``: full area ``w h``.  Transient zone
    ``z1 < |x - x_center| <= z1 + z2``: the taper closes linearly,
    ``A = w h (1 - (|x - x_center| - z1) / z2)``, reaching 0 at the edge of the
    hard zone.  Hard zone: closed.  Continuous in x.

    Returns:
      (A in m^2, dA/dx in m^2/m).
    """
    out = _core.doubles(2)
    _lib.dssa_ds_orifice_area(x, wh, x_center, z1, z2, out)
    return out[0], out[1]


def shared_port_flow(dp: float, a_port: float, k_bleed: float, law, dp_t: float,
                     dp_open: float, k_series: float,
                     s_guess: float = -1.0) -> tuple[float, float, float]:
    """A port restriction feeding a bleed orifice and a valve in parallel (forward).

    The seed's eqs. 10-12 and 13-15: the flow passes the port (``dp_port =
    a_port Q^2``) to the node in front of the valve disc, where it divides
    between the bleed orifice and the valve::

        dp = a_port Q^2 + s,   Q = Q_bleed(s) + Q_valve(s)

    Below ``dp_open`` (the drop at which the valve sees its cracking
    pressure) only the bleed flows, and bleed and port are two orifices in
    series, ``k_series``.  Above it ``s`` is found by Newton's method from
    ``s_guess`` (a previous solution; ``s = dp`` without one), safeguarded by
    bisection on ``[p_cr, dp]``.

    Args:
      dp: pressure difference across the assembly in its forward direction, Pa.
      a_port: port coefficient rho / (2 Cd^2 A_port^2), Pa s^2/m^6.
      k_bleed: ``Cd A_bleed sqrt(2/rho)`` of the bleed orifice alone.
      law: the valve's law (``valve_flow``).
      dp_open: ``p_cr + a_port Q_bleed(p_cr)^2``, Pa.
      k_series: ``Cd A sqrt(2/rho)`` of bleed and port in series.
      s_guess: a guess of the node pressure drop s, Pa (<= 0: none).

    Returns:
      (Q in m^3/s, dQ/d(dp), s in Pa; -1 below ``dp_open``).
    """
    out = _core.doubles(3)
    _lib.dssa_shared_port_flow(dp, a_port, k_bleed, _core.ptr(_law(law)), dp_t, dp_open,
                               k_series, s_guess, out)
    return out[0], out[1], out[2]
