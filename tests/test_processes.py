"""With real processes: one writer per --out, SIGTERM and SIGKILL with
--jobs 2 leave no worker behind (the installed ``crane-chart`` script)."""
from __future__ import annotations

import hashlib
import json
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
CONFIG = str(REPO / "configs" / "coles930.yaml")
EXE = shutil.which("crane-chart")
# two flexible tasks of a few seconds each
TWO_TASKS = ["--times", "10", "--directions", "up,down", "--radii", "12", "--quiet"]

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux") or EXE is None,
                                reason="needs /proc and the installed crane-chart script")


def children(pid: int) -> list[int]:
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(d.name))
    return out


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def wait_for(cond, timeout_s: float, what: str):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        v = cond()
        if v:
            return v
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def start_sweep(out: Path, *extra, tasks=TWO_TASKS) -> subprocess.Popen:
    return subprocess.Popen([EXE, "sweep", CONFIG, *tasks, *extra, "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def consistent(chart: Path) -> None:
    man = json.loads((chart / "manifest.json").read_text())
    for name, digest in man["files_sha256"].items():
        assert hashlib.sha256((chart / name).read_bytes()).hexdigest() == digest


def test_two_sweeps_into_one_out_one_refuses(tmp_path):
    out = tmp_path / "charts"
    a = start_sweep(out, "--jobs", "1", tasks=["--times", "30,10", "--directions", "up",
                                               "--radii", "9,12,15", "--rigid", "--quiet"])
    try:
        wait_for(lambda: (out / ".crane-chart.lock").exists() or a.poll() is not None, 60,
                 "the first sweep to lock --out")
        b = subprocess.run([EXE, "sweep", CONFIG, *TWO_TASKS, "--rigid", "--jobs", "1", "--out",
                            str(out)], capture_output=True, text=True, timeout=120)
        a_done_before_b = a.poll() is not None
        a_out, a_err = a.communicate(timeout=300)
    finally:
        if a.poll() is None:
            a.kill()
    assert a.returncode == 0, a_err
    if b.returncode == 0:  # serialised: only possible if the first had finished already
        assert a_done_before_b
    else:
        assert b.returncode == 1
        lines = [x for x in b.stderr.splitlines() if x.startswith("error:")]
        assert len(lines) == 1 and "in use by another crane-chart run" in lines[0]
        assert f"pid {a.pid}" in lines[0] and "--out" in lines[0]
    consistent(out / "coles930")
    assert sorted(p.name for p in out.iterdir()) == ["coles930"]


def test_a_held_lock_refuses_a_second_writer_before_any_work(tmp_path):
    """Deterministic variant: another process holds the lock; simulate and sweep refuse."""
    from typer.testing import CliRunner

    from flexcrane_cli.cli import app

    out = tmp_path / "charts"
    out.mkdir()
    holder = subprocess.Popen([sys.executable, "-c", "import sys, time\n"
                               "from flexcrane_cli.io.commit import OutputLock\n"
                               f"with OutputLock({str(out)!r}):\n"
                               "    print('held', flush=True); time.sleep(60)\n"],
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        runner = CliRunner()
        t0 = time.monotonic()
        res = runner.invoke(app, ["sweep", CONFIG, *TWO_TASKS, "--out", str(out)])
        assert res.exit_code == 1 and "in use by another crane-chart run" in res.output
        assert f"pid {holder.pid}" in res.output
        assert time.monotonic() - t0 < 10  # refused at once, nothing simulated
        res = runner.invoke(app, ["simulate", "--time", "10", "--rigid", "--out", str(out)])
        assert res.exit_code == 1 and "in use by another crane-chart run" in res.output
        assert sorted(p.name for p in out.iterdir()) == [".crane-chart.lock"]
    finally:
        holder.kill()
        holder.wait()


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_signal_with_two_jobs_leaves_no_worker(tmp_path, sig):
    out = tmp_path / "charts"
    p = start_sweep(out, "--jobs", "2")
    try:
        workers = wait_for(lambda: len(children(p.pid)) >= 2 and children(p.pid), 90,
                           "two worker processes")
        time.sleep(0.5)  # inside the tasks
        p.send_signal(sig)
        _, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
    if sig == signal.SIGTERM:
        assert p.returncode == 130, err
        assert "interrupted" in err and "Traceback" not in err
    wait_for(lambda: not any(alive(w) for w in workers), 15, "the workers to end")
    if sig == signal.SIGTERM:
        assert not out.exists() or sorted(x.name for x in out.iterdir()) == []
