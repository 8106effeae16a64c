"""End stops: the plugin's force law against the closed form, a static load on
the bump stop, and a 0.15 m bump at 40 km/h that the stop holds."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from scipy.optimize import brentq

from dssa_mujoco.analysis import validate as V
from dssa_mujoco.damper.end_stops import EndStopParams, force
from dssa_mujoco.mj.plugin import B_STOP, DamperPlugin
from dssa_mujoco.scenario import load_scenario
from dssa_mujoco.vehicles import kinds

MASS_XML = '''
<mujoco>
  <option timestep="0.001" integrator="implicitfast"/>
  <worldbody>
    <body name="mass">
      <joint name="stroke" type="slide" axis="0 0 1" damping="{damping}"/>
      <inertial pos="0 0 0" mass="{mass}" diaginertia="1 1 1"/>
    </body>
  </worldbody>
  <actuator><motor name="damper" joint="stroke"/></actuator>
</mujoco>
'''


def mass_on_stop(mass: float, stops: EndStopParams, seconds: float = 3.0,
                 damping: float = 5000.0):
    """A mass on a slide joint whose damper (linear, no damping of its own)
    carries the end stops: it falls onto the bump stop and settles."""
    spec = mujoco.MjSpec.from_string(MASS_XML.format(mass=mass, damping=damping))
    DamperPlugin.prepare(spec, {'damper': {'mode': 'linear', 'linear': {
        'c_rebound_Ns_per_m': 0.0, 'c_compression_Ns_per_m': 0.0}}},
        end_stops={'damper': stops})
    m = spec.compile()
    d = mujoco.MjData(m)
    plugin = DamperPlugin(m)
    for _ in range(int(seconds / m.opt.timestep)):
        mujoco.mj_step(m, d)
    return m, d, plugin


def test_the_force_law_is_progressive_unilateral_and_zero_in_the_free_travel():
    s = EndStopParams()
    x = np.array([0.0, -0.05, -0.08, -0.09, 0.05, 0.10])
    f = force(s, x, np.zeros_like(x))
    assert f[0] == f[1] == f[4] == 0.0
    d = 0.01
    assert f[2] == pytest.approx(s.bump_stop_k_N_per_m * d + s.bump_stop_k3_N_per_m3 * d ** 3)
    assert f[3] > 2 * f[2] > 0                     # progressive
    assert f[5] < 0                                # the rebound stop pulls the ends together
    # moving out of the stop fast: the damping cannot make it pull
    assert force(s, -0.075, 10.0) == 0.0


def test_a_static_load_on_the_bump_stop_meets_the_closed_form():
    """At rest the stop carries the weight: k d + k3 d^3 = m g."""
    stops = EndStopParams(bump_stop_travel_m=0.02)
    mass = 300.0
    m, d, plugin = mass_on_stop(mass, stops)
    g = -m.opt.gravity[2]
    want = brentq(lambda q: stops.bump_stop_k_N_per_m * q + stops.bump_stop_k3_N_per_m3 * q ** 3
                  - mass * g, 0.0, 1.0)
    deflection = -d.qpos[0] - stops.bump_stop_travel_m
    assert deflection == pytest.approx(want, rel=1e-4)
    b = d.plugin_state[plugin.blocks['damper']:]
    assert b[B_STOP] == pytest.approx(mass * g, rel=1e-4)
    assert abs(d.qvel[0]) < 1e-6


def test_without_stops_the_plugin_applies_none():
    c, mass, t = 400.0, 50.0, 0.3
    m, d, plugin = mass_on_stop(mass, EndStopParams(bump_stop_travel_m=5.0), seconds=t,
                                damping=c)
    assert d.plugin_state[plugin.blocks['damper'] + B_STOP] == 0.0
    # falling against the joint's damping alone: x = -(m g / c)(t - (m / c)(1 - e^(-c t / m)))
    g, tau = -m.opt.gravity[2], mass / c
    assert d.qpos[0] == pytest.approx(-(g * tau) * (t - tau * (1 - np.exp(-t / tau))), rel=0.01)


@pytest.mark.slow
def test_a_150_mm_bump_at_40_kmh_meets_the_bump_stop_and_validates():
    over = ['road.height_m=0.15', 'road.speed_kmh=40']
    scn, _ = load_scenario('bump_30kmh', overrides=over)
    rec = kinds.simulate(scn)
    assert rec.complete
    stroke, stop = rec['damper_stroke_m'], rec['end_stop_force_N']
    travel = scn.vehicle.bump_stop_travel_m
    assert stroke.min() > -(travel + 0.04)
    assert stroke.min() < -travel                  # it did reach the stop
    assert stop.max() > 1000.0
    # the stop force is where the stroke is past the stop's travel, and only there
    assert np.all(stop[stroke > -travel + 1e-6] <= 1e-9)
    without, _ = load_scenario('bump_30kmh', overrides=over + ['vehicle.bump_stop_travel_m=5.0'])
    free = kinds.simulate(without)
    assert free['damper_stroke_m'].min() < stroke.min() - 0.02
    checks = {c.name: c for c in V.validate(scn)}
    for name in ('timestep convergence', 'energy balance', 'fluid conservation'):
        assert checks[name].passed, checks[name].line()
    assert checks['energy balance'].details['end_stop_work_J'] > 0


def test_the_tire_touches_the_road_only_where_it_is_compressed():
    """The tire decides contact on penetration (and never pulls): a wheel in
    the air over a pothole's far edge, the road rising under it at several
    m/s, gets no force until the road reaches it."""
    scn, _ = load_scenario('pothole_40kmh', overrides=['road.speed_kmh=100',
                                                        'road.depth_m=0.08'])
    rec = kinds.simulate(scn)
    k_t = scn.vehicle.tire_k_N_per_m
    penetration = rec['road_m'] - rec['wheel_z_m'] + rec.static['tire_N'] / k_t
    force = rec['tire_force_N']
    assert np.any(penetration < 0)                 # the wheel did leave the road
    assert np.all(force[penetration <= 0] == 0.0)
    assert np.all(force >= 0.0)
    rising = np.abs(rec['road_vel_mps']) > 2.0
    assert np.any(rising & (penetration < 0))      # a road rising fast under a wheel in the air
