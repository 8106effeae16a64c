"""What a run of a vehicle recorded: the ``Record``, and the columns every
vehicle's dampers share (their pressures, read from the plugin state)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..damper import hydraulics as hy
from ..errors import SimulationError
from . import plugin as pl

HYDRAULIC_COLUMNS = ('p_comp_Pa', 'p_reb_Pa', 'p_res_Pa', 'ds_orifice_area_m2')


@dataclass
class Record:
    """What a run recorded: one array per column, and facts about the run."""

    columns: dict[str, np.ndarray]
    timestep_s: float
    sample_dt_s: float
    steps: int
    wall_s: float
    failure: SimulationError | None = None
    static: dict = field(default_factory=dict)
    damper_energy_J: float = 0.0       # sum of F v dt over every step

    def __getitem__(self, key: str) -> np.ndarray:
        return self.columns[key]

    @property
    def complete(self) -> bool:
        return self.failure is None

    @property
    def error(self) -> str | None:
        return None if self.failure is None else str(self.failure)


def sample_every(timestep_s: float, sample_hz: float) -> int:
    """Steps between output samples: every step up to ``sample_hz``."""
    return max(1, int(round(1.0 / (timestep_s * sample_hz))))


def hydraulic_columns(block: np.ndarray, damper) -> dict[str, np.ndarray]:
    """The pressures (a cavity at vapour pressure), the orifice's area and the
    cavitation flag of each sample, from the damper's plugin-state blocks
    (samples x block, ``plugin.B_*``); NaN and False without hydraulics."""
    n = len(block)
    if not damper.hydraulic:
        return dict.fromkeys(HYDRAULIC_COLUMNS, np.full(n, np.nan)) | {
            'cavitating': np.zeros(n, dtype=bool)}
    w, p_vap = block[:, pl.B_W:], damper.params.vapour_pressure_Pa
    return {'p_comp_Pa': np.maximum(w[:, hy.W_PC], p_vap),
            'p_reb_Pa': np.maximum(w[:, hy.W_PR], p_vap), 'p_res_Pa': w[:, hy.W_PA],
            'ds_orifice_area_m2': hy.ds_areas(damper.constants, block[:, pl.B_X]),
            'cavitating': w[:, hy.W_CAV] > 0.5}


def damper_columns(block: np.ndarray, v_end: np.ndarray) -> dict[str, np.ndarray]:
    """A damper's stroke (m), stroke rate (m/s), force (N, tension positive)
    and end-stop force (N, pushing the ends apart) at each sample, from its
    plugin-state blocks (samples x block) and the stroke rate at the end of
    each sample's step ``v_end``: the rate the trapezoidal mean of the step's
    two ends, the forces those the step applied, ``F0 + C (v_end - v)``."""
    v = block[:, pl.B_V]
    return {'damper_stroke_m': block[:, pl.B_X], 'damper_vel_mps': 0.5 * (v + v_end),
            'damper_force_N': block[:, pl.B_F0] + 0.5 * block[:, pl.B_C] * (v_end - v),
            'end_stop_force_N': block[:, pl.B_STOP] + block[:, pl.B_STOP_C] * (v_end - v)}

