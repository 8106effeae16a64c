import numpy as np
import pytest

from dssa_mujoco.damper.damper_params import HydraulicParams


@pytest.fixture(scope='session')
def hparams():
    return HydraulicParams()


def sine_stroke(amplitude_m, frequency_hz, cycles, dt, offset_m=0.0):
    """x = offset + A sin(2 pi f t) over a whole number of cycles."""
    t = np.arange(0.0, cycles / frequency_hz, dt)
    return t, offset_m + amplitude_m * np.sin(2 * np.pi * frequency_hz * t)


def last_cycle(t, frequency_hz):
    period = 1.0 / frequency_hz
    return t >= t[-1] - period + 1e-12


def anti_damper(folder):
    """``--damper table`` overrides for a table that feeds energy in (its force
    falls with velocity): every scheme diverges with it, so the run must stop
    with the time and the reason."""
    path = folder / 'anti_damper.csv'
    path.write_text('vel_mps,force_N\n-1.0,20000.0\n1.0,-20000.0\n')
    return ['--damper', 'table', '--set', f'damper.table.path="{path}"']
