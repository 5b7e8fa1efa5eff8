"""Single files written atomically and read safely: the bottom of the output layer.

Every writer goes through a temporary file in the target's own directory followed by
``os.replace``, so a reader never sees a half-written file and an interrupted run (error,
Ctrl-C, SIGTERM) leaves the previous artifact untouched. :func:`read_regular_file` reads what a
run takes from a folder it does not trust (docs/robustness.md): a regular file only (no link,
FIFO, device or directory), never blocking, at most a given size.
"""

from __future__ import annotations

import errno
import hashlib
import io
import json
import math
import os
import signal
import stat
import sys
import tempfile
import threading
from pathlib import Path
from collections.abc import Mapping
from typing import Any, Callable

import numpy as np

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
    """Atomically write a pandas DataFrame, or a mapping of columns (name → 1-D array,
    :func:`~flexcrane_cli.io.csv_table.csv_text`: the same text, no pandas), as CSV (no index,
    '\\n' line ends)."""
    # render in memory first: a failing to_csv never touches the disk
    if isinstance(df, Mapping):
        from .csv_table import csv_text

        text = csv_text(df, float_format)
    else:
        text = df.to_csv(index=False, float_format=float_format, lineterminator="\n")
    return atomic_write_text(path, text)


def _close_figure(fig: Any) -> None:
    """Release a figure: drop it from pyplot's registry (if any) and clear it."""
    pyplot = sys.modules.get("matplotlib.pyplot")
    if pyplot is not None:
        pyplot.close(fig)
    fig.clear()


def figure_png(fig: Any, dpi: int = 120, close: bool = True) -> bytes:
    """The PNG bytes of a matplotlib figure, rendered in memory; the figure is closed
    afterwards (also on failure) unless ``close=False``."""
    try:
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=dpi)
        return buf.getvalue()
    finally:
        if close:
            _close_figure(fig)


def atomic_save_figure(path: str | os.PathLike[str], fig: Any, dpi: int = 120, close: bool = True) -> Path:
    """Render a matplotlib figure to PNG in memory (:func:`figure_png`), then write it
    atomically."""
    return atomic_write_bytes(path, figure_png(fig, dpi=dpi, close=close))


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
# reading what a folder holds, without trusting it
# ---------------------------------------------------------------------------


class UnsafeFileError(OSError):
    """A file that is not a plain regular file of acceptable size; ``why`` says what it is."""

    def __init__(self, path: Path, why: str) -> None:
        super().__init__(why)
        self.path, self.why = Path(path), why


def file_kind(mode: int) -> str:
    """What a file of this ``st_mode`` is, in words ('a symbolic link', 'a FIFO', ...)."""
    for test, words in ((stat.S_ISLNK, "a symbolic link"), (stat.S_ISDIR, "a directory"),
                        (stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISSOCK, "a socket"),
                        (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device")):
        if test(mode):
            return words
    return "a regular file" if stat.S_ISREG(mode) else "a special file"


def read_regular_file(path: str | os.PathLike[str], max_bytes: int) -> bytes:
    """The bytes of ``path`` if it is a regular file (not a link: ``O_NOFOLLOW``) of at most
    ``max_bytes``. Opened non-blocking, so a FIFO or device never hangs the caller; the type
    and size are checked on the open file (``fstat``), the read stops after ``max_bytes + 1``.
    Raises :class:`UnsafeFileError` (what it is instead) or ``OSError``."""
    p = Path(path)
    try:
        fd = os.open(p, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0))
    except OSError as exc:
        if exc.errno == errno.ELOOP or os.path.islink(p):  # ELOOP: the last component is a link
            raise UnsafeFileError(p, "a symbolic link") from None
        raise
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise UnsafeFileError(p, file_kind(st.st_mode))
        if st.st_size > max_bytes:
            raise UnsafeFileError(p, f"{st.st_size} bytes, more than the {max_bytes} allowed")
        chunks, left = [], max_bytes + 1
        while left > 0:
            chunk = os.read(fd, min(left, 1 << 20))
            if not chunk:
                break
            chunks.append(chunk)
            left -= len(chunk)
    finally:
        os.close(fd)
    data = b"".join(chunks)
    if len(data) > max_bytes:  # grew while read
        raise UnsafeFileError(p, f"more than the {max_bytes} bytes allowed")
    return data
