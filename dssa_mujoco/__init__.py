"""dssa_mujoco: a displacement-sensitive twin-tube shock absorber in a MuJoCo quarter car.

The way through the package: scenario TOML (``scenario``) -> validated
parameters (``damper_params``, ``vehicle``, ``roads``) -> model built from
``models/*.xml`` (``models``) -> simulation (``simulation``: MuJoCo + damper
model from ``dampers``/``hydraulics`` + road input) -> recorded series ->
analysis (``metrics``, ``spectra``, ``iso2631``) -> outputs (``outputs``,
``plots``, ``report``).
"""

__version__ = '0.1.0'


def __getattr__(name):
    # DamperPlugin on first use: importing it loads MuJoCo and the compiled kernels.
    if name == 'DamperPlugin':
        from .plugin import DamperPlugin
        return DamperPlugin
    raise AttributeError(f'module {__name__!r} has no attribute {name!r}')


__all__ = ['DamperPlugin']
