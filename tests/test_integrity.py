"""Nothing stale, nothing outside, nothing unchecked: the output integrity of chart folders
and reports (issue 17, docs/robustness.md). One test per guarantee.

Each test asserts the exit code, the one ``error:`` line naming the key/option/file, and that
the file tree (every entry, links not followed, with its bytes) is unchanged outside what the
run owns. Rigid booms, one radius, one motion time and ``--no-checks`` keep them fast.
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from flexcrane_cli.cli import app
from tests.cli_errors import assert_one_line, error_lines

runner = CliRunner()
REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "configs" / "coles930.yaml"
FAST = ["--times", "10", "--directions", "up", "--radii", "12", "--rigid", "--jobs", "1", "--quiet"]
ONE_RUN = {"load_chart.csv", "load_chart.png", "rated_chart.csv", "rated_chart.png",
           "range_diagram.png", "manifest.json", "run_log.json"}


def cli(*args):
    return runner.invoke(app, [str(a) for a in args])


def tree(root: Path) -> dict[str, tuple]:
    """Every entry under ``root`` (links not followed): its type, and its bytes (a file) or
    target (a link)."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames + filenames:
            p = Path(dirpath) / name
            st = p.lstat()
            body = (p.read_bytes() if stat.S_ISREG(st.st_mode) else
                    os.readlink(p) if stat.S_ISLNK(st.st_mode) else None)
            out[str(p.relative_to(root))] = (stat.S_IFMT(st.st_mode), body)
    return out


def verify_folder(folder: Path) -> set[str]:
    """The folder holds exactly the files its manifest lists (with their SHA-256), the
    manifest, the run log and (optionally) the report; returns the names."""
    man = json.loads((folder / "manifest.json").read_text())
    for name, digest in man["files_sha256"].items():
        assert hashlib.sha256((folder / name).read_bytes()).hexdigest() == digest, name
    names = {p.name for p in folder.iterdir()}
    assert names - set(man["files_sha256"]) <= {"manifest.json", "run_log.json", "report.html"}
    return names


@pytest.fixture(scope="module")
def earlier(tmp_path_factory) -> Path:
    """An --out directory holding an earlier run with extras and a report."""
    out = tmp_path_factory.mktemp("earlier")
    res = cli("sweep", CONFIG, *FAST, "--lmi", "--report", "--out", out)
    assert res.exit_code == 0, res.output
    assert {"lmi_table.csv", "lmi_table.png", "report.html"} <= set(os.listdir(out / "coles930"))
    return out


@pytest.fixture
def out(earlier, tmp_path) -> Path:
    dst = tmp_path / "charts"
    shutil.copytree(earlier, dst, symlinks=True)
    return dst


@pytest.fixture
def no_work(monkeypatch):
    """Fails the test if a chart curve is computed (a refusal must come before any work)."""
    import flexcrane_cli.run.sweep as sweep_mod

    def refuse(task):
        raise AssertionError("a curve was computed before the refusal")

    monkeypatch.setattr(sweep_mod, "run_curve_safely", refuse)


# ---------------------------------------------------------------------------------------------
# item 2: a chart folder holds the files of exactly one run
# ---------------------------------------------------------------------------------------------
def test_2_resweep_leaves_nothing_of_the_earlier_run(out):
    """A re-sweep without --lmi/--report: the earlier run's LMI table and report are gone, and
    so are the files an older version or another motion definition left (safe_luffing_time.*,
    sector_chart.*, load_chart_to_radius.csv): the folder holds exactly this run's files, each
    with the SHA-256 its manifest records."""
    for name in ("safe_luffing_time.csv", "sector_chart.png", "load_chart_to_radius.csv",
                 "manifest_to_radius.json"):
        (out / "coles930" / name).write_text("old\n")
    res = cli("sweep", CONFIG, *FAST, "--out", out)
    assert res.exit_code == 0, res.output
    assert verify_folder(out / "coles930") == ONE_RUN
    assert sorted(os.listdir(out)) == ["coles930"]  # and nothing parked beside it


@pytest.mark.parametrize("plant", ["file", "dir", "symlink", "fifo"])
def test_2_foreign_entry_refused_before_any_work(out, tmp_path, no_work, plant):
    """An entry crane-chart did not write in a chart folder (the user's file, a folder, a link
    to anywhere, a FIFO): exit 2 naming it, before any work; the tree is unchanged."""
    folder = out / "coles930"
    victim = tmp_path / "victim.txt"
    victim.write_text("the user's\n")
    if plant == "file":
        (folder / "notes.txt").write_text("mine\n")
        name = "notes.txt"
    elif plant == "dir":
        (folder / "data").mkdir()
        (folder / "data" / "raw.csv").write_text("1,2\n")
        name = "data"
    elif plant == "symlink":  # a product's name, but a link: still not the product's
        (folder / "lmi_table.png").unlink()
        (folder / "lmi_table.png").symlink_to(victim)
        name = "lmi_table.png"
    else:
        os.mkfifo(folder / "pipe")
        name = "pipe"
    before = tree(tmp_path)
    res = cli("sweep", CONFIG, *FAST, "--out", out)
    assert_one_line(res, 2, "--out", name, "move it out of the folder")
    assert tree(tmp_path) == before


def test_2_simulate_no_plots_removes_the_earlier_figures(tmp_path):
    """`simulate --no-plots` into a folder holding an earlier run's figures: they go (they would
    sit beside the new history.csv as current); the user's own file stays."""
    from flexcrane_cli.io.figures import HISTORY_FIGURE_NAMES

    dst = tmp_path / "sim"
    dst.mkdir()
    for name in HISTORY_FIGURE_NAMES:
        (dst / name).write_bytes(b"\x89PNG\r\n\x1a\nold")
    (dst / "notes.txt").write_text("mine\n")
    res = cli("simulate", "--time", "10", "--rigid", "--no-plots", "--out", dst)
    assert res.exit_code == 0, res.output
    assert sorted(os.listdir(dst)) == ["history.csv", "notes.txt"]


# ---------------------------------------------------------------------------------------------
# item 3: the report verifies every file against the manifest and the config against its hash
# ---------------------------------------------------------------------------------------------
def _edit_chart_value(folder: Path, value) -> None:
    """Replace the envelope tipping load in load_chart.csv by ``value`` (text kept otherwise)."""
    lines = (folder / "load_chart.csv").read_text().splitlines()
    header = lines[0].split(",")
    col = header.index("tipping_load_kN")
    for i, line in enumerate(lines):
        cells = line.split(",")
        if cells[0] == "envelope":
            cells[col] = value if isinstance(value, str) else value(cells[col])
            lines[i] = ",".join(cells)
    (folder / "load_chart.csv").write_text("\n".join(lines) + "\n")


@pytest.mark.parametrize("edit", ["-5", "inf", "1e300", "plausible", "png"])
def test_3_report_refuses_a_file_changed_after_the_sweep(out, edit):
    """A value edited by hand (−5, inf, 1e300, and a plausible one: the envelope load +12 %)
    or a figure changed: `report` exits 2 naming the file; the folder is unchanged."""
    folder = out / "coles930"
    if edit == "png":
        data = (folder / "load_chart.png").read_bytes()
        (folder / "load_chart.png").write_bytes(data[:-16] + b"\0" * 16)
        name = "load_chart.png"
    else:
        _edit_chart_value(folder, (lambda v: f"{float(v) * 1.12:.6g}") if edit == "plausible" else edit)
        name = "load_chart.csv"
    before = tree(out)
    res = cli("report", folder, "--no-checks")
    assert_one_line(res, 2, "FOLDER", name, "SHA-256", "manifest.json")
    assert tree(out) == before


def test_3_report_refuses_a_file_no_manifest_lists(out):
    """A product-named file the run did not make (an old safe-luffing table put back): refused."""
    (out / "coles930" / "safe_luffing_time.csv").write_text("motion,radius_m\nfull,12\n")
    before = tree(out)
    assert_one_line(cli("report", out / "coles930", "--no-checks"), 2, "safe_luffing_time.csv",
                    "not listed")
    assert tree(out) == before


def test_3_report_refuses_another_crane_and_an_edited_config(out, tmp_path):
    """`--config` naming another crane, or the chart's own config edited after the sweep:
    exit 2 naming the config; nothing written."""
    before = tree(out)
    res = cli("report", out / "coles930", "--config", REPO / "configs" / "demo_rear_pull.yaml")
    assert_one_line(res, 2, "--config", "demo_rear_pull.yaml", "config_sha256")
    edited = tmp_path / "coles930.yaml"
    edited.write_text(CONFIG.read_text().replace("weight_N: 200000.0", "weight_N: 250000.0"))
    assert edited.read_text() != CONFIG.read_text()
    res = cli("report", out / "coles930", "--config", edited)
    assert_one_line(res, 2, "--config", "config_sha256")
    assert tree(out) == before
    res = cli("report", out / "coles930", "--config", CONFIG, "--no-checks")
    assert res.exit_code == 0, res.output


def test_3_sweep_report_embeds_the_bytes_the_chart_was_made_from(tmp_path, monkeypatch):
    """`sweep --report` while the YAML is edited mid-run: the report embeds the bytes that were
    read (and hashed into the manifest), its checks pass; a later `report` refuses the edited
    file (exit 2)."""
    import flexcrane_cli.run.sweep as sweep_mod

    path = tmp_path / "crane.yaml"
    original = CONFIG.read_bytes()
    path.write_bytes(original)
    real = sweep_mod.run_curve_safely

    def editing(task):
        path.write_text(original.decode().replace("weight_N: 200000.0", "weight_N: 250000.0"))
        return real(task)

    monkeypatch.setattr(sweep_mod, "run_curve_safely", editing)
    res = cli("sweep", path, *FAST, "--report", "--out", tmp_path / "o")
    assert res.exit_code == 0, res.output
    folder = tmp_path / "o" / "crane"
    html = (folder / "report.html").read_text()
    assert "weight_N: 200000.0" in html and "weight_N: 250000.0" not in html
    assert "FAILED" not in html and html.count(">passed<") >= 4
    assert verify_folder(folder) == ONE_RUN | {"report.html"}
    assert_one_line(cli("report", folder), 2, "config", "crane.yaml", "config_sha256")


def _hold_lock(directory: Path) -> subprocess.Popen:
    """Another process holding the lock a sweep holds on ``directory`` (until killed)."""
    code = (f"from flexcrane_cli.io.commit import OutputLock\nimport time\n"
            f"with OutputLock({str(directory)!r}):\n    print('locked', flush=True)\n"
            f"    time.sleep(60)\n")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "locked"
    return proc


def test_3_report_takes_the_sweeps_lock(out):
    """While a sweep holds the --out directory, `report` on a chart folder in it refuses at
    once (exit 1, 'in use'); nothing is written."""
    holder = _hold_lock(out)
    try:
        before = tree(out)
        res = cli("report", out / "coles930", "--no-checks")
        assert_one_line(res, 1, "in use by another crane-chart run")
        assert tree(out) == before
    finally:
        holder.kill()
        holder.wait()


def test_3_no_sweep_rewrites_the_folder_while_a_report_is_built(out, monkeypatch):
    """A sweep started while `report` reads the folder is refused (exit 1, in use): the report
    is never published into a folder another run has replaced."""
    import flexcrane_cli.io.report as report_mod

    real = report_mod.build_report
    seen = {}

    def build_with_a_sweep_arriving(folder, *a, **k):
        seen["inode"] = os.lstat(folder).st_ino
        seen["sweep"] = subprocess.run([sys.executable, "-m", "flexcrane_cli.cli", "sweep",
                                        str(CONFIG), *FAST, "--out", str(out)],
                                       capture_output=True, text=True)
        return real(folder, *a, **k)

    monkeypatch.setattr(report_mod, "build_report", build_with_a_sweep_arriving)
    manifest = (out / "coles930" / "manifest.json").read_bytes()
    res = cli("report", out / "coles930", "--no-checks")
    assert res.exit_code == 0, res.output
    assert seen["sweep"].returncode == 1 and "in use" in seen["sweep"].stderr, seen["sweep"].stderr
    assert os.lstat(out / "coles930").st_ino == seen["inode"]
    assert (out / "coles930" / "manifest.json").read_bytes() == manifest


# ---------------------------------------------------------------------------------------------
# item 5: the lock file is never a link
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["symlink", "dangling", "hardlink"])
def test_5_planted_lock_link_is_refused(out, tmp_path, no_work, kind):
    """A `.crane-chart.lock` that is a symbolic link (to a file, or to a name that does not
    exist yet) or a hard link of a file outside: refused (exit 2, naming it), the target is
    neither created, truncated nor written."""
    victim = tmp_path / "victim.txt"
    if kind != "dangling":
        victim.write_text("precious\n")
    lock = out / ".crane-chart.lock"
    if kind == "hardlink":
        os.link(victim, lock)
    else:
        lock.symlink_to(victim)
    before = tree(tmp_path)
    res = cli("sweep", CONFIG, *FAST, "--out", out)
    assert_one_line(res, 2, ".crane-chart.lock", "not crane-chart's lock file")
    assert tree(tmp_path) == before
    assert victim.exists() == (kind != "dangling")


# ---------------------------------------------------------------------------------------------
# item 6: a journal acts only on what the product created
# ---------------------------------------------------------------------------------------------
def _plant_staging(out: Path, journal: dict, marker: bool = True) -> Path:
    staging = out / ".staging-evil"
    (staging / "files").mkdir(parents=True)
    (staging / "backup").mkdir()
    if marker:
        (staging / ".crane-chart-staging").write_text("crane-chart staging directory\n")
    (staging / "journal.json").write_text(json.dumps(journal))
    return staging


@pytest.mark.parametrize("journal", [
    {"names": ["../victim.txt"]},  # the format of the previous version, no marker
    {"created_by": "crane-chart", "kind": "file-set",
     "entries": [{"name": "../victim.txt", "new_ino": None, "backup_ino": None}]},
    {"created_by": "crane-chart", "kind": "file-set",
     "entries": [{"name": "notes.txt", "new_ino": 12345, "backup_ino": None}]},
], ids=["old-format", "outside", "not-our-inode"])
def test_6_planted_staging_journal_deletes_nothing(out, tmp_path, journal):
    """A planted staging journal naming `../victim.txt` (outside --out) or the user's file in
    --out: the next sweep deletes neither, leaves the journal and says so (warning line)."""
    (tmp_path / "victim.txt").write_text("outside\n")
    (out / "notes.txt").write_text("the user's\n")
    _plant_staging(out, journal, marker="names" not in journal)
    outside = {k: v for k, v in tree(tmp_path).items() if not k.startswith("charts/coles930")}
    res = cli("sweep", CONFIG, *FAST, "--out", out)
    assert res.exit_code == 0, res.output
    assert {k: v for k, v in tree(tmp_path).items() if not k.startswith("charts/coles930")} == outside
    assert "warning:" in res.output and ".staging-evil" in res.output and "left alone" in res.output


@pytest.mark.parametrize("how", ["old-format", "incomplete-new", "user-target"])
def test_6_planted_swap_journal_moves_no_user_folder(out, tmp_path, how):
    """A planted swap journal naming the user's folders: the next sweep renames and deletes
    nothing, keeps the journal and says so."""
    for d in ("mydata", "other"):
        (out / d).mkdir()
        (out / d / "keep.txt").write_text(f"{d}\n")
    if how == "old-format":
        journal = {"target": "mydata", "new": "other", "old": "gone"}
    else:
        new = out / ".crane-chart-new-mydata-abc"
        new.mkdir()
        (new / "load_chart.csv").write_text("curve\n")
        files = {"load_chart.csv": hashlib.sha256(b"curve\n").hexdigest()}
        if how == "incomplete-new":
            files["manifest.json"] = "0" * 64
        journal = {"created_by": "crane-chart", "kind": "chart-folder", "target": "mydata",
                   "new": new.name, "old": ".crane-chart-old-mydata-abc", "files": files}
    (out / ".crane-chart-swap-mydata.json").write_text(json.dumps(journal))
    keep = {k: v for k, v in tree(out).items() if k.startswith(("mydata", "other"))}
    res = cli("sweep", CONFIG, *FAST, "--out", out)
    assert res.exit_code == 0, res.output
    assert {k: v for k, v in tree(out).items() if k.startswith(("mydata", "other"))} == keep
    assert "left alone" in res.output and ".crane-chart-swap-mydata.json" in res.output
    assert (out / ".crane-chart-swap-mydata.json").exists()


# ---------------------------------------------------------------------------------------------
# item 7: links, mounts and special files
# ---------------------------------------------------------------------------------------------
def _bind_mount(src: Path, dst: Path) -> bool:
    if os.geteuid() != 0 or not shutil.which("mount"):
        return False
    return subprocess.run(["mount", "--bind", str(src), str(dst)], capture_output=True).returncode == 0


@pytest.mark.parametrize("where", ["inside", "the-folder"])
def test_7_mount_point_in_a_chart_folder_is_never_emptied(out, tmp_path, monkeypatch, no_work,
                                                          where):
    """A mount point inside a chart folder, or the chart folder itself a mount point: the
    sweep refuses (exit 2 naming it) and the mounted files stay. With root: a real bind mount
    of a folder of the same file system (os.path.ismount does not see it); else the mount
    table is stood in for."""
    data = tmp_path / "elsewhere"
    data.mkdir()
    (data / "measurements.csv").write_text("1,2,3\n")
    point = out / "coles930" / "data" if where == "inside" else out / "coles930"
    point.mkdir(exist_ok=True)
    mounted = _bind_mount(data, point)
    try:
        if not mounted:
            import flexcrane_cli.io.ownership as ownership

            monkeypatch.setattr(ownership, "mount_points", lambda: {os.path.realpath(point)})
        assert not os.path.ismount(point)  # the check os.path alone would make
        res = cli("sweep", CONFIG, *FAST, "--out", out)
        assert_one_line(res, 2, "--out", str(point.relative_to(out)), "mount point")
        assert (point / "measurements.csv").read_text() == "1,2,3\n" or not mounted
        assert (data / "measurements.csv").read_text() == "1,2,3\n"
    finally:
        if mounted:
            subprocess.run(["umount", str(point)], check=True)


def test_7_family_folder_that_is_a_link_is_refused(family_out, tmp_path, no_work):
    """A family folder in --out that is a symbolic link (to a folder outside): refused before
    any work, every member's line names it; the folder it points to is unchanged."""
    work = tmp_path / "copy"
    shutil.copytree(family_out[0], work, symlinks=True)
    elsewhere = tmp_path / "elsewhere"
    shutil.move(work / "out" / "cw", elsewhere)
    (work / "out" / "cw").symlink_to(elsewhere)
    before = tree(tmp_path)
    res = cli("sweep", work / "fam.yaml", *FAST, "--out", work / "out")
    assert res.exit_code == 2, res.output
    lines = error_lines(res)
    assert len(lines) == 2 and all("cw'" in ln and "symbolic link" in ln for ln in lines), res.output
    assert tree(tmp_path) == before


def test_7_remove_tree_never_crosses_a_mount(tmp_path, monkeypatch):
    """The only removal the product does (its own staging and parked folders): a mount inside
    is left with its parents, every other entry goes; a link is removed, never followed."""
    import flexcrane_cli.io.ownership as ownership

    root = tmp_path / ".crane-chart-old-x-abc"
    (root / "sub" / "mnt").mkdir(parents=True)
    (root / "sub" / "mnt" / "theirs.txt").write_text("keep\n")
    (root / "a.csv").write_text("x\n")
    outside = tmp_path / "outside.txt"
    outside.write_text("keep\n")
    (root / "link").symlink_to(outside)
    monkeypatch.setattr(ownership, "mount_points", lambda: {os.path.realpath(root / "sub" / "mnt")})
    left = ownership.remove_tree(root, os.lstat(tmp_path).st_dev)
    assert left == [str(root / "sub" / "mnt")]
    assert sorted(tree(root)) == ["sub", "sub/mnt", "sub/mnt/theirs.txt"]
    assert outside.read_text() == "keep\n"


@pytest.mark.parametrize("plant", ["png-symlink", "png-fifo", "not-a-png"])
def test_7_report_reads_only_regular_files(out, tmp_path, plant):
    """`report` on a folder with `load_chart.png` replaced by a link to any file, by a FIFO
    (it must not block), or by a file without the PNG signature (even with a manifest edited to
    match): exit 2 naming it, in seconds."""
    folder = out / "coles930"
    (tmp_path / "secret.txt").write_text("not for the report\n")
    png = folder / "load_chart.png"
    png.unlink()
    if plant == "png-symlink":
        png.symlink_to(tmp_path / "secret.txt")
    elif plant == "png-fifo":
        os.mkfifo(png)
    else:  # the manifest made to agree: only the PNG signature check is left to refuse it
        png.write_bytes(b"GIF89a" + b"\0" * 100)
        man = json.loads((folder / "manifest.json").read_text())
        man["files_sha256"]["load_chart.png"] = hashlib.sha256(png.read_bytes()).hexdigest()
        (folder / "manifest.json").write_text(json.dumps(man))
    before = tree(tmp_path)
    if plant == "png-fifo":  # in a process of its own: a report that blocks fails, never hangs
        t0 = time.monotonic()
        r = subprocess.run([sys.executable, "-m", "flexcrane_cli.cli", "report", str(folder),
                            "--no-checks"], capture_output=True, text=True, timeout=60)
        assert time.monotonic() - t0 < 30
        code, output = r.returncode, r.stdout + r.stderr
    else:
        res = cli("report", folder, "--no-checks")
        code, output = res.exit_code, res.output
    lines = [ln for ln in output.splitlines() if ln.startswith("error:")]
    assert code == 2 and len(lines) == 1 and "load_chart.png" in lines[0], output
    assert "not for the report" not in output and "Traceback" not in output
    assert tree(tmp_path) == before


def test_7_fifo_as_config_does_not_hang_validate(tmp_path):
    """A FIFO given as the config: `validate` answers at once, exit 2, naming the file."""
    fifo = tmp_path / "crane.yaml"
    os.mkfifo(fifo)
    r = subprocess.run([sys.executable, "-m", "flexcrane_cli.cli", "validate", str(fifo)],
                       capture_output=True, text=True, timeout=60)
    lines = [ln for ln in r.stderr.splitlines() if ln.startswith("error:")]
    assert r.returncode == 2 and len(lines) == 1 and "crane.yaml" in lines[0] and "FIFO" in lines[0]


def test_7_documented_size_limit():
    """docs/robustness.md and docs/report.md state the report's file-size limit: the code's."""
    from flexcrane_cli.io.verify import MAX_CHART_FILE_BYTES

    assert MAX_CHART_FILE_BYTES == 64 << 20
    for doc in ("robustness.md", "report.md"):
        assert "64 MiB" in (REPO / "docs" / doc).read_text()


def test_7_read_regular_file_limits(tmp_path):
    """The reader under the report: a size limit checked before reading, no link, no FIFO."""
    from flexcrane_cli.io.atomic import UnsafeFileError, read_regular_file

    (tmp_path / "big").write_bytes(b"x" * 1001)
    with pytest.raises(UnsafeFileError, match="1001 bytes"):
        read_regular_file(tmp_path / "big", 1000)
    assert read_regular_file(tmp_path / "big", 1001) == b"x" * 1001
    (tmp_path / "link").symlink_to(tmp_path / "big")
    with pytest.raises(UnsafeFileError, match="symbolic link"):
        read_regular_file(tmp_path / "link", 10 ** 6)
    os.mkfifo(tmp_path / "fifo")
    with pytest.raises(UnsafeFileError, match="FIFO"):
        read_regular_file(tmp_path / "fifo", 10 ** 6)


# ---------------------------------------------------------------------------------------------
# item 12: families — report, sweep --report, no stale summary
# ---------------------------------------------------------------------------------------------
def _family(tmp_path: Path, weight_b_N: float) -> Path:
    """A two-member family (options a and b: the chassis weight) beside a copy of the base."""
    (tmp_path / "base.yaml").write_bytes(CONFIG.read_bytes())
    fam = tmp_path / "fam.yaml"
    fam.write_text(yaml.safe_dump({"family": "cw", "base": "base.yaml", "options": {"variant": {
        "a": {"chassis.weight_N": 200000.0}, "b": {"chassis.weight_N": weight_b_N}}}}))
    return fam


@pytest.fixture(scope="module")
def family_out(tmp_path_factory):
    """A two-member family, swept."""
    tmp = tmp_path_factory.mktemp("family")
    fam = _family(tmp, 210000.0)
    res = cli("sweep", fam, *FAST, "--out", tmp / "out")
    assert res.exit_code == 0, res.output
    return tmp, fam, tmp / "out" / "cw"


def test_12_family_sweep_report_and_summary(family_out, tmp_path):
    """`sweep FAMILY --report` (over the earlier family run): exit 0, a report in every member
    folder whose every check passed, and the family summary."""
    work = tmp_path / "copy"
    shutil.copytree(family_out[0], work, symlinks=True)
    res = cli("sweep", work / "fam.yaml", *FAST, "--report", "--out", work / "out")
    assert res.exit_code == 0, res.output
    folder = work / "out" / "cw"
    members = sorted(p.name for p in folder.iterdir() if p.is_dir())
    assert members == ["variant-a", "variant-b"]
    for m in members:
        html = (folder / m / "report.html").read_text()
        assert "FAILED" not in html and html.count(">passed<") >= 4, m
        assert verify_folder(folder / m) == ONE_RUN | {"report.html"}
    assert {"family_chart.csv", "family_rated_t.csv", "family_comparison.png"} <= set(os.listdir(folder))


def test_12_report_on_a_family_folder(family_out, tmp_path):
    """`report` on the --out above a family: every member reported, each checked against its
    member of the family file; the base file changed since (the family file's bytes are the
    same): exit 2, naming crane_sha256."""
    tmp, fam, folder = family_out
    work = tmp_path / "copy"
    shutil.copytree(tmp, work, symlinks=True)
    res = cli("report", work / "out", "--no-checks", "--config", work / "fam.yaml")
    assert res.exit_code == 0, res.output
    assert res.output.count("report.html") == 2
    base = work / "base.yaml"
    base.write_text(base.read_text().replace("youngs_modulus_Pa: 2.0e+11", "youngs_modulus_Pa: 2.1e+11"))
    before = tree(work)
    res = cli("report", work / "out" / "cw", "--no-checks", "--config", work / "fam.yaml")
    assert_one_line(res, 2, "--config", "fam.yaml", "crane_sha256")
    assert tree(work) == before


def test_12_stale_family_summary_removed_when_a_member_fails(family_out, tmp_path):
    """A re-run in which one member fails: the earlier family summary goes (it would mix runs);
    the member folders hold one run each."""
    tmp, _, _ = family_out
    work = tmp_path / "copy"
    shutil.copytree(tmp, work, symlinks=True)
    fam = _family(work, 20000.0)  # member b: too light, its unloaded crane tips (preflight)
    res = cli("sweep", fam, *FAST, "--out", work / "out")
    assert res.exit_code == 1
    assert "previous summary was removed" in res.output and "variant-b" in res.output, res.output
    folder = work / "out" / "cw"
    assert not any((folder / n).exists() for n in
                   ("family_chart.csv", "family_rated_t.csv", "family_comparison.png"))
    assert verify_folder(folder / "variant-a") == ONE_RUN


# ---------------------------------------------------------------------------------------------
# item 13: a worker killed (for memory) is one clear line
# ---------------------------------------------------------------------------------------------
def _killed_worker(task):
    """A curve whose worker is killed like the out-of-memory killer does (SIGKILL)."""
    from flexcrane_cli.charts.curves import run_curve_safely

    if task.label == "10 s up" and os.getpid() != _PARENT[0]:
        os.kill(os.getpid(), signal.SIGKILL)
    return run_curve_safely(task)


_PARENT = [os.getpid()]


def test_13_worker_killed_is_one_line_naming_the_curve(out, monkeypatch):
    import flexcrane_cli.run.sweep as sweep_mod

    monkeypatch.setattr(sweep_mod, "run_curve_safely", _killed_worker)
    before = tree(out)
    res = cli("sweep", CONFIG, "--times", "10,30", "--directions", "up", "--radii", "12",
              "--rigid", "--jobs", "2", "--quiet", "--out", out)
    assert_one_line(res, 1, "coles930: 10 s up", "worker process", "SIGKILL", "--jobs 1")
    assert tree(out) == before


# ---------------------------------------------------------------------------------------------
# issue 19: one shape for both staged sets (bookkeeping: a structural check)
# ---------------------------------------------------------------------------------------------
def test_19_staged_sets_share_one_shape():
    from flexcrane_cli.io import commit

    for cls in (commit.StagedOutput, commit.ChartDirectoryUpdate):
        assert issubclass(cls, commit._StagedSet)
        for shared in ("__enter__", "__exit__", "_discard", "path", "write_csv", "save_figure"):
            assert shared not in vars(cls), (cls.__name__, shared)
