"""A chart directory update is all-or-nothing at every step of the commit.

Fault injection: the k-th rename/replace of an update (every k) is interrupted, either

* in-process (KeyboardInterrupt, as Ctrl-C or a failing call would arrive): the run's own
  handlers must leave one complete set, and no leftovers; or
* by death (a forked child calls ``os._exit`` instead of the k-th call, like SIGKILL): the
  directory holds one complete set or is absent with a journal; the next run that takes the
  lock recovers one complete set and removes the leftovers.

A set is consistent when its manifest names the run and holds the SHA-256 of the other files.
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import stat
from pathlib import Path

import pytest

from flexcrane_cli.io.commit import ChartDirectoryUpdate, OutputError, OutputLock, StagedOutput

NAMES = ("load_chart.csv", "load_chart.png", "manifest.json")


class Died(BaseException):
    pass


def publish(kind: str, target: Path, run: str) -> None:
    """One complete set of the run ``run`` (CSV, PNG, manifest with the others' hashes)."""
    ctx = ChartDirectoryUpdate(target) if kind == "chart" else StagedOutput(target)
    with ctx as st:
        st.write_text("load_chart.csv", f"curve,run\nstatic,{run}\n")
        st.write_bytes("load_chart.png", b"\x89PNG\r\n\x1a\n" + run.encode() * 100)
        st.write_json("manifest.json", {"run": run, "files_sha256": st.staged_sha256()})


def notes_dir(target: Path) -> Path:
    """Where the user's own file lies: beside a chart folder (which holds only one run's
    files), inside the directory a file set is published into (only its names are touched)."""
    return target.parent if target.parent.name.startswith("chart-") else target


def run_of(target: Path) -> str:
    """The run whose complete set the directory holds; fails on a mix or a missing file."""
    mine = {"notes.txt"} if notes_dir(target) == target else set()
    assert {p.name for p in target.iterdir()} == set(NAMES) | mine
    man = json.loads((target / "manifest.json").read_text())
    assert set(man["files_sha256"]) == {"load_chart.csv", "load_chart.png"}
    for name, digest in man["files_sha256"].items():
        assert hashlib.sha256((target / name).read_bytes()).hexdigest() == digest, name
    assert (notes_dir(target) / "notes.txt").read_text() == "the user's own file\n"  # kept
    return man["run"]


def hidden_leftovers(*dirs: Path) -> list[str]:
    return sorted(p.name for d in dirs if d.exists() for p in d.iterdir() if p.name.startswith("."))


def fresh(tmp_path: Path, kind: str, k: int) -> Path:
    target = tmp_path / f"{'chart-' if kind == 'chart' else ''}k{k}" / "coles930"
    target.mkdir(parents=True)
    (notes_dir(target) / "notes.txt").write_text("the user's own file\n")
    publish(kind, target, "old")
    assert run_of(target) == "old"
    return target


def patch_moves(monkeypatch, k: int, action):
    """Call ``action`` instead of the (k+1)-th os.rename/os.replace (0-based k)."""
    real = {"rename": os.rename, "replace": os.replace}
    calls = {"n": 0}

    def make(name):
        def move(src, dst, *a, **kw):
            calls["n"] += 1
            if calls["n"] == k + 1:
                action()
            return real[name](src, dst, *a, **kw)
        return move

    monkeypatch.setattr(os, "rename", make("rename"))
    monkeypatch.setattr(os, "replace", make("replace"))
    return calls


def count_moves(tmp_path, monkeypatch, kind) -> int:
    target = fresh(tmp_path / "count", kind, 0)
    calls = patch_moves(monkeypatch, 10**9, lambda: None)
    publish(kind, target, "new")
    monkeypatch.undo()
    return calls["n"]


@pytest.mark.parametrize("kind", ["chart", "file-set"])
def test_interrupt_at_every_step(tmp_path, monkeypatch, kind):
    n = count_moves(tmp_path, monkeypatch, kind)
    assert n >= 5  # 3 staged writes + journal + the moves
    seen = []
    for k in range(n + 1):
        target = fresh(tmp_path, kind, k)

        def interrupt():
            raise KeyboardInterrupt

        patch_moves(monkeypatch, k, interrupt)
        try:
            publish(kind, target, "new")
        except KeyboardInterrupt:
            pass
        monkeypatch.undo()
        seen.append(run_of(target))
        assert hidden_leftovers(target, target.parent) == [], k
    assert seen[-1] == "new" and seen[0] == "old"
    assert seen == sorted(seen, key=lambda r: r == "new")  # old ... old new ... new


@pytest.mark.parametrize("kind", ["chart", "file-set"])
def test_death_at_every_step_then_recovery(tmp_path, monkeypatch, kind):
    n = count_moves(tmp_path, monkeypatch, kind)
    outcomes = []
    for k in range(n + 1):
        target = fresh(tmp_path, kind, k)
        pid = os.fork()
        if pid == 0:  # the dying run: no handler, no cleanup runs after the k-th move
            try:
                patch_moves(monkeypatch, k, lambda: os._exit(3))
                publish(kind, target, "new")
            finally:
                os._exit(0)
        _, status = os.waitpid(pid, 0)
        died = os.waitstatus_to_exitcode(status) == 3
        if kind == "chart":  # never a mix, even before any recovery
            if target.exists():
                run_of(target)
            else:
                assert any(p.name.startswith(".crane-chart-swap-") for p in target.parent.iterdir())
        with OutputLock(target.parent if kind == "chart" else target):
            pass  # the next run: takes the lock, recovers
        outcomes.append((died, run_of(target)))
        assert hidden_leftovers(target, target.parent) == [], k
    assert outcomes[-1] == (False, "new")
    assert any(died for died, _ in outcomes) and ("old" in {r for _, r in outcomes})


def tree(root: Path) -> dict[str, tuple]:
    """Every entry under ``root`` (links not followed): kind, mode and the bytes of files."""
    out = {}
    for p in sorted(root.rglob("*")):
        st = p.lstat()
        out[str(p.relative_to(root))] = (stat.S_IFMT(st.st_mode), st.st_mode & 0o7777,
                                         p.read_bytes() if stat.S_ISREG(st.st_mode) else None)
    return out


def test_swap_keeps_mode_and_refuses_foreign_entries(tmp_path):
    """A chart folder holds only one run's files: an entry crane-chart did not write (a
    user's file, a directory named like a staging directory but without its marker) makes the
    update refuse before anything moves, exit 2 naming it; the lock's recovery leaves it too.
    Once it is moved away the update goes through and keeps the folder's mode."""
    target = tmp_path / "charts" / "coles930"
    publish("chart", target, "one")
    umask = os.umask(0)
    os.umask(umask)
    assert target.stat().st_mode & 0o777 == 0o777 & ~umask  # not mkdtemp's 0o700
    os.chmod(target, 0o750)
    mine = target / ".staging-mine"  # not ours: no staging marker, other contents
    (mine / "files").mkdir(parents=True)
    (mine / "files" / "draft.txt").write_text("keep me")
    before = tree(tmp_path)
    with pytest.raises(OutputError) as err:
        publish("chart", target, "two")
    assert err.value.exit_code == 2 and ".staging-mine" in str(err.value), str(err.value)
    assert tree(tmp_path) == before
    with OutputLock(tmp_path / "charts"):
        pass
    assert tree(tmp_path) == before
    shutil.move(mine, tmp_path / "mine")
    (target / "notes.txt").write_text("the user's own file\n")
    with pytest.raises(OutputError, match="notes.txt"):
        publish("chart", target, "two")
    shutil.move(target / "notes.txt", tmp_path / "notes.txt")
    publish("chart", target, "two")
    assert {p.name for p in target.iterdir()} == set(NAMES)
    assert json.loads((target / "manifest.json").read_text())["run"] == "two"
    assert target.stat().st_mode & 0o777 == 0o750
    assert (tmp_path / "mine" / "files" / "draft.txt").read_text() == "keep me"


@pytest.mark.parametrize("kind", ["chart", "file-set"])
def test_real_ctrl_c_during_the_moves_is_held_back(tmp_path, monkeypatch, kind):
    """A real SIGINT arriving at the first move of the commit is delivered only after the set
    is complete: the update finishes, then KeyboardInterrupt propagates."""
    import signal

    target = fresh(tmp_path, kind, 0)
    n = count_moves(tmp_path, monkeypatch, kind)
    first_commit_move = n - (2 if kind == "chart" else 3)  # the chart: 2 renames; files: 3
    patch_moves(monkeypatch, first_commit_move, lambda: os.kill(os.getpid(), signal.SIGINT))
    with pytest.raises(KeyboardInterrupt):
        publish(kind, target, "new")
    monkeypatch.undo()
    assert run_of(target) == "new"
    assert hidden_leftovers(target, target.parent) == []


def die_at(monkeypatch, kind: str, target: Path, k: int) -> bool:
    """Run an update that dies (os._exit, like SIGKILL) at its k-th move; whether it died."""
    pid = os.fork()
    if pid == 0:
        try:
            patch_moves(monkeypatch, k, lambda: os._exit(3))
            publish(kind, target, "new")
        finally:
            os._exit(0)
    _, status = os.waitpid(pid, 0)
    return os.waitstatus_to_exitcode(status) == 3


def journals(d: Path) -> list[Path]:
    return sorted(p for p in d.rglob("*") if p.name == "journal.json"
                  or (p.name.startswith(".crane-chart-swap-") and p.name.endswith(".json")))


@pytest.mark.parametrize("kind", ["chart", "file-set"])
def test_death_then_tampering_recovery_checks_before_acting(tmp_path, monkeypatch, kind):
    """After a death at every step that leaves a journal, the entries it names are tampered
    with before the next run: a chart's new folder gets a changed file, a published file of a
    file set is replaced by the user's own (another inode). Recovery then leaves what does not
    match the journal alone, says so, and (chart) completes once the file is put back."""
    from flexcrane_cli.io.journal import recover_leftovers

    n = count_moves(tmp_path, monkeypatch, kind)
    tampered = 0
    for k in range(n + 1):
        target = fresh(tmp_path, kind, k)
        died = die_at(monkeypatch, kind, target, k)
        if not died or not journals(target.parent):
            continue
        if kind == "chart":
            new = next(target.parent.glob(".crane-chart-new-coles930-*"), None)
            if new is None:
                continue
            original = (new / "load_chart.csv").read_bytes()
            (new / "load_chart.csv").write_bytes(original.replace(b"new", b"NEW"))
            before = tree(target.parent)
            lines = recover_leftovers(target.parent)
            assert any(line.startswith("left alone:") and "swap" in line for line in lines), lines
            assert tree(target.parent) == before  # nothing renamed, nothing removed
            (new / "load_chart.csv").write_bytes(original)
            with OutputLock(target.parent):
                pass
            assert run_of(target) == "new"
        else:
            published = [p for p in ("load_chart.csv", "load_chart.png", "manifest.json")
                         if not (next(target.glob(".staging-*")) / "files" / p).exists()]
            if not published:
                continue
            name = published[0]
            (target / ".mine").write_text("the user's own version\n")
            os.replace(target / ".mine", target / name)  # another inode at the published name
            lines = recover_leftovers(target)
            assert any(line.startswith("left alone:") and name in line for line in lines), lines
            assert (target / name).read_text() == "the user's own version\n"
        tampered += 1
    assert tampered >= 1


@pytest.mark.parametrize("journal", [
    {"target": "coles930", "new": ".crane-chart-new-coles930-x", "old": "../victim"},
    {"created_by": "crane-chart", "kind": "chart-folder", "target": "coles930",
     "new": "mydata", "old": ".crane-chart-old-coles930-x", "files": {}},
    {"created_by": "crane-chart", "kind": "chart-folder", "target": "coles930",
     "new": ".crane-chart-new-coles930-x", "old": ".crane-chart-old-coles930-y", "files": {}},
], ids=["no-marker", "new-is-a-user-folder", "suffixes-differ"])
def test_planted_swap_journal_is_left_alone(tmp_path, journal):
    """A swap journal crane-chart did not write (no marker, a 'new' folder that is not named
    like one, mismatched parking names): recovery renames and removes nothing, reports it."""
    from flexcrane_cli.io.journal import recover_leftovers

    parent = tmp_path / "charts"
    publish("chart", parent / "coles930", "old")
    (parent / "mydata").mkdir()
    (parent / "mydata" / "keep.txt").write_text("mine\n")
    (parent / ".crane-chart-new-coles930-x").mkdir()
    (parent / ".crane-chart-swap-coles930.json").write_text(json.dumps(journal))
    before = tree(tmp_path)
    lines = recover_leftovers(parent)
    assert any(line.startswith("left alone:") for line in lines), lines
    after = tree(tmp_path)
    before.pop("charts/.crane-chart-new-coles930-x")  # an empty parked folder of ours may go
    after.pop("charts/.crane-chart-new-coles930-x", None)
    assert after == before
