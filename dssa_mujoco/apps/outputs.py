"""Output folders: a new ``runs/<name>_<time>`` or ``--out``, ``--force``,
the folder lock, and the clean-up after an input error.

Nothing here overwrites a user's results without ``force``.  The files in
the folders are written by ``dssa_mujoco.files``.
"""

from __future__ import annotations

import os
import time
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path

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
