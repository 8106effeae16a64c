"""Where the bundled models and scenarios live.

In a source checkout (or an editable install) they are the top-level
``models/`` and ``scenarios/`` folders; a wheel carries copies under
``dssa_mujoco/_data``.
"""

from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent


def _find(name: str) -> Path:
    for candidate in (_PACKAGE / '_data' / name, _PACKAGE.parent / name):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f'bundled folder {name!r} not found next to the package')


def models_dir() -> Path:
    return _find('models')


def scenarios_dir() -> Path:
    return _find('scenarios')


def model_path(name: str) -> Path:
    return models_dir() / f'{name}.xml'
