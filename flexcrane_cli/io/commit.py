"""Safe, atomic writing of output artifacts (CSV, PNG, JSON, text).

Every writer goes through a temporary file in the target's own directory
followed by ``os.replace``, so a reader never sees a half-written file and an
interrupted run (error, Ctrl-C, SIGTERM) leaves the previous artifact untouched.

Sets of files (docs/robustness.md):

* ``ChartDirectoryUpdate`` replaces a chart directory (``charts/<name>/``) as a
  whole: the new set is built in a sibling directory and swapped in by renames
  under a journal, so the directory never mixes files of two runs;
* ``StagedOutput`` publishes a set of files into a directory that is not the
  tool's own (``simulate --out``), with backups and a journal for rollback;
* ``OutputLock`` keeps a second run out of an output directory and, on
  acquiring it, recovers or removes the leftovers of dead runs.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
import shutil
import sys
import signal
import tempfile
import threading
from pathlib import Path
from typing import Any, Callable

import numpy as np

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX
    fcntl = None

__all__ = [
    "OutputError",
    "ensure_writable_dir",
    "atomic_write_bytes",
    "atomic_write_text",
    "atomic_write_csv",
    "atomic_save_figure",
    "atomic_write_json",
    "to_json_text",
    "file_sha256",
    "StagedOutput",
    "ChartDirectoryUpdate",
    "OutputLock",
    "holds_lock",
    "recover_leftovers",
]


class OutputError(Exception):
    """Output cannot be written; the message is one line, meant for the user.

    ``exit_code``: 2 when the user's choice is at fault (an unwritable ``--out``), 1 for a
    runtime failure (disk full, another run holding the directory)."""

    def __init__(self, message: str, exit_code: int = 2) -> None:
        super().__init__(message)
        self.exit_code = exit_code


# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------


def _reason(exc: BaseException) -> str:
    """Short human-readable reason of an OS error (e.g. 'Permission denied')."""
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    return str(exc) or type(exc).__name__


def _current_umask() -> int:
    """The process umask (read by setting and restoring it)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


# Mode for new files: what open() would give (0o666 & ~umask), not the
# 0o600 that tempfile uses.
_NEW_FILE_MODE = 0o666 & ~_current_umask()


def _fsync_dir(path: Path) -> None:
    """Flush a directory entry to disk (best effort; no-op where unsupported)."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _unlink_quietly(path: Path) -> None:
    """Remove a file if it exists, ignoring errors."""
    try:
        os.unlink(path)
    except OSError:
        pass


# ---------------------------------------------------------------------------
# directories
# ---------------------------------------------------------------------------


def ensure_writable_dir(path: str | os.PathLike[str]) -> Path:
    """Create directory ``path`` (with parents) and check files can be made in it.

    Returns the directory as a ``Path``. Raises ``OutputError`` if it cannot
    be created, is an existing non-directory, or a probe file cannot be
    created and deleted in it.
    """
    out_dir = Path(path).expanduser()
    if out_dir.exists() and not out_dir.is_dir():
        raise OutputError(f"output directory '{out_dir}' is not writable: it exists and is not a directory")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"output directory '{out_dir}' cannot be created: {_reason(exc)}") from None
    try:
        fd, probe = tempfile.mkstemp(dir=out_dir, prefix=".write-probe-", suffix=".tmp")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise OutputError(f"output directory '{out_dir}' is not writable: {_reason(exc)}") from None
    return out_dir


# ---------------------------------------------------------------------------
# single-file atomic writers
# ---------------------------------------------------------------------------


def _atomic_write(path: str | os.PathLike[str], write: Callable[[Any], None], binary: bool) -> Path:
    """Write via ``write(fileobj)`` into a temp file next to ``path``, then replace.

    On any exception (including KeyboardInterrupt) the temp file is removed,
    the target is left as it was, and the exception propagates.
    """
    target = Path(path)
    mode = "wb" if binary else "w"
    encoding = None if binary else "utf-8"
    newline = None if binary else ""  # write text exactly as given
    tmp = tempfile.NamedTemporaryFile(
        mode=mode,
        encoding=encoding,
        newline=newline,
        dir=target.parent,
        delete=False,
        prefix="." + target.name + ".",
        suffix=".tmp",
    )
    tmp_path = Path(tmp.name)
    try:
        with tmp:
            write(tmp)
            tmp.flush()
            os.fsync(tmp.fileno())
        # keep an existing file's permissions, else what open() would give
        try:
            file_mode = target.stat().st_mode & 0o7777
        except OSError:
            file_mode = _NEW_FILE_MODE
        os.chmod(tmp_path, file_mode)
        os.replace(tmp_path, target)
    except BaseException:
        _unlink_quietly(tmp_path)
        raise
    _fsync_dir(target.parent)
    return target


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Atomically write ``data`` to ``path``; returns the path."""
    return _atomic_write(path, lambda f: f.write(data), binary=True)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Atomically write ``text`` (UTF-8, newlines unchanged) to ``path``."""
    return _atomic_write(path, lambda f: f.write(text), binary=False)


def atomic_write_csv(path: str | os.PathLike[str], df: Any, float_format: str = "%.10g") -> Path:
    """Atomically write a pandas DataFrame as CSV (no index, '\\n' line ends)."""
    # render in memory first: a failing to_csv never touches the disk
    text = df.to_csv(index=False, float_format=float_format, lineterminator="\n")
    return atomic_write_text(path, text)


def _close_figure(fig: Any) -> None:
    """Release a figure: drop it from pyplot's registry (if any) and clear it."""
    pyplot = sys.modules.get("matplotlib.pyplot")
    if pyplot is not None:
        pyplot.close(fig)
    fig.clear()


def atomic_save_figure(path: str | os.PathLike[str], fig: Any, dpi: int = 120, close: bool = True) -> Path:
    """Render a matplotlib figure to PNG in memory, then write it atomically.

    The figure is closed afterwards (also on failure) unless ``close=False``.
    """
    try:
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=dpi)
        return atomic_write_bytes(path, buf.getvalue())
    finally:
        if close:
            _close_figure(fig)


def _json_safe(obj: Any) -> Any:
    """Convert ``obj`` into plain JSON types.

    numpy scalars/arrays -> Python numbers/lists, Path -> str, tuples/sets ->
    lists, non-finite floats (NaN, inf) -> None so the output is strict JSON.
    """
    if isinstance(obj, dict):
        return {_json_key(k): _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, (set, frozenset)):
        return sorted((_json_safe(v) for v in obj), key=repr)
    if isinstance(obj, np.ndarray):
        return _json_safe(obj.tolist())
    if isinstance(obj, np.generic):
        return _json_safe(obj.item())
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if obj is None or isinstance(obj, (str, int, float, bool)):
        return obj
    raise TypeError(f"object of type {type(obj).__name__} is not JSON serializable")


def _json_key(key: Any) -> str | int | float | bool | None:
    """A dict key JSON can encode (numpy scalars and paths converted)."""
    if isinstance(key, np.generic):
        key = key.item()
    if isinstance(key, os.PathLike):
        key = os.fspath(key)
    return key


def to_json_text(obj: Any) -> str:
    """Serialize ``obj`` as indented, key-sorted strict JSON (with final newline)."""
    return json.dumps(_json_safe(obj), indent=2, sort_keys=True, allow_nan=False) + "\n"


def atomic_write_json(path: str | os.PathLike[str], obj: Any) -> Path:
    """Atomically write ``obj`` as JSON (indent=2, sorted keys, numpy/Path aware)."""
    return atomic_write_text(path, to_json_text(obj))


def file_sha256(path: str | os.PathLike[str]) -> str:
    """Hex SHA-256 digest of a file's contents."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


# ---------------------------------------------------------------------------
# signals: a commit is never interrupted half-way
# ---------------------------------------------------------------------------


class _DeferredSignals:
    """Hold SIGINT and SIGTERM during a critical section; deliver them afterwards.

    Only in the main thread (elsewhere signal handlers cannot be set): a no-op there.
    """

    def __init__(self) -> None:
        self._caught: list[int] = []
        self._old: dict[int, Any] = {}

    def __enter__(self) -> "_DeferredSignals":
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                try:
                    self._old[sig] = signal.signal(sig, lambda s, f: self._caught.append(s))
                except (ValueError, OSError):  # pragma: no cover - exotic platforms
                    pass
        return self

    def __exit__(self, *exc) -> bool:
        for sig, handler in self._old.items():
            signal.signal(sig, handler)
        if self._caught and exc[0] is None:
            sig = self._caught[0]
            handler = self._old.get(sig)
            if callable(handler):
                handler(sig, None)
            elif handler != signal.SIG_IGN:
                raise KeyboardInterrupt
        return False


# ---------------------------------------------------------------------------
# the output lock: one writer per directory
# ---------------------------------------------------------------------------

LOCK_NAME = ".crane-chart.lock"
_HELD_LOCKS: dict[str, list] = {}  # realpath -> [fd, depth]; re-entrant within a process


class OutputLock:
    """Exclusive lock of an output directory against a second crane-chart run.

    ``DIR/.crane-chart.lock`` is locked with ``flock`` (released by the kernel when the process
    dies, even by SIGKILL, so a lock is never stale) and holds the owner's pid for the message.
    A second run refuses at once with an :class:`OutputError` naming the owner. Re-entrant in
    one process. On acquiring it, the leftovers of dead runs in DIR are recovered or removed
    (:func:`recover_leftovers`): whoever holds the lock is the only live writer.
    """

    def __init__(self, directory: str | os.PathLike[str]) -> None:
        self.directory = Path(directory).expanduser()
        self._key: str | None = None

    def __enter__(self) -> "OutputLock":
        ensure_writable_dir(self.directory)
        key = os.path.realpath(self.directory)
        held = _HELD_LOCKS.get(key)
        if held is not None:
            held[1] += 1
            self._key = key
            return self
        fd = _acquire_lock_file(self.directory / LOCK_NAME, self.directory)
        _HELD_LOCKS[key] = [fd, 1]
        self._key = key
        try:
            recover_leftovers(self.directory)
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def __exit__(self, *exc) -> bool:
        held = _HELD_LOCKS.get(self._key) if self._key else None
        if held is None:
            return False
        held[1] -= 1
        if held[1] == 0:
            del _HELD_LOCKS[self._key]
            _unlink_quietly(Path(self._key) / LOCK_NAME)  # still locked: nobody else has it
            os.close(held[0])
        self._key = None
        return False


def holds_lock(directory: str | os.PathLike[str]) -> bool:
    """Whether this process holds the :class:`OutputLock` of ``directory``."""
    return os.path.realpath(Path(directory).expanduser()) in _HELD_LOCKS


def _acquire_lock_file(path: Path, directory: Path) -> int:
    """Open and flock ``path`` (non-blocking); the file must still be the one at ``path``
    after locking (a previous owner unlinks it on release)."""
    for _ in range(50):
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise OutputError(f"output directory '{directory}' cannot be locked: {_reason(exc)}") from None
        if fcntl is None:  # pragma: no cover - no flock on this platform: best effort
            return fd
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            try:
                owner = os.read(fd, 64).decode("ascii", "replace").strip() or "unknown"
            except OSError:
                owner = "unknown"
            os.close(fd)
            raise OutputError(
                f"output directory '{directory}' is in use by another crane-chart run (pid "
                f"{owner}); wait for it to finish or choose another --out", exit_code=1) from None
        try:
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except OSError:
            same = False
        if same:
            try:  # the owner's pid, for the message of a refused second run
                os.ftruncate(fd, 0)
                os.write(fd, f"{os.getpid()}\n".encode())
            except OSError:  # a full disk: the lock still holds
                pass
            return fd
        os.close(fd)  # unlinked by its previous owner in between: try the new file
    raise OutputError(f"output directory '{directory}' cannot be locked (lock file keeps changing)",
                      exit_code=1)


# ---------------------------------------------------------------------------
# staged, all-or-nothing output of several files
# ---------------------------------------------------------------------------

_STAGING_PREFIX = ".staging-"
_NEW_PREFIX = ".crane-chart-new-"
_OLD_PREFIX = ".crane-chart-old-"
_SWAP_PREFIX = ".crane-chart-swap-"
_JOURNAL = "journal.json"


class _Writers:
    """The writer methods shared by both staging kinds: every file goes to ``self.path(name)``."""

    def path(self, name: str) -> Path:  # pragma: no cover - implemented by subclasses
        raise NotImplementedError

    def _guard(self, name: str, write: Callable[[Path], Path]) -> Path:
        target = self.path(name)
        try:
            return write(target)
        except OSError as exc:  # disk full, I/O error: a runtime failure, one line
            raise OutputError(f"cannot write '{name}' in '{self.out_dir}': {_reason(exc)}; nothing "
                              f"was published (free space or choose another --out)", exit_code=1) from None

    def write_bytes(self, name: str, data: bytes) -> Path:
        """Stage raw bytes as ``name``."""
        return self._guard(name, lambda p: atomic_write_bytes(p, data))

    def write_text(self, name: str, text: str) -> Path:
        """Stage UTF-8 text as ``name``."""
        return self._guard(name, lambda p: atomic_write_text(p, text))

    def write_csv(self, name: str, df: Any, float_format: str = "%.10g") -> Path:
        """Stage a DataFrame as CSV ``name`` (no index)."""
        return self._guard(name, lambda p: atomic_write_csv(p, df, float_format=float_format))

    def save_figure(self, name: str, fig: Any, dpi: int = 120, close: bool = True) -> Path:
        """Stage a matplotlib figure as PNG ``name`` (closes the figure)."""
        return self._guard(name, lambda p: atomic_save_figure(p, fig, dpi=dpi, close=close))

    def write_json(self, name: str, obj: Any) -> Path:
        """Stage ``obj`` as JSON ``name``."""
        return self._guard(name, lambda p: atomic_write_json(p, obj))

    def staged_sha256(self) -> dict[str, str]:
        """SHA-256 of every file staged so far (e.g. for a manifest written last)."""
        return {n: file_sha256(self.path(n)) for n in list(self._names) if self.path(n).is_file()}


class StagedOutput(_Writers):
    """Context manager publishing a set of files into an existing directory ``out_dir``.

    For directories that are not the tool's own (``simulate --out .``): only the staged names
    are touched. Files are written into ``out_dir/.staging-XXXX/files``; on a clean exit the
    files they replace are hard-linked into ``backup/``, a journal is written, and the files
    are moved into place with ``os.replace`` with SIGINT/SIGTERM held back. A failure part-way
    restores the backups, so ``out_dir`` holds the old set or the new one. A run killed
    (SIGKILL) mid-commit leaves its journal: the next run that locks ``out_dir`` rolls it back
    (:func:`recover_leftovers`). On an exception in the ``with`` block nothing is published.
    Holds the :class:`OutputLock` of ``out_dir`` while open.

    Names are plain file names (no directories).
    """

    def __init__(self, out_dir: str | os.PathLike[str]) -> None:
        self.out_dir = Path(out_dir).expanduser()
        self._staging: Path | None = None
        self._lock: OutputLock | None = None
        self._names: list[str] = []  # in first-write order
        self.committed: list[Path] = []  # final paths, filled on commit

    # -- context protocol ---------------------------------------------------

    def __enter__(self) -> "StagedOutput":
        if self._staging is not None:
            raise RuntimeError("StagedOutput is not reentrant")
        ensure_writable_dir(self.out_dir)
        self._lock = OutputLock(self.out_dir).__enter__()
        try:
            self._staging = Path(tempfile.mkdtemp(prefix=_STAGING_PREFIX, dir=self.out_dir))
            (self._staging / "files").mkdir()
            (self._staging / "backup").mkdir()
        except OSError as exc:
            self._discard()
            raise OutputError(f"cannot create staging directory in '{self.out_dir}': {_reason(exc)}") from None
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        try:
            if exc_type is None:
                self._commit()
        finally:
            self._discard()
        return False  # never swallow exceptions

    def path(self, name: str) -> Path:
        """Staged path for ``name``; the file there is published on commit."""
        if self._staging is None:
            raise RuntimeError("StagedOutput used outside its 'with' block")
        _check_name(name)
        if name not in self._names:
            self._names.append(name)
        return self._staging / "files" / name

    # -- internals ----------------------------------------------------------

    def _commit(self) -> None:
        """Move every staged file into ``out_dir``; roll back on failure."""
        assert self._staging is not None
        files, backup = self._staging / "files", self._staging / "backup"
        missing = [n for n in self._names if not (files / n).is_file()]
        if missing:
            raise OutputError(f"staged file '{missing[0]}' was never written; nothing was published")
        try:
            for name in self._names:  # keep hard links (or copies) of files to be overwritten
                target = self.out_dir / name
                if target.is_file():
                    try:
                        os.link(target, backup / name)
                    except OSError:
                        shutil.copy2(target, backup / name)
            atomic_write_json(self._staging / _JOURNAL, {"names": self._names})
        except OSError as exc:
            raise OutputError(f"cannot publish into '{self.out_dir}': {_reason(exc)}; nothing was "
                              f"published", exit_code=1) from None
        with _DeferredSignals():
            try:
                for name in self._names:
                    os.replace(files / name, self.out_dir / name)
            except BaseException as exc:
                _roll_back_file_set(self.out_dir, self._staging)
                if isinstance(exc, OSError):
                    raise OutputError(f"cannot publish into '{self.out_dir}': {_reason(exc)}; the "
                                      f"previous files were restored", exit_code=1) from None
                raise
            _unlink_quietly(self._staging / _JOURNAL)
        _fsync_dir(self.out_dir)
        self.committed = [self.out_dir / n for n in self._names]

    def _discard(self) -> None:
        """Remove the staging directory and everything left in it; release the lock."""
        if self._staging is not None:
            shutil.rmtree(self._staging, ignore_errors=True)
            self._staging = None
        if self._lock is not None:
            self._lock.__exit__(None, None, None)
            self._lock = None


def _roll_back_file_set(out_dir: Path, staging: Path) -> None:
    """Undo a file-set commit: a name whose staged file is gone was published; restore its
    backup (or remove it if it is new). Idempotent, so a dead run's journal can be replayed."""
    try:
        names = json.loads((staging / _JOURNAL).read_text())["names"]
    except (OSError, ValueError, KeyError, TypeError):
        return
    for name in reversed(names):
        if not isinstance(name, str) or (staging / "files" / name).exists():
            continue
        try:
            if (staging / "backup" / name).exists():
                os.replace(staging / "backup" / name, out_dir / name)
            else:
                os.unlink(out_dir / name)
        except OSError:
            pass  # best effort; the original error matters more


class ChartDirectoryUpdate(_Writers):
    """Replace the whole directory ``target`` (the tool's own, e.g. ``charts/coles930``) by a
    complete new one, so that it never holds files of two runs.

    Design (docs/robustness.md):

    1. under the :class:`OutputLock` of the parent directory, the new set is written into the
       sibling ``.crane-chart-new-<name>-XXXX/`` (entries of the old directory that are not
       staged are hard-linked over, so unrelated files survive);
    2. a journal ``.crane-chart-swap-<name>.json`` names the new and the old directory;
    3. with SIGINT/SIGTERM held back: rename ``target`` -> ``.crane-chart-old-<name>-XXXX``,
       rename the new directory -> ``target``; remove the journal, then the old directory.

    At every instant ``target`` is the complete old set, the complete new one, or (between the
    two renames) absent with the journal present. A failure in step 3 renames the old
    directory back. A dead run's leftovers are completed or removed by the next run that takes
    the lock (:func:`recover_leftovers`: with a journal whose new directory is complete the swap
    is finished; staging without a journal is deleted).
    """

    def __init__(self, target: str | os.PathLike[str]) -> None:
        self.target = Path(target).expanduser()
        self.out_dir = self.target
        self.parent = self.target.parent
        self._new: Path | None = None
        self._lock: OutputLock | None = None
        self._names: list[str] = []
        self.committed: list[Path] = []

    def __enter__(self) -> "ChartDirectoryUpdate":
        if self._new is not None:
            raise RuntimeError("ChartDirectoryUpdate is not reentrant")
        _check_name(self.target.name)
        if self.target.exists() and (self.target.is_symlink() or not self.target.is_dir()):
            raise OutputError(f"output directory '{self.target}' is not writable: it exists and is "
                              f"not a directory")
        self._lock = OutputLock(self.parent).__enter__()
        try:
            self._new = Path(tempfile.mkdtemp(prefix=f"{_NEW_PREFIX}{self.target.name}-", dir=self.parent))
        except OSError as exc:
            self._discard()
            raise OutputError(f"cannot create a staging directory in '{self.parent}': {_reason(exc)}") from None
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        try:
            if exc_type is None:
                self._commit()
        finally:
            self._discard()
        return False

    def path(self, name: str) -> Path:
        """Staged path for ``name`` in the new directory."""
        if self._new is None:
            raise RuntimeError("ChartDirectoryUpdate used outside its 'with' block")
        _check_name(name)
        if name not in self._names:
            self._names.append(name)
        return self._new / name

    def _commit(self) -> None:
        assert self._new is not None
        missing = [n for n in self._names if not (self._new / n).is_file()]
        if missing:
            raise OutputError(f"staged file '{missing[0]}' was never written; nothing was published")
        name = self.target.name
        old = self.parent / f"{_OLD_PREFIX}{name}-{self._new.name[len(_NEW_PREFIX) + len(name) + 1:]}"
        journal = self.parent / f"{_SWAP_PREFIX}{name}.json"
        try:
            if self.target.is_dir():
                _carry_over(self.target, self._new, set(self._names))
                os.chmod(self._new, self.target.stat().st_mode & 0o7777)
            else:  # mkdtemp made it 0o700; a new directory gets what mkdir would give
                os.chmod(self._new, 0o777 & ~_current_umask())
            _fsync_dir(self._new)
            atomic_write_json(journal, {"target": name, "new": self._new.name, "old": old.name})
        except OSError as exc:
            _unlink_quietly(journal)
            raise OutputError(f"cannot publish '{self.target}': {_reason(exc)}; nothing was "
                              f"published", exit_code=1) from None
        with _DeferredSignals():
            moved_old = False
            try:
                if self.target.exists():
                    os.rename(self.target, old)
                    moved_old = True
                os.rename(self._new, self.target)
            except BaseException as exc:
                if moved_old and not self.target.exists():
                    try:
                        os.rename(old, self.target)
                    except OSError:
                        pass  # the journal stays; the next run completes the swap
                    else:
                        _unlink_quietly(journal)
                else:
                    _unlink_quietly(journal)
                if isinstance(exc, OSError):
                    raise OutputError(f"cannot publish '{self.target}': {_reason(exc)}; the "
                                      f"previous files were kept", exit_code=1) from None
                raise
            self._new = None
            _unlink_quietly(journal)
            _fsync_dir(self.parent)
            shutil.rmtree(old, ignore_errors=True)
            self.committed = [self.target / n for n in self._names]

    def _discard(self) -> None:
        if self._new is not None:
            shutil.rmtree(self._new, ignore_errors=True)
            self._new = None
        if self._lock is not None:
            self._lock.__exit__(None, None, None)
            self._lock = None


def _is_our_staging(entry: Path) -> bool:
    """A ``.staging-*`` directory of a StagedOutput (only files/, backup/, journal inside)."""
    if not (entry.name.startswith(_STAGING_PREFIX) and entry.is_dir() and not entry.is_symlink()):
        return False
    try:
        return all(p.name in ("files", "backup", _JOURNAL)
                   or (p.name.startswith(f".{_JOURNAL}.") and p.name.endswith(".tmp"))
                   for p in entry.iterdir())
    except OSError:
        return False


def _carry_over(old: Path, new: Path, staged: set[str]) -> None:
    """Hard-link (or copy) the entries of ``old`` that are not staged into ``new``; leftovers
    of earlier runs (staging, probes, locks) are dropped."""
    for entry in old.iterdir():
        if entry.name in staged or entry.name == LOCK_NAME or _is_our_staging(entry) or (
                entry.name.startswith(".write-probe-") and entry.name.endswith(".tmp")):
            continue
        dest = new / entry.name
        if entry.is_symlink():
            os.symlink(os.readlink(entry), dest)
        elif entry.is_dir():
            shutil.copytree(entry, dest, symlinks=True, copy_function=_link_or_copy)
        else:
            _link_or_copy(entry, dest)


def _link_or_copy(src, dst) -> None:
    try:
        os.link(src, dst)
    except OSError:
        shutil.copy2(src, dst)


def recover_leftovers(directory: str | os.PathLike[str]) -> list[str]:
    """Complete or remove what dead runs left in ``directory`` (call with its lock held).

    * ``.crane-chart-swap-<name>.json``: a chart swap was under way. If its new directory still
      exists it is complete (the journal is written after it), so the swap is finished (old
      ``<name>`` moved aside, new renamed in); then the old directory is removed.
    * ``.staging-*/`` with a journal: a file-set commit was under way: rolled back to the old
      files. Without a journal: never committed, removed.
    * ``.crane-chart-new-*``, ``.crane-chart-old-*`` without a journal, half-written journals
      and write probes: removed.

    Returns what was done (one line per item), for tests and ``--debug``.
    """
    d = Path(directory)
    done: list[str] = []
    try:
        entries = list(d.iterdir())
    except OSError:
        return done
    for journal in sorted(e for e in entries if e.name.startswith(_SWAP_PREFIX) and e.name.endswith(".json")):
        try:
            info = json.loads(journal.read_text())
            target, new, old = d / info["target"], d / info["new"], d / info["old"]
            for p in (target, new, old):
                _check_name(p.name)
        except (OSError, ValueError, KeyError, TypeError):
            _unlink_quietly(journal)
            continue
        if new.is_dir():
            if target.exists() and not old.exists():
                os.rename(target, old)
            if not target.exists():
                os.rename(new, target)
            done.append(f"completed the update of '{target}'")
        elif not target.exists() and old.is_dir():
            os.rename(old, target)
            done.append(f"restored '{target}'")
        _fsync_dir(d)
        _unlink_quietly(journal)
        shutil.rmtree(old, ignore_errors=True)
    for entry in d.iterdir():
        if _is_our_staging(entry):
            if (entry / _JOURNAL).exists():
                _roll_back_file_set(d, entry)
                done.append(f"rolled back an interrupted update in '{d}'")
            shutil.rmtree(entry, ignore_errors=True)
            done.append(f"removed {entry.name}")
        elif entry.name.startswith((_NEW_PREFIX, _OLD_PREFIX)) and entry.is_dir():
            shutil.rmtree(entry, ignore_errors=True)
            done.append(f"removed {entry.name}")
        elif (entry.name.startswith(("." + _SWAP_PREFIX, ".write-probe-"))
              and entry.name.endswith(".tmp") and entry.is_file()):  # a journal half-written
            _unlink_quietly(entry)
            done.append(f"removed {entry.name}")
    return done


def _check_name(name: str) -> None:
    """Reject staged names that are not plain file names."""
    if not name or name in (".", "..") or os.sep in name or (os.altsep and os.altsep in name):
        raise ValueError(f"staged name must be a plain file name, got {name!r}")
