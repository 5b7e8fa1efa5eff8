"""A chart folder read without trusting it (docs/robustness.md, docs/report.md).

:func:`verify_chart_folder` reads every file a report uses once, as a regular file (never a
link, FIFO or device; size-limited), and checks it against the folder's manifest: each file
listed in ``files_sha256`` must be there with that SHA-256, each PNG must carry the PNG
signature, and the folder must hold nothing else but the manifests, the untracked run log, an
earlier report and crane-chart's own leftovers (:mod:`.ownership`). The first mismatch is a
:class:`FolderError` naming the file. What is returned are the verified bytes: the report
never reads a file a second time.
"""
from __future__ import annotations

import hashlib
import io
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

from .atomic import UnsafeFileError, read_regular_file
from .ownership import MAX_MANIFEST_BYTES, classify

#: Largest chart file (CSV, PNG) a report reads.
MAX_CHART_FILE_BYTES = 64 << 20
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_MANIFEST_RE = re.compile(r"manifest(?:_([a-z][a-z0-9_]*))?\.json")
_UNLISTED_OK = ("run_log.json", "report.html")
_CREATED_RE = re.compile(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ")
CAPACITY_CURVES = ("static", "dynamic", "envelope")


class FolderError(Exception):
    """A chart folder (or the description it names) that does not verify: one line,
    ``key: 'value': what is wrong and what to do``."""

    def __init__(self, key: str, value, what: str) -> None:
        super().__init__(f"{key}: {str(value)!r}: {what}")
        self.key, self.value, self.what = key, value, what


@dataclass
class VerifiedFolder:
    """The verified content of a chart folder: file name -> bytes, manifest name -> manifest."""

    folder: Path
    files: dict[str, bytes] = field(default_factory=dict)
    manifests: dict[str, dict] = field(default_factory=dict)
    created_utc: str = "not recorded"

    def charts(self) -> list[tuple[str, object, dict]]:
        """(motion definition, chart DataFrame, manifest) per manifest, the default chart
        (``load_chart.csv``: every definition the config covers, motion None) first."""
        import pandas as pd

        out = []
        for name in sorted(self.manifests, key=lambda n: (n != "manifest.json", n)):
            motion = _MANIFEST_RE.fullmatch(name).group(1)  # None: the default chart
            csv = "load_chart.csv" if motion is None else f"load_chart_{motion}.csv"
            out.append((motion, pd.read_csv(io.BytesIO(self.files[csv]), keep_default_na=False,
                                            na_values=[""]), self.manifests[name]))
        return out

    def table(self, name: str):
        """A verified CSV as a DataFrame, or None if the run did not make it."""
        import pandas as pd

        if name not in self.files:
            return None
        return pd.read_csv(io.BytesIO(self.files[name]), keep_default_na=False, na_values=[""])

    def pngs(self) -> list[tuple[str, bytes]]:
        """Every verified PNG, the load chart first."""
        names = sorted((n for n in self.files if n.endswith(".png")),
                       key=lambda n: (n != "load_chart.png", n))
        return [(n, self.files[n]) for n in names]


def _read(folder: Path, name: str, limit: int, key: str) -> bytes:
    try:
        return read_regular_file(folder / name, limit)
    except UnsafeFileError as exc:
        raise FolderError(key, folder / name, f"is {exc.why}; a report reads only the regular "
                          f"files of a chart folder") from None
    except FileNotFoundError:
        raise FolderError(key, folder / name, "is missing") from None
    except OSError as exc:
        raise FolderError(key, folder / name, f"cannot be read: {exc.strerror or exc}") from None


def _check_capacities(name: str, chart, folder: Path, key: str) -> None:
    """Defence in depth behind the hashes: a capacity is finite and not negative."""
    import pandas as pd

    for col in ("tipping_load_kN", "rated_load_kN"):
        if col not in chart.columns or "curve" not in chart.columns:
            raise FolderError(key, folder / name, f"is not a load chart (no column {col})")
        cap = chart[chart.curve.isin(CAPACITY_CURVES)]
        vals = pd.to_numeric(cap[col], errors="coerce")
        bad = [v for v in vals if not (isinstance(v, float) and math.isfinite(v) and v >= 0)]
        if bad:
            raise FolderError(key, folder / name, f"{col} = {bad[0]}: not a capacity; the chart "
                              f"cannot be reported: re-run crane-chart sweep")


def verify_chart_folder(folder: Path, key: str = "FOLDER") -> VerifiedFolder:
    """Read and verify a chart folder (module docstring); :class:`FolderError` on the first
    problem, naming the file."""
    folder = Path(folder)
    try:
        entries = classify(folder)
    except OSError as exc:
        raise FolderError(key, folder, f"cannot be read: {exc.strerror or exc}") from None
    out = VerifiedFolder(folder)
    product = []
    for name, kind, what in entries:
        if kind == "foreign":
            raise FolderError(key, folder / name, f"{what}; a chart folder holds only the files "
                              f"crane-chart writes in one run (docs/robustness.md): the report "
                              f"refuses to read it: move it out of the folder")
        if kind == "product":
            product.append(name)
    for name in product:
        if _MANIFEST_RE.fullmatch(name):
            try:
                man = json.loads(_read(folder, name, MAX_MANIFEST_BYTES, key))
            except ValueError:
                raise FolderError(key, folder / name, "is not a JSON manifest") from None
            if not isinstance(man, dict) or not isinstance(man.get("files_sha256"), dict):
                raise FolderError(key, folder / name, "is not a chart manifest (no files_sha256)")
            out.manifests[name] = man
    if not out.manifests:
        raise FolderError(key, folder, "holds no manifest.json (run crane-chart sweep first)")
    listed: dict[str, tuple[str, str]] = {}
    for mname, man in out.manifests.items():
        for name, digest in man["files_sha256"].items():
            if name in listed and listed[name][1] != digest:
                raise FolderError(key, folder / name, f"is listed with two different SHA-256 in "
                                  f"{listed[name][0]} and {mname}")
            listed[name] = (mname, digest)
        motion = _MANIFEST_RE.fullmatch(mname).group(1)
        csv = "load_chart.csv" if motion is None else f"load_chart_{motion}.csv"
        if csv not in man["files_sha256"]:
            raise FolderError(key, folder / mname, f"does not list {csv}: not a chart manifest")
    for name, (mname, digest) in sorted(listed.items()):
        data = _read(folder, name, MAX_CHART_FILE_BYTES, key)
        if hashlib.sha256(data).hexdigest() != digest:
            raise FolderError(key, folder / name, f"its SHA-256 is not the one {mname} records: "
                              f"the file was changed after the sweep wrote it; the report "
                              f"publishes no such chart: re-run crane-chart sweep")
        if name.endswith(".png") and not data.startswith(PNG_SIGNATURE):
            raise FolderError(key, folder / name, "is not a PNG image (no PNG signature)")
        out.files[name] = data
    for name in product:
        if name not in listed and not _MANIFEST_RE.fullmatch(name) and name not in _UNLISTED_OK:
            raise FolderError(key, folder / name, "is not listed in the folder's manifest: left by "
                              "another run; re-run crane-chart sweep (it removes what it did not "
                              "make)")
    for motion, chart, _ in out.charts():
        _check_capacities(f"load_chart{'' if motion is None else '_' + motion}.csv", chart,
                          folder, key)
    if "run_log.json" in product:  # untracked timings: shown, never trusted beyond their form
        try:
            created = json.loads(_read(folder, "run_log.json", 1 << 16, key)).get("created_utc")
        except (ValueError, AttributeError, FolderError):
            created = None
        if isinstance(created, str) and _CREATED_RE.fullmatch(created):
            out.created_utc = created
    return out
