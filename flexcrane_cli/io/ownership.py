"""What crane-chart owns in a folder, and removing only that (docs/robustness.md).

A chart folder (``--out/<crane>/``) is the tool's own and holds the files of one run only. Its
entries are told apart by name *and* by what they are (``lstat``: a link is never followed):

* **product files**: regular files on the folder's own file system, not a mount point, with a
  name crane-chart writes into a chart folder (:data:`CHART_FILE_RE`, or listed in the
  folder's own manifest);
* **leftovers** of crane-chart's machinery: the lock file, write probes, staging directories
  that carry the staging marker;
* **operating-system metadata** (:data:`OS_METADATA`): caches a file browser recreates;
* everything else is **foreign**: a user's file, any symbolic link, directory, FIFO, device,
  socket, mount point or file of another file system. A run never moves, follows, empties or
  deletes a foreign entry: it refuses, naming it.

Removal (:func:`remove_tree`) never follows a link and never enters another file system, even
one bind-mounted from the same device (``os.path.ismount`` misses those; the mount table in
``/proc/self/mountinfo`` is read too).
"""
from __future__ import annotations

import json
import os
import re
import stat
import sys
from pathlib import Path

from .atomic import UnsafeFileError, file_kind, read_regular_file

#: Names crane-chart writes into a chart folder: the chart, the rated chart and the manifest of
#: each motion definition (``_<motion>``), the run log, the report and the extras.
CHART_FILE_RE = re.compile(
    r"(?:load_chart|rated_chart)(?:_[a-z][a-z0-9_]*)?\.(?:csv|png)"
    r"|manifest(?:_[a-z][a-z0-9_]*)?\.json"
    r"|run_log\.json|report\.html"
    r"|(?:lmi_table|safe_luffing_time|sector_chart|slew_chart|outrigger_loads)\.(?:csv|png)"
    r"|range_diagram(?:_[a-z][a-z0-9_]*)?\.png")
#: File-browser caches, recreated on demand: dropped with the old chart folder.
OS_METADATA = frozenset({".DS_Store", "Thumbs.db", "desktop.ini"})

LOCK_NAME = ".crane-chart.lock"
PROBE_PREFIX = ".write-probe-"
STAGING_PREFIX = ".staging-"
#: Written into every staging directory when it is made: recovery touches no other.
STAGING_MARKER = ".crane-chart-staging"
NEW_PREFIX = ".crane-chart-new-"
OLD_PREFIX = ".crane-chart-old-"
SWAP_PREFIX = ".crane-chart-swap-"
JOURNAL = "journal.json"
#: Who wrote a journal: recovery acts on no journal without it.
CREATED_BY = "crane-chart"
#: Size limits of what is read from a folder that is not trusted.
MAX_JOURNAL_BYTES = 1 << 20
MAX_MANIFEST_BYTES = 1 << 20


def warn(line: str) -> None:
    """One warning line on stderr (an entry left alone, a leftover kept)."""
    try:
        print(f"warning: {line}", file=sys.stderr)
    except (OSError, ValueError):  # stderr closed: the warning is not worth a failure
        pass


def mount_points() -> set[str]:
    """Every mount point of this process (Linux ``/proc/self/mountinfo``), else empty."""
    try:
        with open("/proc/self/mountinfo", encoding="utf-8", errors="replace") as f:
            lines = f.read().splitlines()
    except OSError:
        return set()
    out = set()
    for line in lines:
        fields = line.split(" ")
        if len(fields) > 4:  # octal escapes: \040 space, \011 tab, \012 newline, \134 backslash
            out.add(re.sub(r"\\([0-7]{3})", lambda m: chr(int(m.group(1), 8)), fields[4]))
    return out


class Mounts:
    """The mount table, read once per folder operation; ``crosses(path, dev)``: whether
    ``path`` is a mount point or lies on another device than ``dev``."""

    def __init__(self) -> None:
        self.points = mount_points()

    def crosses(self, path: Path, st: os.stat_result, dev: int) -> bool:
        if st.st_dev != dev:
            return True
        if stat.S_ISLNK(st.st_mode):  # a link itself is never a mount point
            return False
        if stat.S_ISDIR(st.st_mode) and os.path.ismount(path):
            return True
        return bool(self.points) and os.path.realpath(path) in self.points


def is_product_name(name: str) -> bool:
    return CHART_FILE_RE.fullmatch(name) is not None


_WRITE_TEMP_RE = re.compile(r"\.(.+)\.[A-Za-z0-9_]+\.tmp")


def _is_write_temp(name: str) -> bool:
    """The temporary file of an atomic write of a product file (``.<name>.XXXXXXXX.tmp``)."""
    m = _WRITE_TEMP_RE.fullmatch(name)
    return m is not None and is_product_name(m.group(1))


def manifest_names(folder: Path) -> set[str]:
    """Names listed in the ``files_sha256`` of the folder's manifests (regular files only,
    size-limited; an unreadable or malformed manifest lists nothing)."""
    names: set[str] = set()
    try:
        entries = [e.name for e in os.scandir(folder)]
    except OSError:
        return names
    for name in entries:
        if not re.fullmatch(r"manifest(?:_[a-z][a-z0-9_]*)?\.json", name):
            continue
        try:
            listed = json.loads(read_regular_file(folder / name, MAX_MANIFEST_BYTES)).get("files_sha256")
        except (OSError, ValueError, AttributeError):
            continue
        if isinstance(listed, dict):
            names.update(n for n in listed if isinstance(n, str) and is_plain_name(n))
    return names


def is_plain_name(name: str) -> bool:
    """A file name without a directory part (no separator, not '.' or '..', no NUL)."""
    return bool(name) and name not in (".", "..") and "/" not in name and "\0" not in name and (
        os.altsep is None or os.altsep not in name)


def is_our_staging(path: Path, dev: int, mounts: Mounts | None = None) -> bool:
    """A staging directory of :class:`~.commit.StagedOutput`: a real directory on ``dev``, not a
    mount point, carrying :data:`STAGING_MARKER`, holding nothing but files/, backup/, the
    journal (or a half-written one) and the marker."""
    mounts = mounts or Mounts()
    try:
        st = os.lstat(path)
        if not stat.S_ISDIR(st.st_mode) or mounts.crosses(path, st, dev):
            return False
        if not stat.S_ISREG(os.lstat(path / STAGING_MARKER).st_mode):
            return False
        names = [e.name for e in os.scandir(path)]
    except OSError:
        return False
    return path.name.startswith(STAGING_PREFIX) and all(
        n in ("files", "backup", JOURNAL, STAGING_MARKER)
        or (n.startswith(f".{JOURNAL}.") and n.endswith(".tmp")) for n in names)


def classify(folder: Path) -> list[tuple[str, str, str]]:
    """(name, kind, what it is) of every entry of a chart folder; kind is 'product',
    'leftover', 'metadata' or 'foreign' (module docstring)."""
    folder = Path(folder)
    dev = os.lstat(folder).st_dev
    mounts = Mounts()
    listed = manifest_names(folder)
    out = []
    for entry in sorted(os.scandir(folder), key=lambda e: e.name):
        name, path = entry.name, folder / entry.name
        try:
            st = os.lstat(path)
        except FileNotFoundError:
            continue
        what = file_kind(st.st_mode)
        if mounts.crosses(path, st, dev):
            what = f"{what} on another file system (a mount point)"
            kind = "foreign"
        elif stat.S_ISREG(st.st_mode) and (is_product_name(name) or name in listed):
            kind = "product"
        elif stat.S_ISREG(st.st_mode) and (name == LOCK_NAME or (
                name.startswith(PROBE_PREFIX) and name.endswith(".tmp")) or _is_write_temp(name)):
            kind = "leftover"
        elif stat.S_ISDIR(st.st_mode) and is_our_staging(path, dev, mounts):
            kind = "leftover"
        elif stat.S_ISREG(st.st_mode) and name in OS_METADATA:
            kind = "metadata"
        else:
            kind = "foreign"
            if stat.S_ISREG(st.st_mode):
                what = "a file crane-chart did not write"
        out.append((name, kind, what))
    return out


def foreign_entries(folder: Path) -> list[tuple[str, str]]:
    """(name, what it is) of every foreign entry of ``folder`` (empty if it does not exist)."""
    try:
        return [(n, w) for n, k, w in classify(folder) if k == "foreign"]
    except FileNotFoundError:
        return []


def remove_tree(path: Path, dev: int, mounts: Mounts | None = None) -> list[str]:
    """Remove ``path`` (a file or a directory and everything in it) without following a link
    and without entering another file system: a mount point or an entry of another device is
    left in place with the directories above it. Returns the paths left behind."""
    mounts = mounts or Mounts()
    path = Path(path)
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return []
    if mounts.crosses(path, st, dev):
        return [str(path)]
    left: list[str] = []
    if stat.S_ISDIR(st.st_mode):
        try:
            names = [e.name for e in os.scandir(path)]
        except OSError:
            return [str(path)]
        for name in names:
            left += remove_tree(path / name, dev, mounts)
        if not left:
            try:
                os.rmdir(path)
            except OSError:
                left.append(str(path))
        return left
    try:
        os.unlink(path)  # a link is removed itself, never its target
    except FileNotFoundError:
        pass
    except OSError:
        left.append(str(path))
    return left


def clear_chart_folder(folder: Path) -> list[str]:
    """Remove the product files, leftovers and metadata of a chart folder, then the folder if
    nothing foreign is left in it. Returns the foreign entries left (names)."""
    folder = Path(folder)
    try:
        entries = classify(folder)
        dev = os.lstat(folder).st_dev
    except FileNotFoundError:
        return []
    mounts = Mounts()
    kept = []
    for name, kind, _ in entries:
        if kind == "foreign" or remove_tree(folder / name, dev, mounts):
            kept.append(name)
    if not kept:
        try:
            os.rmdir(folder)
        except OSError:
            kept.append(".")
    return kept


def check_chart_folder(target: Path, key: str, within: Path | None = None) -> None:
    """Refuse (:class:`~.atomic.OutputError`, exit 2) a chart folder that a new run could not
    replace as a whole: a link, not a directory, a mount point, or one holding a foreign entry
    (named in the message). With ``within`` (the ``--out`` above it), every folder between
    the two must be a real directory too (a family folder that is a link would lead the
    writes out of ``--out``)."""
    from .atomic import OutputError

    target = Path(target)
    if within is not None:
        step = Path(within)
        for part in target.relative_to(within).parts[:-1]:
            step = step / part
            try:
                st = os.lstat(step)
            except FileNotFoundError:
                break
            mount = stat.S_ISDIR(st.st_mode) and Mounts().crosses(step, st, os.lstat(step.parent).st_dev)
            if mount or not stat.S_ISDIR(st.st_mode):
                what = "a mount point" if mount else file_kind(st.st_mode)
                raise OutputError(f"{key}: {str(step)!r}: is {what}, not a folder of "
                                  f"crane-chart's own (a link or a mount would lead the writes "
                                  f"elsewhere): remove it or choose another {key}")
    try:
        st = os.lstat(target)
    except FileNotFoundError:
        return
    if not stat.S_ISDIR(st.st_mode):
        raise OutputError(f"{key}: {str(target)!r}: is {file_kind(st.st_mode)}, not a chart "
                          f"folder: remove it or choose another {key}")
    try:
        parent_dev = os.lstat(target.parent).st_dev
    except OSError:
        parent_dev = st.st_dev
    if Mounts().crosses(target, st, parent_dev):
        raise OutputError(f"{key}: {str(target)!r}: is a mount point (another file system); "
                          f"crane-chart replaces a chart folder as a whole and never moves or "
                          f"empties a mount: unmount it or choose another {key}")
    foreign = foreign_entries(target)
    if foreign:
        name, what = foreign[0]
        more = f" (and {len(foreign) - 1} more)" if len(foreign) > 1 else ""
        raise OutputError(f"{key}: {str(target / name)!r}{more}: {what}; a chart folder holds "
                          f"only the files crane-chart writes in one run (docs/robustness.md): "
                          f"move it out of the folder; nothing was written")


__all__ = ["CHART_FILE_RE", "OS_METADATA", "LOCK_NAME", "classify", "foreign_entries",
           "remove_tree", "clear_chart_folder", "check_chart_folder", "is_our_staging",
           "is_plain_name", "warn", "Mounts", "UnsafeFileError"]
