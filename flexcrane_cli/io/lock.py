"""The output lock: one crane-chart writer per directory (docs/robustness.md).

``DIR/.crane-chart.lock`` is locked with ``flock`` (released by the kernel when the process
dies, even by SIGKILL, so a lock is never stale) and holds the owner's pid for the message of a
refused second run. It is opened without following a link (``O_NOFOLLOW``) and must be a
regular file with one name (``st_nlink == 1``): a planted symbolic or hard link never makes
crane-chart create, truncate or write a file outside the directory.
"""
from __future__ import annotations

import os
import stat
from pathlib import Path

from .atomic import OutputError, _reason, _unlink_quietly, ensure_writable_dir, file_kind
from .ownership import LOCK_NAME

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX
    fcntl = None

_HELD_LOCKS: dict[str, list] = {}  # realpath -> [fd, depth]; re-entrant within a process


class OutputLock:
    """Exclusive lock of an output directory against a second crane-chart run.

    A second run refuses at once with an :class:`OutputError` naming the owner. Re-entrant in
    one process. On acquiring it, the leftovers of dead runs in DIR are recovered or removed
    (:func:`~.journal.recover_leftovers`): whoever holds the lock is the only live writer.
    """

    def __init__(self, directory: str | os.PathLike[str]) -> None:
        self.directory = Path(directory).expanduser()
        self._key: str | None = None

    def __enter__(self) -> "OutputLock":
        from .journal import recover_leftovers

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


def _not_a_lock(path: Path, what: str) -> OutputError:
    return OutputError(f"--out: {str(path)!r}: is {what}, not crane-chart's lock file; crane-chart "
                       f"never writes through it: remove it and run again")


def _open_lock_file(path: Path, directory: Path) -> int:
    """Open (or create) the lock file itself, never what a link at its name points to."""
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK
                     | getattr(os, "O_NOCTTY", 0), 0o644)
    except OSError as exc:
        try:
            st = os.lstat(path)
        except OSError:
            st = None
        if st is not None and not stat.S_ISREG(st.st_mode):
            raise _not_a_lock(path, file_kind(st.st_mode)) from None
        raise OutputError(f"output directory '{directory}' cannot be locked: {_reason(exc)}") from None
    st = os.fstat(fd)
    if not stat.S_ISREG(st.st_mode) or st.st_nlink != 1:
        os.close(fd)
        what = file_kind(st.st_mode) if not stat.S_ISREG(st.st_mode) else \
            f"a file with {st.st_nlink} hard links (another name of it may lie outside the directory)"
        raise _not_a_lock(path, what)
    return fd


def _acquire_lock_file(path: Path, directory: Path) -> int:
    """Open and flock ``path`` (non-blocking); the file must still be the one at ``path``
    after locking (a previous owner unlinks it on release)."""
    for _ in range(50):
        fd = _open_lock_file(path, directory)
        if fcntl is None:  # pragma: no cover - no flock on this platform: best effort
            return fd
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            try:
                owner = "".join(c for c in os.read(fd, 64).decode("ascii", "replace")
                                if c.isdigit())[:12] or "unknown"
            except OSError:
                owner = "unknown"
            os.close(fd)
            raise OutputError(
                f"output directory '{directory}' is in use by another crane-chart run (pid "
                f"{owner}); wait for it to finish or choose another --out", exit_code=1) from None
        try:
            same = os.fstat(fd).st_ino == os.lstat(path).st_ino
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
