"""dssa_mujoco: a displacement-sensitive twin-tube shock absorber in a MuJoCo quarter car.

The way through the package: scenario TOML (``scenario``) -> validated
parameters (``damper.damper_params``, ``vehicles.vehicle``, ``vehicles.roads``)
-> model built from ``models/*.xml`` (``mj.models``) -> simulation
(``vehicles.kinds.simulate``: MuJoCo + damper model from
``damper.dampers``/``damper.hydraulics`` + road input) -> recorded series ->
analysis (``analysis.metrics``, ``analysis.spectra``, ``analysis.iso2631``) ->
outputs (``apps.outputs``, ``analysis.plots``, ``analysis.report``).

Layers (sub-packages); ``errors``, ``params``, ``resources``, ``scenario``,
and ``progress`` stay at the top level::

    damper/       the damper: its physics, its bench and its fitting
    mj/           the MuJoCo side: the damper plugin, the models and the coupled step
    vehicles/     roads and vehicles: what the damper is fitted to and driven over
    analysis/     what a run's records mean: metrics, spectra, checks, plots and reports
    apps/         the commands: what ``dssa`` does with a scenario and where it writes
"""

__version__ = '0.1.0'

# The engine plugin dssa.damper: any model that declares it compiles and runs
# in this process from here on.
from .mj.library import load as _load_plugin, plugin_library  # noqa: E402

_load_plugin()


def __getattr__(name):
    if name == 'DamperPlugin':
        from .mj.plugin import DamperPlugin
        return DamperPlugin
    raise AttributeError(f'module {__name__!r} has no attribute {name!r}')


__all__ = ['DamperPlugin', 'plugin_library']
