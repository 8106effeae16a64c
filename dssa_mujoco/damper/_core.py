"""The compiled core (``_native/dssa_core.c``), called through ctypes.

The C core is the one implementation of the damper's physics: the flow
laws, the hydraulic step and the algebraic dampers.  This module loads the
physics library (``_native/_core*.so``, built at install; it does not need
MuJoCo) and declares its functions; ``valves``, ``hydraulics`` and
``dampers`` wrap them in Python.

ctypes releases Python's lock around each call.
"""

from __future__ import annotations

import ctypes

import numpy as np

_VALVE = ('f8', 5)   # a valve law, dssa_core.h DSSA_P_CR ... DSSA_R_FULL

# The hydraulic constants: the layout of ``dssa_hydraulic`` in dssa_core.h.
CONSTANTS = np.dtype([
    ('a_p', 'f8'), ('a_r', 'f8'), ('a_rod', 'f8'), ('l_c', 'f8'), ('l_r', 'f8'),
    ('bulk', 'f8'), ('p_ref', 'f8'), ('dp_t', 'f8'), ('p_vap', 'f8'), ('p_atm', 'f8'),
    ('p_g0', 'f8'), ('v_g0', 'f8'), ('n_gas', 'f8'), ('cd_k', 'f8'),
    ('piston_bleed', 'f8'), ('piston_bleed_orifice', 'f8'), ('piston_port', 'f8'),
    ('piston_open_dp', 'f8'), ('piston_rebound', _VALVE), ('piston_compression', _VALVE),
    ('body_bleed', 'f8'), ('body_bleed_orifice', 'f8'), ('body_port', 'f8'),
    ('body_open_dp', 'f8'), ('body_rebound', _VALVE), ('body_compression', _VALVE),
    ('ds_mode', 'i8'), ('ds_wh', 'f8'), ('ds_center', 'f8'), ('ds_z1', 'f8'), ('ds_z2', 'f8'),
    ('f_coulomb', 'f8'), ('c_viscous', 'f8'), ('v_smooth', 'f8'),
    ('piston_full_dp', 'f8'), ('body_full_dp', 'f8'),
])

# Damper kinds of the C core (dssa_core.h, DSSA_HYDRAULIC ...).
HYDRAULIC, LINEAR, PIECEWISE, TABLE = range(4)

# ``dssa_damper``: kind, hydraulic constants, algebraic law, table.
DAMPER = np.dtype([('kind', 'i8'), ('h', CONSTANTS), ('a', 'f8', 11), ('ntable', 'i8'),
                   ('tv', 'u8'), ('tf', 'u8')])


from .._native import library_path  # noqa: E402  (the built libraries)


_D = ctypes.POINTER(ctypes.c_double)
_V = ctypes.c_void_p
_F = ctypes.c_double
_I64 = ctypes.c_int64

lib = ctypes.CDLL(str(library_path('_core')))
_SIGNATURES = {
    'dssa_orifice_flow': ([_F, _F, _F, _D], None),
    'dssa_valve_flow': ([_F, _D, _D], None),
    'dssa_ds_orifice_area': ([_F, _F, _F, _F, _F, _D], None),
    'dssa_shared_port_flow': ([_F, _F, _F, _D, _F, _F, _F, _F, _D], None),
    'dssa_ds_area': ([_V, _F, _D], None),
    'dssa_ds_area_many': ([_V, _D, _I64, _D], None),
    'dssa_piston_flow': ([_V, _F, _F, _F, _D], None),
    'dssa_body_flow': ([_V, _F, _F, _D], None),
    'dssa_density_ratio': ([_V, _F, _D], None),
    'dssa_oil_density_ratio': ([_V, _F, _D], None),
    'dssa_gas_volume': ([_V, _F], _F),
    'dssa_rod_force': ([_V, _F, _F, _F], _F),
    'dssa_friction': ([_V, _F, _D], None),
    'dssa_implicit_step': ([_V] + [_F] * 11 + [_D], None),
    'dssa_coupled_step': ([_V, _D, _F, _F, _F, _F], None),
    'dssa_drive_hydraulic': ([_V, _D, _D, _I64, _F, _D], ctypes.c_int),
    'dssa_steady_state': ([_V, _F, _F, _D], None),
    'dssa_rest_state': ([_V, _D, _F], None),
    'dssa_damper_step_out': ([_V, _D, _F, _F, _F, _F, _D], ctypes.c_int),
    'dssa_drive_stroke': ([_V, _D, _I64, _F, _D, _D, _D, _D, _D,
                           ctypes.POINTER(_I64)], ctypes.c_int),
    'dssa_param_count': ([], ctypes.c_int),
    'dssa_param_defaults': ([_D], None),
    'dssa_hydraulic_constants': ([ctypes.c_int, _D, _V, ctypes.c_char_p, ctypes.c_int],
                                 ctypes.c_int),
    'dssa_build_damper': ([ctypes.c_int, _D, _V, _V, ctypes.c_char_p, ctypes.c_int],
                          ctypes.c_int),
}
for _name, (_args, _res) in _SIGNATURES.items():
    _fn = getattr(lib, _name)
    _fn.argtypes, _fn.restype = _args, _res

WORKSPACE = 24


def doubles(n: int):
    """A C array of n doubles (ctypes), for results."""
    return (ctypes.c_double * n)()


def ptr(a: np.ndarray):
    """A ``double*`` to a contiguous float64 array."""
    return a.ctypes.data_as(_D)


def address(record: np.ndarray) -> int:
    """The address of a one-element structured array's record."""
    return record.ctypes.data
