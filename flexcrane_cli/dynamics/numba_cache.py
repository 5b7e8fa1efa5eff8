"""Where the compiled engine's numba cache lives (docs/install.md, "The solver cache").

numba's ``cache=True`` writes next to the source file, into ``flexcrane_cli/dynamics/__pycache__``
of the installed package, unless ``NUMBA_CACHE_DIR`` says otherwise. Files that pip does not
track then survive a reinstall: after ``pip install .``, a run and ``pip install -e .`` the
leftover folder is imported as an empty package (issue 18). So the cache goes to the user's
cache directory, chosen here before numba is imported:

1. ``NUMBA_CACHE_DIR`` if the user set it (an explicit setting wins);
2. else ``$XDG_CACHE_HOME/flexcrane/numba-<numba version>`` (``~/.cache`` if unset; macOS
   ``~/Library/Caches``, Windows ``%LOCALAPPDATA%``).

A directory that cannot be created or written means no caching at all (never the package's
own folder): one warning line on stderr, and the solver is compiled in every process.
:func:`njit` is numba's decorator with ``cache=`` switched off in that case.
"""
from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

#: Set in the environment once the unwritable-cache warning was printed, so that worker
#: processes started afterwards do not repeat it.
WARNED_ENV = "FLEXCRANE_SOLVER_CACHE_WARNED"


def user_cache_root() -> Path:
    """The platform's per-user cache directory (XDG base directory spec on Linux)."""
    if sys.platform == "win32":
        base = os.environ.get("LOCALAPPDATA") or os.path.join(os.path.expanduser("~"), "AppData", "Local")
        return Path(base)
    if sys.platform == "darwin":
        return Path(os.path.expanduser("~/Library/Caches"))
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    if os.path.isabs(xdg):  # the spec: a relative value is invalid and ignored
        return Path(xdg)
    return Path(os.path.expanduser("~")) / ".cache"


def _numba_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("numba")
    except PackageNotFoundError:
        return "unknown"


def default_cache_dir() -> Path:
    """``<user cache>/flexcrane/numba-<version>``: one cache per numba version."""
    return user_cache_root() / "flexcrane" / f"numba-{_numba_version()}"


def _writable(path: Path) -> str | None:
    """None if ``path`` exists (or was created) and a file can be written in it, else why not."""
    try:
        path.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
    except OSError as exc:
        return exc.strerror or type(exc).__name__
    return None


def configure() -> tuple[Path | None, bool]:
    """Choose the cache directory and tell numba (before it is imported, through
    ``NUMBA_CACHE_DIR``; reloaded if numba was imported already). Returns (directory, whether
    caching is on)."""
    explicit = os.environ.get("NUMBA_CACHE_DIR", "")
    path = Path(explicit) if explicit else default_cache_dir()
    why = _writable(path)
    if why is not None:
        if not os.environ.get(WARNED_ENV):
            source = "NUMBA_CACHE_DIR" if explicit else "solver cache"
            print(f"warning: {source}: {path}: not writable ({why}); the solver is compiled again "
                  f"in every run (set NUMBA_CACHE_DIR to a writable directory)", file=sys.stderr)
            os.environ[WARNED_ENV] = "1"
        return None, False
    os.environ["NUMBA_CACHE_DIR"] = str(path)
    if "numba" in sys.modules:  # imported before us: let it read the variable again
        from numba.core import config

        config.reload_config()
    return path, True


CACHE_DIR, CACHE_ENABLED = configure()

from numba import njit as _numba_njit  # noqa: E402  (after NUMBA_CACHE_DIR is set)


def njit(*args, cache: bool = False, **options):
    """``numba.njit``; ``cache=True`` caches in :data:`CACHE_DIR`, or nowhere if it is not
    writable (never in the package's folder)."""
    return _numba_njit(*args, cache=cache and CACHE_ENABLED, **options)
