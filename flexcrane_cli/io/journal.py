"""Journals of a commit under way, and the recovery of what a dead run left (docs/robustness.md).

Two journals, both written before the first move of a commit and marked ``created_by:
crane-chart``:

* a **file set** (:class:`~.commit.StagedOutput`): ``DIR/.staging-XXXX/journal.json`` names each
  published file with the inode of the staged file (``os.replace`` keeps it) and of its backup;
* a **chart-folder swap** (:class:`~.commit.ChartDirectoryUpdate`):
  ``PARENT/.crane-chart-swap-<name>.json`` names the chart folder, the complete new folder and
  the old one's parking name, and the SHA-256 of every file of the new set.

A journal is material to check, not an instruction (it may be planted). Recovery acts only on
entries the product created: plain names inside the locked directory; a staged file is rolled
back only if the file at its name is the very inode that was published; a swap is completed
only if the new folder holds exactly the journal's files with the journal's hashes, the names
follow the product's pattern, and the chart folder and the parked old one hold nothing foreign
(:mod:`.ownership`). Anything else is left alone and reported (one ``warning:`` line).
"""
from __future__ import annotations

import hashlib
import json
import os
import re
import stat
from pathlib import Path

from .atomic import UnsafeFileError, _fsync_dir, _unlink_quietly, read_regular_file
from .ownership import (CREATED_BY, JOURNAL, MAX_JOURNAL_BYTES, NEW_PREFIX, OLD_PREFIX,
                        PROBE_PREFIX, STAGING_PREFIX, SWAP_PREFIX, Mounts, clear_chart_folder,
                        classify, is_our_staging, is_plain_name, remove_tree, warn)

_SUFFIX_RE = re.compile(r"[A-Za-z0-9_]{1,64}")
_SHA_RE = re.compile(r"[0-9a-f]{64}")


def _lstat(path: Path):
    try:
        return os.lstat(path)
    except OSError:
        return None


def read_journal(path: Path, kind: str) -> dict | None:
    """A journal crane-chart wrote (a regular file, size-limited, JSON, ``created_by`` and
    ``kind`` as expected), else None."""
    try:
        info = json.loads(read_regular_file(path, MAX_JOURNAL_BYTES))
    except (OSError, ValueError):
        return None
    if not isinstance(info, dict) or info.get("created_by") != CREATED_BY or info.get("kind") != kind:
        return None
    return info


# ---------------------------------------------------------------------------
# file sets
# ---------------------------------------------------------------------------


def file_set_entries(info: dict) -> list[dict] | None:
    """The entries of a file-set journal, or None if one is malformed (names that are not
    plain file names, inodes that are not integers)."""
    entries = info.get("entries")
    if not isinstance(entries, list):
        return None
    for e in entries:
        if not (isinstance(e, dict) and isinstance(e.get("name"), str) and is_plain_name(e["name"])
                and all(e.get(k) is None or (isinstance(e.get(k), int) and not isinstance(e.get(k), bool))
                        for k in ("new_ino", "backup_ino"))):
            return None
    return entries


def roll_back_file_set(out_dir: Path, staging: Path) -> list[str]:
    """Undo a file-set commit from its journal: a name whose staged file is gone was
    published; if the file there is that very inode, the backup is put back (or the new file
    removed when there was none). Idempotent, so a dead run's journal can be replayed.
    Returns what was left alone (one line each)."""
    info = read_journal(staging / JOURNAL, "file-set")
    entries = file_set_entries(info) if info is not None else None
    if entries is None:
        return [f"{staging / JOURNAL}: not a journal crane-chart wrote (or it names entries "
                f"outside the directory); left alone, nothing rolled back"]
    dev = os.lstat(out_dir).st_dev
    left = []
    for e in reversed(entries):
        name = e["name"]
        target, backup = out_dir / name, staging / "backup" / name
        cur, bak = _lstat(target), _lstat(backup)
        bak_ok = (bak is not None and e["backup_ino"] is not None and bak.st_ino == e["backup_ino"]
                  and bak.st_dev == dev and (stat.S_ISREG(bak.st_mode) or stat.S_ISLNK(bak.st_mode)))
        try:
            if e["new_ino"] is not None:  # a staged file
                if _lstat(staging / "files" / name) is not None:
                    continue  # never published
                ours = (cur is not None and stat.S_ISREG(cur.st_mode) and cur.st_ino == e["new_ino"]
                        and cur.st_dev == dev)
                if ours and bak_ok:
                    os.replace(backup, target)
                elif ours and e["backup_ino"] is None:
                    os.unlink(target)
                elif cur is None and bak_ok:
                    os.replace(backup, target)
                elif cur is not None and not ours:
                    left.append(f"{target}: not the file the interrupted run published (journal "
                                f"{staging / JOURNAL}); left alone")
            elif cur is None and bak_ok:  # a removal that happened: put the file back
                os.replace(backup, target)
        except OSError as exc:
            left.append(f"{target}: could not be rolled back ({exc.strerror or exc}; journal "
                        f"{staging / JOURNAL}); left alone")
    return left


# ---------------------------------------------------------------------------
# chart-folder swaps
# ---------------------------------------------------------------------------


def swap_journal(target: str, new: str, old: str, files: dict[str, str]) -> dict:
    return dict(created_by=CREATED_BY, kind="chart-folder", target=target, new=new, old=old,
                files=files)


def _complete_new_folder(path: Path, files: dict[str, str], dev: int, mounts: Mounts) -> str:
    """'absent', 'complete' (exactly the journal's files, regular, with its hashes) or 'other'."""
    st = _lstat(path)
    if st is None:
        return "absent"
    if not stat.S_ISDIR(st.st_mode) or mounts.crosses(path, st, dev):
        return "other"
    try:
        if sorted(e.name for e in os.scandir(path)) != sorted(files):
            return "other"
        for name, digest in files.items():
            data = read_regular_file(path / name, 1 << 30)
            if hashlib.sha256(data).hexdigest() != digest:
                return "other"
    except OSError:
        return "other"
    return "complete"


def _chart_folder_state(path: Path, dev: int, mounts: Mounts) -> str:
    """'absent', 'chart' (a real directory here holding nothing foreign) or 'other'."""
    st = _lstat(path)
    if st is None:
        return "absent"
    if not stat.S_ISDIR(st.st_mode) or mounts.crosses(path, st, dev):
        return "other"
    try:
        return "other" if any(k == "foreign" for _, k, _ in classify(path)) else "chart"
    except OSError:
        return "other"


def _parse_swap(d: Path, journal: Path) -> tuple[str, str, str, dict] | None:
    info = read_journal(journal, "chart-folder")
    if info is None:
        return None
    target = journal.name[len(SWAP_PREFIX):-len(".json")]
    new, old, files = info.get("new"), info.get("old"), info.get("files")
    if info.get("target") != target or not is_plain_name(target) or not isinstance(new, str) \
            or not isinstance(old, str) or not isinstance(files, dict):
        return None
    suffix = new[len(f"{NEW_PREFIX}{target}-"):]
    if new != f"{NEW_PREFIX}{target}-{suffix}" or old != f"{OLD_PREFIX}{target}-{suffix}" \
            or not _SUFFIX_RE.fullmatch(suffix):
        return None
    if not all(isinstance(n, str) and is_plain_name(n) and isinstance(h, str) and _SHA_RE.fullmatch(h)
               for n, h in files.items()):
        return None
    return target, new, old, files


def finish_swap(d: Path, journal: Path) -> tuple[list[str], list[str]]:
    """Complete (or undo) the chart-folder swap of a dead run from its journal: (done, left
    alone). Every state the swap passes through is recognised (module docstring); any other
    leaves every entry and the journal as they are."""
    parsed = _parse_swap(d, journal)
    if parsed is None:
        return [], [f"{journal}: not a journal crane-chart wrote; left alone"]
    target_name, new_name, old_name, files = parsed
    target, new, old = d / target_name, d / new_name, d / old_name
    dev, mounts = os.lstat(d).st_dev, Mounts()
    n = _complete_new_folder(new, files, dev, mounts)
    t = _chart_folder_state(target, dev, mounts)
    o = _chart_folder_state(old, dev, mounts)
    done: list[str] = []
    if n == "complete" and ((t == "chart" and o == "absent") or (t == "absent" and o in ("absent", "chart"))):
        if t == "chart":
            os.rename(target, old)
        os.rename(new, target)
        done.append(f"completed the update of '{target}'")
    elif n == "absent" and t == "chart" and o in ("chart", "absent"):
        pass  # the swap was done; only the old folder may be left
    elif n == "absent" and t == "absent" and o == "chart":
        os.rename(old, target)
        done.append(f"restored '{target}'")
    else:
        return [], [f"{journal}: names '{target_name}' (now {t}), '{new_name}' ({n}), '{old_name}' "
                    f"({o}): not a state an interrupted crane-chart update leaves; left alone"]
    _fsync_dir(d)
    _unlink_quietly(journal)
    left = []
    if _lstat(old) is not None:
        kept = clear_chart_folder(old)
        if kept:
            left.append(f"{old}: holds entries crane-chart did not write ({', '.join(kept[:3])}); "
                        f"left alone")
    return done, left


# ---------------------------------------------------------------------------
# recovery: called with the directory's lock held
# ---------------------------------------------------------------------------


def recover_leftovers(directory: str | os.PathLike[str]) -> list[str]:
    """Complete or remove what dead runs left in ``directory`` (call with its lock held).

    * ``.crane-chart-swap-<name>.json``: a chart swap was under way: finished or undone
      (:func:`finish_swap`), then the old folder's product files are removed;
    * ``.staging-*/`` carrying the staging marker: with a journal, the file set is rolled back
      (:func:`roll_back_file_set`); then the staging directory is removed;
    * ``.crane-chart-new-*``, ``.crane-chart-old-*`` without a journal: their product files
      are removed (never a foreign entry), half-written journals and write probes too.

    Whatever is not recognisably the product's is left alone and reported on stderr. Returns
    what was done and left (one line per item), for tests and ``--debug``.
    """
    d = Path(directory)
    done: list[str] = []
    try:
        entries = sorted(os.scandir(d), key=lambda e: e.name)
        dev = os.lstat(d).st_dev
    except OSError:
        return done
    left: list[str] = []
    mounts = Mounts()
    guarded: list[str] = []  # the folders of a journal left alone stay as they are
    for e in entries:
        if e.name.startswith(SWAP_PREFIX) and e.name.endswith(".json"):
            did, kept = finish_swap(d, d / e.name)
            done += did
            left += kept
            if (d / e.name).exists():
                target = e.name[len(SWAP_PREFIX):-len(".json")]
                guarded += [f"{NEW_PREFIX}{target}-", f"{OLD_PREFIX}{target}-"]
    for e in sorted(os.scandir(d), key=lambda e: e.name):
        path, st = d / e.name, _lstat(d / e.name)
        if st is None:
            continue
        if e.name.startswith(STAGING_PREFIX):
            if not is_our_staging(path, dev, mounts):
                if stat.S_ISDIR(st.st_mode):
                    left.append(f"{path}: named like a crane-chart staging directory, but without "
                                f"its marker or with other contents; left alone")
                continue
            if _lstat(path / JOURNAL) is not None:
                kept = roll_back_file_set(d, path)
                if kept:
                    left += kept
                    continue  # the journal and the backups stay for whoever looks
                done.append(f"rolled back an interrupted update in '{d}'")
            left += remove_tree(path, dev, mounts)
            done.append(f"removed {e.name}")
        elif e.name.startswith(tuple(guarded)):
            continue
        elif e.name.startswith((NEW_PREFIX, OLD_PREFIX)) and stat.S_ISDIR(st.st_mode):
            kept = clear_chart_folder(path)
            if kept:
                left.append(f"{path}: holds entries crane-chart did not write ({', '.join(kept[:3])}); "
                            f"left alone")
            else:
                done.append(f"removed {e.name}")
        elif (e.name.startswith(("." + SWAP_PREFIX, PROBE_PREFIX)) and e.name.endswith(".tmp")
              and stat.S_ISREG(st.st_mode)):  # a half-written journal, a write probe
            _unlink_quietly(path)
            done.append(f"removed {e.name}")
    left = list(dict.fromkeys(left))  # a folder met twice is reported once
    for line in left:
        warn(line)
    return done + [f"left alone: {line}" for line in left]


__all__ = ["recover_leftovers", "roll_back_file_set", "finish_swap", "swap_journal",
           "read_journal", "UnsafeFileError"]
