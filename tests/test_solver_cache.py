"""The compiled engine's numba cache lives in the user's cache directory, never inside the
installed package (issue 18: a leftover ``__pycache__`` broke the README's second command),
and the first run compiles once, in the parent, saying so (docs/install.md)."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import flexcrane_cli
from flexcrane_cli.dynamics import numba_cache, warm_up

PACKAGE = Path(flexcrane_cli.__file__).resolve().parent

#: Prints where each compiled function of the engine caches (import only: nothing compiles).
_PROBE = """
import json, sys
from flexcrane_cli.dynamics import compiled, numba_cache, warm_up
from numba.core.dispatcher import Dispatcher
paths = {n: getattr(getattr(compiled, n), "_cache", None) for n in dir(compiled)
         if isinstance(getattr(compiled, n), Dispatcher)}
print(json.dumps(dict(enabled=numba_cache.CACHE_ENABLED, needs=warm_up.needs_compiling(),
                      paths={n: getattr(c, "cache_path", None) for n, c in paths.items()})))
"""


def _probe(tmp_path, **env):
    base = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME",
                                                           numba_cache.WARNED_ENV)}
    r = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True,
                       env=base | env, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1]), r.stderr


def test_cache_in_the_user_cache_dir_with_the_numba_version(tmp_path):
    """Default: $XDG_CACHE_HOME/flexcrane/numba-<version>/, for every compiled function."""
    import numba

    got, err = _probe(tmp_path, XDG_CACHE_HOME=str(tmp_path / "xdg"))
    want = tmp_path / "xdg" / "flexcrane" / f"numba-{numba.__version__}"
    assert got["enabled"] and got["needs"] and not err
    assert len(got["paths"]) >= 10
    for name, path in got["paths"].items():
        assert path is not None and Path(path).parent == want, (name, path)
        assert PACKAGE not in Path(path).parents


def test_an_explicit_numba_cache_dir_wins(tmp_path):
    got, _ = _probe(tmp_path, NUMBA_CACHE_DIR=str(tmp_path / "mine"),
                    XDG_CACHE_HOME=str(tmp_path / "xdg"))
    assert {Path(p).parent for p in got["paths"].values()} == {tmp_path / "mine"}


@pytest.mark.parametrize("var", ["NUMBA_CACHE_DIR", "XDG_CACHE_HOME"])
def test_an_unwritable_cache_dir_means_no_cache_and_one_warning(tmp_path, var):
    """A directory that cannot be created (its parent is a file): no caching at all -- not the
    package's __pycache__, numba's fallback -- and one warning line naming the directory."""
    (tmp_path / "a_file").write_text("")
    got, err = _probe(tmp_path, **{var: str(tmp_path / "a_file" / "cache")})
    assert not got["enabled"] and got["needs"]
    assert all(p is None for p in got["paths"].values()), got["paths"]
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("warning: ") and "a_file" in lines[0], err
    assert "not writable" in lines[0] and "NUMBA_CACHE_DIR" in lines[0]


def test_a_run_writes_nothing_inside_the_package(tmp_path):
    """After a run of the compiled engine the package's files are exactly what they were (no
    numba index or data file anywhere in it) and the cache holds the engine's index."""
    def snapshot():
        return {str(p.relative_to(PACKAGE)): (p.stat().st_size, p.stat().st_mtime_ns)
                for p in PACKAGE.rglob("*") if p.is_file()}

    before = snapshot()
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")  # CPython's own .pyc: pip writes them
    r = subprocess.run(["crane-chart", "simulate", "--rigid", "--time", "2", "--no-plots",
                        "--out", str(tmp_path / "run")], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    assert snapshot() == before
    assert not list(PACKAGE.rglob("*.nbi")) and not list(PACKAGE.rglob("*.nbc"))
    assert list(Path(numba_cache.CACHE_DIR).rglob("compiled.integrate_rows-*.nbi"))


def test_needs_compiling_sees_the_cache_and_memory(model, cfg):
    """In a process that ran the engine: nothing to compile; in a fresh process with the same
    (warm) cache: nothing either; with an empty cache directory: a compilation."""
    warm_up.ensure_compiled([model], cfg)
    assert not warm_up.needs_compiling()
    got, _ = _probe(Path(numba_cache.CACHE_DIR).parent, NUMBA_CACHE_DIR=str(numba_cache.CACHE_DIR))
    assert got["needs"] is False


def test_the_compile_line_only_when_numba_compiles(model, cfg, monkeypatch):
    lines = []
    warm_up.ensure_compiled([model], cfg, lines.append)
    assert lines == []  # already compiled in this process
    monkeypatch.setattr(warm_up, "needs_compiling", lambda: True)
    assert warm_up.ensure_compiled([model], cfg, lines.append) is not None
    assert len(lines) == 2
    assert lines[0].startswith("compiling the solver once (30 s to 3 min, once; cached in ")
    assert lines[1].startswith("compiled the solver in ") and "later runs load it" in lines[1]
    scipy_cfg = cfg.model_copy(update={"solver": cfg.solver.model_copy(update={"engine": "scipy"})})
    assert warm_up.ensure_compiled([model], scipy_cfg, lines.append) is None and len(lines) == 2


def test_the_sweep_compiles_before_its_workers_start(monkeypatch, tmp_path):
    """Two workers: the compile line comes before the first curve starts (the parent compiled;
    the forked workers inherit it instead of compiling the same code at the same time)."""
    from flexcrane_cli.run.sweep import run_sweep

    monkeypatch.setattr(warm_up, "needs_compiling", lambda: True)
    lines = []
    code = run_sweep([None], times=[10.0], directions=["up", "down"], radii=[10.0], rigid=True,
                     jobs=2, out=tmp_path, echo=lines.append, err=lines.append)
    first_start = next(i for i, ln in enumerate(lines) if ln.endswith(": started"))
    compiling = next(i for i, ln in enumerate(lines) if ln.startswith("compiling the solver once"))
    assert code == 0 and compiling < first_start, lines


def test_the_resultants_are_stamped_with_the_engine_source():
    """numba caches a module keyed on its own file: the F_A resultants (compiled_resultants.py)
    call the right-hand side of compiled.py, so they carry the SHA-256 of that source and are
    cached only while it matches. After editing compiled.py, put its new SHA-256
    (compiled_resultants.engine_source_sha256()) into ENGINE_SOURCE_SHA256."""
    from flexcrane_cli.dynamics import compiled_resultants as cr

    assert cr.engine_source_sha256() == cr.ENGINE_SOURCE_SHA256
    assert cr.CACHE_OK


def test_every_compiled_function_caches_in_the_users_directory():
    """Every module that compiles with numba takes ``njit`` from ``dynamics.numba_cache`` (which
    sets the cache directory before numba is imported), never from numba itself: a slew run once
    wrote its cache into the installed package that way."""
    import ast

    direct = []
    for path in PACKAGE.rglob("*.py"):
        if path.name == "numba_cache.py":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module == "numba" and node.level == 0:
                direct += [f"{path.relative_to(PACKAGE)}: from numba import "
                           f"{', '.join(a.name for a in node.names)}"]
            elif isinstance(node, ast.Attribute) and node.attr in ("njit", "jit") \
                    and isinstance(node.value, ast.Name) and node.value.id == "numba":
                direct += [f"{path.relative_to(PACKAGE)}: numba.{node.attr}"]
    assert not direct, direct
