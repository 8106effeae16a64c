"""The compiled core: its key table, its derived constants, its interface."""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from dssa_mujoco.damper import _core, damper_keys
from dssa_mujoco.damper.damper_params import DamperParams, HydraulicParams, ValveParams
from dssa_mujoco.mj import library

ROOT = Path(__file__).resolve().parents[1]


def test_the_key_header_is_what_the_parameter_classes_give():
    sys.path.insert(0, str(ROOT / 'tools'))
    import gen_damper_keys
    assert gen_damper_keys.HEADER.read_text() == gen_damper_keys.render(), (
        'run python tools/gen_damper_keys.py')


def test_the_plugin_takes_every_key_of_the_damper_table():
    names = library.attributes()
    assert names[:6] == ('mode', 'file', 'ride_keyframe', 'table.vel_mps', 'table.force_N',
                         'table.path')
    from dssa_mujoco.damper.end_stops import EndStopParams, plugin_config
    stops = tuple(plugin_config(EndStopParams()))
    assert names[6:6 + len(stops)] == stops
    assert names[6 + len(stops):] == tuple(k.name for k in damper_keys.keys())
    assert 'hydraulic.orifice.soft_half_length_m' in names
    assert 'passive.piston_valve.rebound.crack_Pa' in names
    assert _core.lib.dssa_param_count() == damper_keys.size()
    defaults = np.empty(damper_keys.size())
    _core.lib.dssa_param_defaults(_core.ptr(defaults))
    np.testing.assert_array_equal(defaults, damper_keys.vector(DamperParams())[0])


def test_the_derived_constants_follow_their_formulas():
    """The C core's constants against the closed forms, computed here."""
    h = HydraulicParams(piston_diameter_m=0.036, rod_diameter_m=0.022)
    c = h.constants('dssa')[0]
    a_p, a_rod = math.pi / 4 * 0.036 ** 2, math.pi / 4 * 0.022 ** 2
    assert c['a_p'] == pytest.approx(a_p, rel=1e-15)
    assert c['a_r'] == pytest.approx(a_p - a_rod, rel=1e-15)
    cd, rho = h.discharge_coefficient, h.oil_density_kg_per_m3
    assert c['cd_k'] == pytest.approx(cd * math.sqrt(2 / rho), rel=1e-15)
    v: ValveParams = h.piston_valve.compression
    a = rho / (2 * cd ** 2 * v.port_area_m2 ** 2)
    law = [v.crack_Pa, (v.full_open_Pa - v.crack_Pa) / v.max_flow_m3ps, a,
           v.full_open_Pa + a * v.max_flow_m3ps ** 2, a + v.full_open_Pa / v.max_flow_m3ps ** 2]
    np.testing.assert_allclose(c['piston_compression'], law, rtol=1e-14)
    assert c['piston_rebound'][2] == 0.0         # its port is shared with the bleed
    o = h.orifice
    assert c['ds_wh'] == pytest.approx(o.width_m * o.height_m, rel=1e-15)
    assert c['ds_mode'] == 1 and h.constants('soft')[0]['ds_mode'] == 2
    assert h.constants('hard')[0]['ds_mode'] == 0 == h.constants('passive')[0]['ds_mode']


def test_a_bad_vector_is_refused_with_its_key():
    values, given = damper_keys.vector(DamperParams())
    values[damper_keys.keys()[1].index] = 0.05      # rod wider than the piston
    record = np.zeros(1, dtype=_core.DAMPER)
    error = _core.ctypes.create_string_buffer(256)
    rc = _core.lib.dssa_build_damper(0, _core.ptr(values), given.ctypes.data,
                                     record.ctypes.data, error, len(error))
    assert rc == -1
    assert error.value.decode() == ('hydraulic.rod_diameter_m = 0.05 must be smaller than '
                                    'piston_diameter_m')


def test_the_config_of_a_damper_reads_back_as_the_same_damper():
    p = DamperParams(mode='passive', passive={'orifice': {'width_m': 0.003}},
                     hydraulic=HydraulicParams(bulk_modulus_Pa=1.3e9))
    config = damper_keys.config(p)
    assert config['mode'] == 'passive'
    assert config['hydraulic.bulk_modulus_Pa'] == '1300000000.0'
    assert config['passive.orifice.width_m'] == '0.003'
    back = damper_keys.from_config(config, 'test')
    assert back.hydraulic == p.hydraulic
    assert back.passive_hydraulic().orifice.width_m == 0.003
