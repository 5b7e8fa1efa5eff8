"""All-or-nothing publication of a set of files (docs/robustness.md).

Both kinds of set share one shape, :class:`_StagedSet`: take the :class:`~.lock.OutputLock`,
stage every file in a directory of their own, then on a clean exit check the set, write a
journal (:mod:`.journal`) and move the set into place with SIGINT/SIGTERM held back. On an
exception in the ``with`` block nothing is published; the staging is always removed and the
lock released. They differ only in where the staging lives and how it is moved in:

* :class:`ChartDirectoryUpdate` replaces a chart folder (``charts/<name>/``, the tool's own) as a
  whole: the new folder holds exactly this run's files, the old folder's product files go with
  it, and a foreign entry in it (:mod:`.ownership`) makes the update refuse before anything
  moves;
* :class:`StagedOutput` publishes named files into a directory that is not the tool's own
  (``simulate --out .``): only the names staged (or removed with :meth:`StagedOutput.remove`)
  are touched, each backed up for the rollback.

Below this module: :mod:`.atomic` (single files), :mod:`.ownership` (what the product owns),
:mod:`.lock`, :mod:`.journal`. Their public names are re-exported here.
"""

from __future__ import annotations

import os
import shutil
import stat
import tempfile
from pathlib import Path
from typing import Any, Callable

from .atomic import (_NEW_FILE_MODE, OutputError, _atomic_write, _current_umask,  # noqa: F401
                     _DeferredSignals, _fsync_dir, _reason, _unlink_quietly, atomic_save_figure,
                     atomic_write_bytes, atomic_write_csv, atomic_write_json, atomic_write_text,
                     ensure_writable_dir, file_kind, file_sha256, read_regular_file, to_json_text)
from .journal import recover_leftovers, roll_back_file_set, swap_journal
from .lock import OutputLock, holds_lock
from .ownership import (CREATED_BY, JOURNAL, LOCK_NAME, NEW_PREFIX, OLD_PREFIX,  # noqa: F401
                        STAGING_MARKER, STAGING_PREFIX, SWAP_PREFIX, check_chart_folder,
                        clear_chart_folder, is_plain_name, remove_tree, warn)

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
    "read_regular_file",
    "StagedOutput",
    "ChartDirectoryUpdate",
    "OutputLock",
    "holds_lock",
    "recover_leftovers",
    "check_chart_folder",
]


def _check_name(name: str) -> None:
    """Reject staged names that are not plain file names."""
    if not isinstance(name, str) or not is_plain_name(name):
        raise ValueError(f"staged name must be a plain file name, got {name!r}")


def _lstat(path: Path):
    try:
        return os.lstat(path)
    except FileNotFoundError:
        return None


class _StagedSet:
    """The shape shared by both kinds of staged set: lock, staging, writers, commit, discard.

    A subclass says where the set goes and how: :meth:`_check` (before the lock),
    :meth:`_make_staging`, :meth:`_files_dir`, :meth:`_publish` (the journalled moves)."""

    def __init__(self, out_dir: str | os.PathLike[str], lock_dir: str | os.PathLike[str]) -> None:
        self.out_dir = Path(out_dir).expanduser()
        self._lock_dir = Path(lock_dir).expanduser()
        self._staging: Path | None = None
        self._lock: OutputLock | None = None
        self._names: list[str] = []  # in first-write order
        self.committed: list[Path] = []  # final paths, filled on commit

    # -- what a kind of set decides ----------------------------------------

    def _check(self) -> None:  # pragma: no cover - overridden
        raise NotImplementedError

    def _make_staging(self) -> Path:  # pragma: no cover - overridden
        raise NotImplementedError

    def _files_dir(self) -> Path:  # pragma: no cover - overridden
        raise NotImplementedError

    def _publish(self) -> None:  # pragma: no cover - overridden
        raise NotImplementedError

    # -- context protocol ---------------------------------------------------

    def __enter__(self):
        if self._staging is not None:
            raise RuntimeError(f"{type(self).__name__} is not reentrant")
        self._check()
        self._lock = OutputLock(self._lock_dir).__enter__()
        try:
            self._staging = self._make_staging()
        except OSError as exc:
            self._discard()
            raise OutputError(f"cannot create a staging directory in '{self._lock_dir}': "
                              f"{_reason(exc)}") from None
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        try:
            if exc_type is None:
                missing = [n for n in self._names if not (self._files_dir() / n).is_file()]
                if missing:
                    raise OutputError(f"staged file '{missing[0]}' was never written; nothing was "
                                      f"published")
                self._publish()
                self.committed = [self.out_dir / n for n in self._names]
        finally:
            self._discard()
        return False  # never swallow exceptions

    def _discard(self) -> None:
        """Remove the staging and everything left in it (never crossing a link or a mount);
        release the lock."""
        if self._staging is not None:
            try:
                remove_tree(self._staging, os.lstat(self._lock_dir).st_dev)
            except OSError:
                pass
            self._staging = None
        if self._lock is not None:
            self._lock.__exit__(None, None, None)
            self._lock = None

    # -- writers: every file goes to self.path(name) ------------------------

    def path(self, name: str) -> Path:
        """Staged path for ``name``; the file there is published on commit."""
        if self._staging is None:
            raise RuntimeError(f"{type(self).__name__} used outside its 'with' block")
        _check_name(name)
        if name not in self._names:
            self._names.append(name)
        return self._files_dir() / name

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
        """Stage a DataFrame, or a mapping of columns, as CSV ``name`` (no index)."""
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

    @property
    def staging_dir(self) -> Path:
        """Where the staged files lie now (e.g. to build a report of the staged set)."""
        if self._staging is None:
            raise RuntimeError(f"{type(self).__name__} used outside its 'with' block")
        return self._files_dir()


class StagedOutput(_StagedSet):
    """Publish a set of files into an existing directory ``out_dir`` that is not the tool's own.

    Only the staged names (and those given to :meth:`remove`) are touched. Files are written
    into ``out_dir/.staging-XXXX/files``; on a clean exit the files they replace are
    hard-linked into ``backup/``, a journal names each with the inode of the staged file and of
    its backup, and the files are moved into place with ``os.replace``. A failure part-way
    restores the backups, so ``out_dir`` holds the old set or the new one. A run killed
    (SIGKILL) mid-commit leaves its journal: the next run that locks ``out_dir`` rolls it back
    (:func:`~.journal.recover_leftovers`). Holds the lock of ``out_dir`` while open.
    """

    def __init__(self, out_dir: str | os.PathLike[str]) -> None:
        super().__init__(out_dir, out_dir)
        self._removals: list[str] = []

    def _check(self) -> None:
        ensure_writable_dir(self.out_dir)

    def _make_staging(self) -> Path:
        staging = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=self.out_dir))
        (staging / STAGING_MARKER).write_text("crane-chart staging directory\n")
        (staging / "files").mkdir()
        (staging / "backup").mkdir()
        return staging

    def _files_dir(self) -> Path:
        return self._staging / "files"

    def remove(self, name: str) -> None:
        """Remove ``out_dir/name`` with the commit (e.g. an earlier run's file this run does not
        make); a directory of that name is left alone."""
        _check_name(name)
        if name not in self._removals:
            self._removals.append(name)

    def _back_up(self, name: str) -> int | None:
        """Keep what is at ``name`` in backup/ (hard link or copy; a link as a link); its inode."""
        target, backup = self.out_dir / name, self._staging / "backup" / name
        st = _lstat(target)
        if st is None:
            return None
        if stat.S_ISLNK(st.st_mode):
            os.symlink(os.readlink(target), backup)
        elif stat.S_ISREG(st.st_mode):
            try:
                os.link(target, backup, follow_symlinks=False)
            except OSError:
                shutil.copy2(target, backup, follow_symlinks=False)
        else:
            raise OutputError(f"--out: {str(target)!r}: is {file_kind(st.st_mode)}, in the way of "
                              f"the file crane-chart writes there: move it or choose another "
                              f"--out; nothing was published")
        return os.lstat(backup).st_ino

    def _publish(self) -> None:
        files = self._files_dir()
        removals = [n for n in self._removals if n not in self._names]
        if not any(_lstat(self.out_dir / n) for n in removals) and not self._names:
            return
        try:
            entries = [dict(name=n, new_ino=os.lstat(files / n).st_ino, backup_ino=self._back_up(n))
                       for n in self._names]
            entries += [dict(name=n, new_ino=None, backup_ino=self._back_up(n)) for n in removals
                        if _lstat(self.out_dir / n) is not None]
            atomic_write_json(self._staging / JOURNAL,
                              dict(created_by=CREATED_BY, kind="file-set", entries=entries))
        except OSError as exc:
            raise OutputError(f"cannot publish into '{self.out_dir}': {_reason(exc)}; nothing was "
                              f"published", exit_code=1) from None
        with _DeferredSignals():
            try:
                for e in entries:
                    if e["new_ino"] is not None:
                        os.replace(files / e["name"], self.out_dir / e["name"])
                    else:
                        os.unlink(self.out_dir / e["name"])
            except BaseException as exc:
                for line in roll_back_file_set(self.out_dir, self._staging):
                    warn(line)
                if isinstance(exc, OSError):
                    raise OutputError(f"cannot publish into '{self.out_dir}': {_reason(exc)}; the "
                                      f"previous files were restored", exit_code=1) from None
                raise
            _unlink_quietly(self._staging / JOURNAL)
        _fsync_dir(self.out_dir)


class ChartDirectoryUpdate(_StagedSet):
    """Replace the chart folder ``target`` (the tool's own, e.g. ``charts/coles930``) by a
    complete new one holding exactly this run's files.

    1. ``target`` must be a real directory (or absent) holding nothing foreign
       (:func:`~.ownership.check_chart_folder`: checked before the lock and again before the
       moves); under the :class:`OutputLock` of the parent the new set is written into the
       sibling ``.crane-chart-new-<name>-XXXX/``;
    2. a journal ``.crane-chart-swap-<name>.json`` names the new and the old folder and the
       SHA-256 of every new file;
    3. with SIGINT/SIGTERM held back: rename ``target`` -> ``.crane-chart-old-<name>-XXXX``,
       rename the new folder -> ``target``; remove the journal, then the old folder's product
       files and the folder (never a foreign entry, never across a mount).

    At every instant ``target`` is the complete old set, the complete new one, or (between the
    two renames) absent with the journal present. A failure in step 3 renames the old folder
    back; a dead run's swap is finished by the next run that takes the lock
    (:func:`~.journal.finish_swap`).
    """

    def __init__(self, target: str | os.PathLike[str]) -> None:
        target = Path(target).expanduser()
        super().__init__(target, target.parent)
        self.target = target
        self.parent = target.parent

    def _check(self) -> None:
        _check_name(self.target.name)
        check_chart_folder(self.target, "--out")

    def _make_staging(self) -> Path:
        return Path(tempfile.mkdtemp(prefix=f"{NEW_PREFIX}{self.target.name}-", dir=self.parent))

    def _files_dir(self) -> Path:
        return self._staging

    def _publish(self) -> None:
        new, name = self._staging, self.target.name
        old = self.parent / f"{OLD_PREFIX}{name}-{new.name[len(NEW_PREFIX) + len(name) + 1:]}"
        journal = self.parent / f"{SWAP_PREFIX}{name}.json"
        check_chart_folder(self.target, "--out")  # what appeared while the run computed
        try:
            for entry in os.scandir(new):  # exactly the staged files, nothing else
                if entry.name not in self._names:
                    remove_tree(new / entry.name, os.lstat(new).st_dev)
            if self.target.is_dir():
                os.chmod(new, self.target.stat().st_mode & 0o7777)
            else:  # mkdtemp made it 0o700; a new directory gets what mkdir would give
                os.chmod(new, 0o777 & ~_current_umask())
            files = {n: file_sha256(new / n) for n in self._names}
            _fsync_dir(new)
            atomic_write_json(journal, swap_journal(name, new.name, old.name, files))
        except OSError as exc:
            _unlink_quietly(journal)
            raise OutputError(f"cannot publish '{self.target}': {_reason(exc)}; nothing was "
                              f"published", exit_code=1) from None
        with _DeferredSignals():
            moved_old = False
            try:
                if _lstat(self.target) is not None:
                    os.rename(self.target, old)
                    moved_old = True
                os.rename(new, self.target)
            except BaseException as exc:
                if moved_old and _lstat(self.target) is None:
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
            self._staging = None  # it is the chart folder now
            _unlink_quietly(journal)
            _fsync_dir(self.parent)
            kept = clear_chart_folder(old)
            if kept:
                warn(f"{old}: holds entries crane-chart did not write ({', '.join(kept[:3])}), "
                     f"put there during the update; left alone")
