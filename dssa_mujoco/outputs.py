"""Run folders and the files in them: CSV, JSON, resolved TOML.

Nothing here overwrites a user's results without ``force``; files are
written whole (to a temporary name, then renamed) so that a crash never
leaves a half-written file behind.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

from .errors import InputError


def prepare_dir(out: str | Path | None, *, force: bool, default_name: str,
                root: Path = Path('runs')) -> Path:
    """The output folder: ``out`` or a new ``runs/<name>_<time>``.

    Raises:
      InputError: if ``out`` exists, is not empty and ``force`` is not set.
    """
    if out is None:
        stamp = time.strftime('%Y%m%d-%H%M%S')
        path = root / f'{default_name}_{stamp}'
        i = 1
        while path.exists():
            i += 1
            path = root / f'{default_name}_{stamp}-{i}'
    else:
        path = Path(out)
        if path.exists() and not path.is_dir():
            raise InputError(f'--out {out}: exists and is not a folder')
        if path.is_dir() and any(path.iterdir()) and not force:
            raise InputError(f'--out {out}: folder exists and is not empty '
                             '(use --force to overwrite it)')
    path.mkdir(parents=True, exist_ok=True)
    return path


def write_text(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + '.tmp')
    tmp.write_text(text)
    os.replace(tmp, path)


def write_json(path: Path, data: dict) -> None:
    write_text(path, json.dumps(data, indent=2, allow_nan=False) + '\n')


def csv_text(columns: dict[str, np.ndarray], order=None) -> str:
    """CSV with a header row; NaN is written as an empty field.

    Numbers are written with 10 significant digits (``%.10g``), so the same
    run gives the same file byte for byte.
    """
    names = list(order or columns)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    fmt = ','.join(['%.10g'] * len(names))
    text = ','.join(names) + '\n' + ''.join(fmt % tuple(row) + '\n' for row in data.tolist())
    if 'nan' in text:
        lines = text.split('\n')
        text = '\n'.join([lines[0]] + [','.join('' if v == 'nan' else v for v in ln.split(','))
                                       if 'nan' in ln else ln for ln in lines[1:]])
    return text


def write_csv(path: Path, columns: dict[str, np.ndarray], order=None) -> None:
    write_text(path, csv_text(columns, order))


def read_csv(path: Path) -> dict[str, np.ndarray]:
    """Read a numeric CSV with a header row (empty fields become NaN)."""
    import io
    with open(path) as f:
        header = f.readline().strip().split(',')
        body = '\n' + f.read()
    # empty fields -> nan, so that NumPy's fast parser takes the file (twice:
    # each pass leaves every other one of a run of empty fields)
    for _ in range(2):
        body = body.replace(',,', ',nan,')
    body = body.replace(',\n', ',nan\n').replace('\n,', '\nnan,')
    if body.endswith(','):
        body += 'nan'
    data = np.loadtxt(io.StringIO(body), delimiter=',', ndmin=2)
    return {name: data[:, i] for i, name in enumerate(header)}
