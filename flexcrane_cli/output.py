"""Safe, atomic writing of output artifacts (CSV, PNG, JSON, text).

Every writer goes through a temporary file in the target's own directory
followed by ``os.replace``, so a reader never sees a half-written file and an
interrupted run (error, Ctrl-C) leaves the previous artifact untouched.
``StagedOutput`` extends this to a *set* of files that must be published
together.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
import shutil
import sys
import tempfile
from pathlib import Path
from typing import Any, Callable

import numpy as np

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
]


class OutputError(Exception):
    """Output cannot be written; the message is one line, meant for the user."""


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
# staged, all-or-nothing output of several files
# ---------------------------------------------------------------------------


class StagedOutput:
    """Context manager publishing a set of files into ``out_dir`` all together.

    Files are written into a hidden ``.staging-XXXX`` directory inside
    ``out_dir``. On a clean exit they are moved into place with ``os.replace``
    in the order they were first written (write a manifest last so that its
    presence marks a complete set). If publishing fails part-way, files
    already replaced are restored from backups. On an exception or
    KeyboardInterrupt in the ``with`` block the staging directory is removed,
    ``out_dir`` is left unchanged and the exception propagates.

    Names are plain file names (no directories).
    """

    def __init__(self, out_dir: str | os.PathLike[str]) -> None:
        self.out_dir = Path(out_dir).expanduser()
        self._staging: Path | None = None
        self._names: list[str] = []  # in first-write order
        self.committed: list[Path] = []  # final paths, filled on commit

    # -- context protocol ---------------------------------------------------

    def __enter__(self) -> "StagedOutput":
        if self._staging is not None:
            raise RuntimeError("StagedOutput is not reentrant")
        ensure_writable_dir(self.out_dir)
        try:
            self._staging = Path(tempfile.mkdtemp(prefix=".staging-", dir=self.out_dir))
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

    # -- writers ------------------------------------------------------------

    def path(self, name: str) -> Path:
        """Staged path for ``name``; the file there is published on commit."""
        if self._staging is None:
            raise RuntimeError("StagedOutput used outside its 'with' block")
        _check_name(name)
        if name not in self._names:
            self._names.append(name)
        return self._staging / "files" / name

    def write_bytes(self, name: str, data: bytes) -> Path:
        """Stage raw bytes as ``name``."""
        return atomic_write_bytes(self.path(name), data)

    def write_text(self, name: str, text: str) -> Path:
        """Stage UTF-8 text as ``name``."""
        return atomic_write_text(self.path(name), text)

    def write_csv(self, name: str, df: Any, float_format: str = "%.10g") -> Path:
        """Stage a DataFrame as CSV ``name`` (no index)."""
        return atomic_write_csv(self.path(name), df, float_format=float_format)

    def save_figure(self, name: str, fig: Any, dpi: int = 120, close: bool = True) -> Path:
        """Stage a matplotlib figure as PNG ``name`` (closes the figure)."""
        return atomic_save_figure(self.path(name), fig, dpi=dpi, close=close)

    def write_json(self, name: str, obj: Any) -> Path:
        """Stage ``obj`` as JSON ``name``."""
        return atomic_write_json(self.path(name), obj)

    # -- internals ----------------------------------------------------------

    def _commit(self) -> None:
        """Move every staged file into ``out_dir``; roll back on failure."""
        assert self._staging is not None
        files, backup = self._staging / "files", self._staging / "backup"
        missing = [n for n in self._names if not (files / n).is_file()]
        if missing:
            raise OutputError(f"staged file '{missing[0]}' was never written; nothing was published")

        # keep hard links (or copies) of files that will be overwritten
        for name in self._names:
            target = self.out_dir / name
            if target.is_file():
                try:
                    os.link(target, backup / name)
                except OSError:
                    shutil.copy2(target, backup / name)

        done: list[str] = []
        try:
            for name in self._names:
                os.replace(files / name, self.out_dir / name)
                done.append(name)
        except BaseException:
            self._rollback(done)
            raise
        _fsync_dir(self.out_dir)
        self.committed = [self.out_dir / n for n in self._names]

    def _rollback(self, done: list[str]) -> None:
        """Undo already published files: restore backups, drop new ones."""
        assert self._staging is not None
        backup = self._staging / "backup"
        for name in reversed(done):
            target = self.out_dir / name
            try:
                if (backup / name).exists():
                    os.replace(backup / name, target)
                else:
                    os.unlink(target)
            except OSError:
                pass  # best effort; the original error matters more

    def _discard(self) -> None:
        """Remove the staging directory and everything left in it."""
        if self._staging is not None:
            shutil.rmtree(self._staging, ignore_errors=True)
            self._staging = None


def _check_name(name: str) -> None:
    """Reject staged names that are not plain file names."""
    if not name or name in (".", "..") or os.sep in name or (os.altsep and os.altsep in name):
        raise ValueError(f"staged name must be a plain file name, got {name!r}")
