"""The flow laws against their defining equations."""

import math

import numpy as np
import pytest

from dssa_mujoco.damper.damper_params import ValveParams
from dssa_mujoco.damper.valves import (ds_orifice_area, orifice_flow, series_area, shared_port_flow,
                                valve_flow)

RHO, CD = 850.0, 0.7
K = CD * 2e-6 * math.sqrt(2 / RHO)


@pytest.mark.parametrize('dp', [1e5, 1e6, -3e6])
def test_orifice_is_turbulent_far_from_zero(dp):
    q, _ = orifice_flow(dp, K, 1e2)
    exact = math.copysign(K * math.sqrt(abs(dp)), dp)
    assert q == pytest.approx(exact, rel=1e-5)


def test_orifice_is_linear_and_smooth_at_zero():
    dp_t = 1e4
    q1, g1 = orifice_flow(1.0, K, dp_t)
    q0, g0 = orifice_flow(0.0, K, dp_t)
    assert q0 == 0.0
    assert g0 == pytest.approx(K / math.sqrt(dp_t))
    assert q1 == pytest.approx(g0 * 1.0, rel=1e-6)
    for dp in (-2e4, -50.0, 0.0, 3e3, 5e5):
        h = 1e-3 * max(abs(dp), 1.0)
        fd = (orifice_flow(dp + h, K, dp_t)[0] - orifice_flow(dp - h, K, dp_t)[0]) / (2 * h)
        assert orifice_flow(dp, K, dp_t)[1] == pytest.approx(fd, rel=1e-5)


def test_series_area_matches_two_orifices():
    a1, a2 = 1.2e-6, 2.5e-6
    q = 1e-4
    dp = RHO / 2 * (q / (CD * a1)) ** 2 + RHO / 2 * (q / (CD * a2)) ** 2
    a = series_area(a1, a2)
    assert CD * a * math.sqrt(2 * dp / RHO) == pytest.approx(q, rel=1e-12)


@pytest.mark.parametrize('dp', [5.5e5, 8e5, 1.5e6, 2.9e6, 3.5e6, 6e6])
def test_valve_in_series_with_port_solves_its_equations(dp):
    v = ValveParams(crack_Pa=6e5, full_open_Pa=30e5, max_flow_m3ps=5.5e-4, port_area_m2=3e-5)
    law = np.array(v.law(RHO, CD))
    q, g = valve_flow(dp, law)
    if dp <= v.crack_Pa:
        assert q == 0.0 and g == 0.0
        return
    dp_port = RHO / 2 * (q / (CD * v.port_area_m2)) ** 2
    dp_valve = dp - dp_port
    if q <= v.max_flow_m3ps:   # opening: linear law of seed eq. 7
        assert q == pytest.approx(v.max_flow_m3ps * (dp_valve - v.crack_Pa)
                                  / (v.full_open_Pa - v.crack_Pa), rel=1e-9)
    else:                      # fully open: an orifice through (p_m, q_m)
        assert q == pytest.approx(v.max_flow_m3ps * math.sqrt(dp_valve / v.full_open_Pa),
                                  rel=1e-9)
    h = 1.0
    fd = (valve_flow(dp + h, law)[0] - valve_flow(dp - h, law)[0]) / (2 * h)
    assert g == pytest.approx(fd, rel=1e-4)


def test_valve_is_continuous_at_full_opening():
    law = np.array(ValveParams(6e5, 30e5, 5.5e-4, 3e-5).law(RHO, CD))
    dp_full = law[3]
    below, above = valve_flow(dp_full * (1 - 1e-12), law)[0], valve_flow(dp_full * (1 + 1e-12), law)[0]
    assert below == pytest.approx(5.5e-4, rel=1e-9)
    assert above == pytest.approx(below, rel=1e-9)


WH, Z1, Z2 = 1.5e-6, 8e-3, 6e-3


@pytest.mark.parametrize('x, expected', [(0.0, WH), (7.9e-3, WH), (-7.9e-3, WH),
                                         (11e-3, WH / 2), (-11e-3, WH / 2),
                                         (14.1e-3, 0.0), (-30e-3, 0.0)])
def test_orifice_area_zones(x, expected):
    assert ds_orifice_area(x, WH, 0.0, Z1, Z2)[0] == pytest.approx(expected, abs=1e-15)


@pytest.mark.parametrize('edge', [Z1, Z1 + Z2, -Z1, -(Z1 + Z2)])
def test_orifice_area_is_continuous_at_zone_edges(edge):
    eps = 1e-12
    lo = ds_orifice_area(edge - eps, WH, 0.0, Z1, Z2)[0]
    hi = ds_orifice_area(edge + eps, WH, 0.0, Z1, Z2)[0]
    assert abs(lo - hi) < 1e-9 * WH


def test_orifice_area_slope_and_offset_centre():
    a, da = ds_orifice_area(0.02 + 11e-3, WH, 0.02, Z1, Z2)
    assert a == pytest.approx(WH / 2)
    assert da == pytest.approx(-WH / Z2)
    assert ds_orifice_area(0.02 - 11e-3, WH, 0.02, Z1, Z2)[1] == pytest.approx(WH / Z2)


def _shared_assembly():
    """The default piston's rebound: the rebound ports feed bleed and blow-off."""
    from dssa_mujoco.damper.damper_params import PistonValveParams
    pv = PistonValveParams()
    k_bleed = CD * series_area(pv.bleed_area_m2, pv.bleed_port_area_m2) * math.sqrt(2 / RHO)
    a_port = pv.rebound.port_coefficient(RHO, CD)
    law = np.array(pv.rebound.law(RHO, CD, with_port=False))
    q_crack = orifice_flow(pv.rebound.crack_Pa, k_bleed, 1e4)[0]
    dp_open = pv.rebound.crack_Pa + a_port * q_crack ** 2
    k_series = CD * series_area(series_area(pv.bleed_area_m2, pv.bleed_port_area_m2),
                                pv.rebound.port_area_m2) * math.sqrt(2 / RHO)
    return pv, (a_port, k_bleed, law, 1e4, dp_open, k_series)


@pytest.mark.parametrize('dp', [2e5, 6.5e5, 1e6, 3e6, 4e6, 8e6])
def test_shared_port_divides_between_bleed_and_valve(dp):
    """Seed eqs. 13-15: dp = a Q^2 + s, Q = Q_bleed(s) + Q_valve(s), and the
    valve sees only the node pressure s."""
    pv, args = _shared_assembly()
    a_port, k_bleed, law, dp_t, dp_open, _ = args
    q, g, _ = shared_port_flow(dp, *args)
    s = dp - a_port * q * q
    if dp > dp_open:
        assert q == pytest.approx(orifice_flow(s, k_bleed, dp_t)[0] + valve_flow(s, law)[0],
                                  rel=1e-9)
        assert s > pv.rebound.crack_Pa
    else:
        assert valve_flow(s, law)[0] == 0.0
    h = 1e-3 * dp
    fd = (shared_port_flow(dp + h, *args)[0] - shared_port_flow(dp - h, *args)[0]) / (2 * h)
    assert g == pytest.approx(fd, rel=2e-3)


def test_shared_port_is_continuous_where_the_valve_cracks():
    _, args = _shared_assembly()
    dp_open = args[4]
    below = shared_port_flow(dp_open * (1 - 1e-9), *args)[0]
    above = shared_port_flow(dp_open * (1 + 1e-9), *args)[0]
    assert above == pytest.approx(below, rel=1e-3)


def test_a_shared_port_passes_less_than_separate_ports():
    """The bleed's flow also loses pressure in the blow-off's port."""
    pv, args = _shared_assembly()
    separate_law = np.array(pv.rebound.law(RHO, CD))
    dp = 3e6
    separate = orifice_flow(dp, args[5], 1e4)[0] + valve_flow(dp, separate_law)[0]
    assert shared_port_flow(dp, *args)[0] < separate
