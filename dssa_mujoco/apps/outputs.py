"""Run folders and the files in them: CSV, Parquet, JSON, resolved TOML.

Nothing here overwrites a user's results without ``force``.  Small files are
written whole (to a temporary name, then renamed) so that a crash never
leaves a half-written file behind; a run's time series is written chunk by
chunk as it is simulated (``TableWriter``), so that a long run never holds
its rows in memory and a stopped one keeps what it simulated.
"""

from __future__ import annotations

import json
import math
import os
import time
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path

import numpy as np

from ..errors import InputError


LOCK_NAME = '.dssa.lock'
ASIDE_PREFIX = '.dssa-replaced-'
# What this tool writes: a folder holding one of these is an output folder.
OUTPUT_MARKERS = ('scenario.resolved.toml', 'metrics.json', 'timeseries.csv',
                  'timeseries.parquet', 'results.csv', 'comparison.csv', 'report.html',
                  'validation.json', 'fit.json', 'fitted.toml', 'loops.csv',
                  'characteristic.csv')
_COMMAND: ContextVar[list | None] = ContextVar('dssa_output_folders', default=None)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:     # alive, someone else's
        return True
    return True


def lock_folder(path: Path) -> Path:
    """Take ``path/.dssa.lock`` (holding this process's id) or refuse.

    A lock whose process is gone is stale and taken over.

    Raises:
      InputError: another live process holds the folder.
    """
    lock = path / LOCK_NAME
    for _ in range(3):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                pid = int(lock.read_text().strip() or 0)
            except (OSError, ValueError):
                pid = 0
            if pid > 0 and _pid_alive(pid):
                raise InputError(f'--out {path}: another dssa process (pid {pid}) is writing '
                                 'to this folder; wait for it to end or choose another '
                                 '--out') from None
            try:                 # stale: its process is gone
                lock.unlink()
            except FileNotFoundError:
                pass
            continue
        with os.fdopen(fd, 'w') as f:
            f.write(f'{os.getpid()}\n')
        return lock
    raise InputError(f'--out {path}: cannot take the folder\'s lock {lock}')


class _Folder:
    """An output folder prepared by the running command: locked; with
    ``--force`` its old contents set aside until the command ends."""

    def __init__(self, path: Path, created: list[Path], aside: Path | None, lock: Path,
                 kept: set[str]):
        self.path, self.created, self.aside, self.lock = path, created, aside, lock
        self.kept = kept        # names that were there and stay (never removed)

    def commit(self) -> None:
        """The command ran: drop the old contents, release the lock."""
        import shutil
        if self.aside is not None:
            shutil.rmtree(self.aside, ignore_errors=True)
        self.lock.unlink(missing_ok=True)

    def abandon(self) -> None:
        """An input error stopped the command: remove what it wrote, put the
        old contents back, remove the folders it created."""
        import shutil
        for p in list(self.path.iterdir()):
            if p not in (self.lock, self.aside) and p.name not in self.kept:
                shutil.rmtree(p) if p.is_dir() and not p.is_symlink() else p.unlink()
        if self.aside is not None:
            for p in self.aside.iterdir():
                os.replace(p, self.path / p.name)
            self.aside.rmdir()
        self.lock.unlink(missing_ok=True)
        for p in self.created:          # deepest first; only if empty
            try:
                p.rmdir()
            except OSError:
                break


@contextmanager
def command_folders():
    """The scope of one command: every folder ``prepare_dir`` prepares in it
    is locked until the scope ends; an ``InputError`` out of it removes what
    the command wrote (and the folders it created) and puts back what
    ``--force`` would have replaced; any other end replaces it for good."""
    held: list[_Folder] = []
    token = _COMMAND.set(held)
    try:
        yield held
    except InputError:
        for f in reversed(held):
            f.abandon()
        raise
    except BaseException:
        for f in reversed(held):
            f.commit()
        raise
    else:
        for f in reversed(held):
            f.commit()
    finally:
        _COMMAND.reset(token)


def prepare_dir(out: str | Path | None, *, force: bool, default_name: str,
                root: Path = Path('runs'), reuse: bool = False) -> Path:
    """The output folder: ``out`` or a new ``runs/<name>_<time>``.

    ``force`` replaces the contents of an existing output folder (one holding
    results of this tool: nothing of an older run stays), and writes into any
    other non-empty folder without removing what is there; ``reuse`` keeps
    the contents (a sweep resuming).  Inside
    ``command_folders`` the folder is locked against a second process and
    cleaned up after an input error (see there).

    Raises:
      InputError: if ``out`` is a file, exists non-empty without ``force`` or
      ``reuse``, or another process is writing to it.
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
    old = [p for p in path.iterdir() if p.name != LOCK_NAME] if path.is_dir() else []
    if old and not (force or reuse):
        raise InputError(f'--out {out}: folder exists and is not empty '
                         '(use --force to overwrite it)')
    # --force replaces an output folder's contents; in any other folder it
    # writes next to what is there and removes none of it.
    replace = bool(old) and force and not reuse and any(
        (path / m).exists() or any(path.glob(f'*/{m}')) for m in OUTPUT_MARKERS)
    created = []
    p = path
    while not p.exists():
        created.append(p)
        p = p.parent
    path.mkdir(parents=True, exist_ok=True)
    held = _COMMAND.get()
    lock = lock_folder(path) if held is not None else None
    aside = None
    if replace:
        import shutil
        if held is None:        # no command scope: replace at once
            for q in old:
                shutil.rmtree(q) if q.is_dir() and not q.is_symlink() else q.unlink()
        else:
            aside = path / f'{ASIDE_PREFIX}{os.getpid()}'
            aside.mkdir()
            for q in old:
                os.replace(q, aside / q.name)
    if held is not None:
        held.append(_Folder(path, created, aside, lock,
                            kept=set() if replace else {q.name for q in old}))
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
