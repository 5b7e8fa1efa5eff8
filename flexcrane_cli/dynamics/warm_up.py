"""Compile (or load from the cache) the compiled engine once, in this process, before any
worker starts (docs/install.md, "The first run").

Without it every worker of a sweep compiles the same solver at the same time on its own
core, with nothing on screen. Here the parent runs one tiny simulation of each model it is
about to use (the flexible crane and its rigid twin: the types numba specialises on are those
of the real runs), after saying so when numba really has to compile; worker processes forked
afterwards inherit the compiled code, and later processes load it from the cache
(:mod:`numba_cache`).
"""
from __future__ import annotations

import math
import time
from typing import Callable

#: Shown before a compilation. Measured 2026-12-17 on the 2-core x86_64 sandbox (shared): 34 s
#: of CPU; 76-77 s wall at a load average of 4-7, 134 s at 11 (docs/install.md); two workers
#: compiling at once took 97 s each before this module (issue 18), 744 s at a load of 12.
COMPILE_ESTIMATE = "30 s to 3 min, once"

#: The compiled functions that Python calls (the others are compiled into them): module, name.
ENTRY_POINTS = (("compiled", "integrate_rows"), ("compiled_resultants", "load_resultants"),
                ("compiled_eigen", "largest_eigenvalues"))


def _dispatchers():
    from importlib import import_module

    return [getattr(import_module(f"{__package__}.{mod}"), name) for mod, name in ENTRY_POINTS]


def _is_cached(disp) -> bool:
    """Whether numba has a cached compilation of this function's current source for this
    machine (a compilation already in memory counts too)."""
    if disp.overloads:
        return True
    cache = getattr(disp, "_cache", None)
    try:
        index = cache._cache_file._load_index()  # {} if absent or of another source/numba
        magic = disp.targetctx.codegen().magic_tuple()
    except Exception:  # no cache (unwritable directory) or another numba layout
        return False
    return any(key[1] == magic for key in index)


def needs_compiling() -> bool:
    """True if the next run of the compiled engine in this process compiles it."""
    return not all(_is_cached(d) for d in _dispatchers())


def _tiny_run(model, cfg) -> None:
    """The boom held at mid-range for 20 ms, F_A by the chart's path, and one buckling ratio
    (every entry point)."""
    from .simulate import settings_from_config, simulate_batch

    lo, hi = model.theta_range_rad
    st = settings_from_config(cfg, motion_time_s=0.02, motion_kind="rest",
                              theta_chart_rad=0.5 * (lo + hi), dwell_s=0.02, ramp_s=0.005,
                              output_step_s=0.01)
    simulate_batch(model, st, [float(cfg.motion.hook_load_kN)], jack_only=True)
    import numpy as np

    from .compiled_eigen import largest_eigenvalues  # the buckling ratio's (rigid models too)

    largest_eigenvalues(np.eye(2)[None])


def ensure_compiled(models, cfg, echo: Callable[[str], None] | None = None,
                    load_cached: bool = True) -> float | None:
    """Run every compiled entry point once on each of ``models`` (crane models built from
    ``cfg``). Says so through ``echo`` when numba compiles; returns the seconds spent
    compiling, or None if nothing was compiled (loaded from the cache, already in memory, the
    scipy engine, numba missing: the runs report that themselves). ``load_cached=False``: when
    everything is in the cache, do nothing (a single run loads what it uses itself; a sweep
    loads it once before its workers start)."""
    if cfg.solver.engine != "compiled" or cfg.solver.method != "Radau":
        return None
    try:
        from . import numba_cache

        compiling = needs_compiling()
    except ImportError:  # numba missing: the first real run says what to do
        return None
    if not compiling and not load_cached:
        return None
    if compiling and echo is not None:
        where = (f"cached in {numba_cache.CACHE_DIR}" if numba_cache.CACHE_ENABLED
                 else "not cached: the cache directory is not writable")
        echo(f"compiling the solver once ({COMPILE_ESTIMATE}; {where}) ...")
    t0 = time.perf_counter()
    for model in models:
        try:
            _tiny_run(model, cfg)
        except Exception:  # an optimisation only: the real runs report their own failures
            pass
    seconds = time.perf_counter() - t0
    if compiling and echo is not None:
        later = ("later runs load it from the cache" if numba_cache.CACHE_ENABLED
                 else "every run compiles it again")
        echo(f"compiled the solver in {math.ceil(seconds)} s; {later}")
    return seconds if compiling else None
