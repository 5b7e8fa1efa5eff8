"""The console script leaves the process without the interpreter's teardown
(``cli.console_main``, docs/speed.md "Leaving the process"): what a command prints still
arrives whole through a pipe, the exit codes are the documented ones, the exit handlers of
the run still run, and only the freeing of the modules' objects is skipped."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
EXE = shutil.which("crane-chart")


def run_main(*args, prelude: str = "", timeout: float = 120) -> subprocess.CompletedProcess:
    """``cli.console_main()`` in a fresh interpreter, its output through pipes (block-buffered
    there: what is not flushed before the process ends is lost)."""
    code = textwrap.dedent(prelude) + textwrap.dedent("""
        import sys
        from flexcrane_cli import cli
        sys.argv[0] = "crane-chart"
        cli.console_main()
    """)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    return subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True,
                          text=True, timeout=timeout, cwd=REPO, env=env)


def test_installed_script_is_console_main():
    assert EXE, "the console script crane-chart is not installed"
    assert "console_main" in Path(EXE).read_text(errors="replace")


def test_large_output_arrives_whole_through_a_pipe():
    from flexcrane_cli.config.json_schema import crane_json_schema

    res = run_main("schema")
    assert res.returncode == 0, res.stderr
    assert len(res.stdout) > 8192  # more than one pipe buffer: flushed before the exit
    assert json.loads(res.stdout) == json.loads(json.dumps(crane_json_schema()))


@pytest.mark.parametrize("args, code, says", [
    (["--version"], 0, None),
    (["validate", "no/such/crane.yaml"], 2, "no/such/crane.yaml"),
    (["simulate", "--time", "-1", "--no-plots"], 2, "--time"),
])
def test_exit_codes_and_messages(args, code, says):
    res = run_main(*args)
    assert res.returncode == code, res.stderr
    if says:
        lines = res.stderr.strip().splitlines()
        assert len(lines) == 1 and says in lines[0] and "Traceback" not in res.stderr


def test_exit_handlers_of_the_run_still_run():
    """A handler registered while the command runs (as multiprocessing, dask, logging do)
    runs before the process ends, and what it prints (buffered: ``print``, not click's
    flushing ``echo``) is flushed too."""
    res = run_main("--version", prelude="""
        import atexit
        from flexcrane_cli import cli
        _app = cli.app
        def app():
            atexit.register(lambda: print("handler of the run ran"))
            _app()
        cli.app = app
    """)
    assert res.returncode == 0, res.stderr
    assert res.stdout.splitlines()[-1] == "handler of the run ran"


def test_the_teardown_is_skipped():
    """An object freed only by the interpreter's teardown is not freed: the teardown (≈ 0.2 s
    with numba's compiled functions loaded) does not run."""
    prelude = """
        import sys
        class Freed:
            def __del__(self):
                sys.stderr.write("freed at teardown\\n")
        sys.modules["__main__"].keep = Freed()
    """
    res = run_main("--version", prelude=prelude)
    assert res.returncode == 0 and "freed at teardown" not in res.stderr
    # the same object under a plain interpreter exit is freed: the probe can see a teardown
    plain = subprocess.run([sys.executable, "-c", textwrap.dedent(prelude)], capture_output=True,
                           text=True, timeout=60)
    assert "freed at teardown" in plain.stderr
