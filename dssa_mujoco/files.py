"""Files every layer may write and read: whole small files, CSV and
Parquet tables, a run's time series.

Small files are written whole (to a temporary name, then renamed) so that a
crash never leaves a half-written file behind; a run's time series is
written chunk by chunk as it is simulated (``TableWriter``), so that a long
run never holds its rows in memory and a stopped one keeps what it
simulated.  Output folders (``--out``, ``--force``, the folder lock) are
the command line's: ``apps.outputs``.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from .errors import InputError


def write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` whole: to ``path.tmp``, then renamed, so
    that a crash never leaves a half-written file."""
    tmp = path.with_name(path.name + '.tmp')
    tmp.write_text(text)
    os.replace(tmp, path)


def write_json(path: Path, data: dict) -> None:
    """Write ``data`` as indented JSON (``write_text``); NaN and infinities
    are refused (``ValueError``), as JSON has none."""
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


def csv_cell(v, float_format=repr) -> str:
    """One CSV cell of a results table: empty for None and non-finite floats,
    ``true``/``false``, floats by ``float_format`` (``repr``: read back exactly),
    text quoted where it holds a comma, a quote or a newline."""
    if v is None:
        return ''
    if isinstance(v, bool):
        return 'true' if v else 'false'
    if isinstance(v, float):
        return float_format(v) if math.isfinite(v) else ''
    s = str(v)
    return '"' + s.replace('"', "'") + '"' if (',' in s or '"' in s or '\n' in s) else s


def write_csv(path: Path, columns: dict[str, np.ndarray], order=None) -> None:
    """Write ``csv_text(columns, order)`` to ``path`` (``write_text``)."""
    write_text(path, csv_text(columns, order))


TABLE_FORMATS = ('csv', 'parquet')
TABLE_NAMES = {'csv': 'timeseries.csv', 'parquet': 'timeseries.parquet'}
PARQUET_ROW_GROUP = 65536


def _pyarrow(what: str):
    try:
        import pyarrow
        import pyarrow.parquet
    except ImportError:
        raise InputError(f'{what}: the Parquet format needs pyarrow '
                         '(pip install "dssa_mujoco[parquet]")') from None
    return pyarrow


def check_format(fmt: str, where: str = 'output.format') -> None:
    """Raise an InputError now if ``fmt`` cannot be written here."""
    if fmt not in TABLE_FORMATS:
        raise InputError(f'{where} = {fmt!r} must be one of {", ".join(TABLE_FORMATS)}')
    if fmt == 'parquet':
        _pyarrow(f'{where} = "parquet"')


class TableWriter:
    """A run's time series, appended chunk by chunk (``write``) to
    ``DIR/timeseries.csv`` or ``DIR/timeseries.parquet``.

    Every column is written as float64 (booleans as 0/1); in CSV a NaN is an
    empty field, in Parquet it stays NaN.  Use as a context manager: the file
    is complete and closed on exit, whatever stopped the run.
    """

    def __init__(self, folder: Path, names, fmt: str = 'csv'):
        check_format(fmt)
        self.names = list(names)
        self.fmt = fmt
        self.path = Path(folder) / TABLE_NAMES[fmt]
        self.rows = 0
        self._pending: list[dict] = []
        self._pending_rows = 0
        if fmt == 'csv':
            self._file = open(self.path, 'w')
            self._file.write(','.join(self.names) + '\n')
        else:
            pa = _pyarrow(str(self.path))
            self._schema = pa.schema([(n, pa.float64()) for n in self.names])
            self._file = pa.parquet.ParquetWriter(self.path, self._schema)

    def write(self, columns: dict) -> None:
        cols = {n: np.asarray(columns[n], dtype=float) for n in self.names}
        n = len(cols[self.names[0]])
        if n == 0:
            return
        self.rows += n
        if self.fmt == 'csv':
            self._file.write(csv_text(cols, self.names).split('\n', 1)[1])
            self._file.flush()
            return
        self._pending.append(cols)
        self._pending_rows += n
        if self._pending_rows >= PARQUET_ROW_GROUP:
            self._flush_parquet()

    def _flush_parquet(self) -> None:
        if not self._pending:
            return
        import pyarrow as pa
        arrays = [pa.array(np.concatenate([p[n] for p in self._pending])) for n in self.names]
        self._file.write_table(pa.Table.from_arrays(arrays, schema=self._schema))
        self._pending, self._pending_rows = [], 0

    def close(self) -> None:
        if self.fmt == 'parquet':
            self._flush_parquet()
        self._file.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def read_table(path: str | Path, columns=None) -> dict[str, np.ndarray]:
    """A numeric table from a ``.parquet`` or a CSV file (by its suffix):
    ``{column: float array}``, NaN where a CSV field is empty.

    ``columns``: only these (all when None).

    Raises:
      InputError: a missing file or column, an unreadable file, or Parquet
      without pyarrow installed.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f'{path}: no such file')
    if path.suffix == '.parquet':
        pa = _pyarrow(str(path))
        try:
            names = pa.parquet.read_schema(path).names
            missing = [c for c in columns or () if c not in names]
            if missing:
                raise InputError(f'{path}: no column {", ".join(missing)}')
            table = pa.parquet.read_table(path, columns=None if columns is None
                                          else list(columns))
        except (OSError, pa.ArrowException) as e:
            raise InputError(f'{path}: cannot read it ({e})') from None
        return {n: table.column(n).to_numpy().astype(float) for n in table.column_names}
    data = read_csv(path)
    if columns is None:
        return data
    missing = [c for c in columns if c not in data]
    if missing:
        raise InputError(f'{path}: no column {", ".join(missing)}')
    return {c: data[c] for c in columns}


def run_table_path(folder: str | Path) -> Path:
    """The time-series file of a run folder, whichever format.

    Raises:
      InputError: the folder holds none.
    """
    folder = Path(folder)
    for name in TABLE_NAMES.values():
        if (folder / name).is_file():
            return folder / name
    raise InputError(f'{folder}: not a run folder (no timeseries.csv or timeseries.parquet)')


def read_run_table(folder: str | Path, columns=None) -> dict[str, np.ndarray]:
    """The time series of a run folder, whichever format it was written in
    (``read_table`` of ``run_table_path``)."""
    return read_table(run_table_path(folder), columns)


def has_run_table(folder: str | Path) -> bool:
    """Whether ``folder`` holds a run's time series (either format)."""
    return any((Path(folder) / n).is_file() for n in TABLE_NAMES.values())


def read_csv(path: Path) -> dict[str, np.ndarray]:
    """Read a numeric CSV with a header row (empty fields become NaN)."""
    import io
    with open(path) as f:
        header = f.readline().strip().split(',')
        body = '\n' + f.read()
    if not body.strip():
        return {name: np.empty(0) for name in header}
    # empty fields -> nan, so that NumPy's fast parser takes the file (twice:
    # each pass leaves every other one of a run of empty fields)
    for _ in range(2):
        body = body.replace(',,', ',nan,')
    body = body.replace(',\n', ',nan\n').replace('\n,', '\nnan,')
    if body.endswith(','):
        body += 'nan'
    data = np.loadtxt(io.StringIO(body), delimiter=',', ndmin=2)
    return {name: data[:, i] for i, name in enumerate(header)}
