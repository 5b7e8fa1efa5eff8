"""One self-contained HTML report per crane (docs/report.md).

Reads the artifacts of a chart folder (``load_chart*.csv``, ``manifest*.json``, the PNG
figures, ``safe_luffing_time.csv``, ``lmi_table.csv``) and the crane description, each verified
against the manifest (:mod:`.verify`; a mismatch is refused, naming the file), runs a few
quick self-checks on the crane's own model, and writes ``report.html``: inputs and
assumptions, the rated chart table, the figures embedded as base64 PNG, the validity flags in
words, the verification status and the provenance. No external resource: it opens offline.
"""
from __future__ import annotations

import base64
import hashlib
import html
import json
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .._version import __version__
from .atomic import read_regular_file
from .verify import FolderError, verify_chart_folder

REPORT_NAME = "report.html"

FLAG_WORDS = {
    "ok": "no model-validity limit was exceeded in the part of the motion that decides the point",
    "large_deflection": "the boom tip deflects by more than the allowed fraction of the boom length "
                        "(validity.max_tip_deflection_fraction): the small-deflection boom model "
                        "is stretched, read the point with care",
    "large_swing": "the load swings by more than validity.max_swing_deg: the small-swing "
                   "pendulum assumption of the paper no longer holds",
    "slack_rope": "the rope tension drops to zero or below: the rigid-rope model does not hold, "
                  "the load would jump",
    "no tipping found": "no load up to the search cap tips the crane in this motion",
    "no safe time found": "the load is not safe at any motion time considered",
}

ASSUMPTIONS = [
    "Plane model of the luffing plane; the chassis is rigid and rests on its jacks; tipping "
    "starts when the rear-jack reaction F_A (paper eq. 21) reaches zero.",
    "Boom: Euler–Bernoulli frame elements reduced to fixed-interface modes, Rayleigh damping; "
    "bracket rod, piston and cylinder rigid; oil column as a variable mass.",
    "Hook load: a point mass on a rigid massless rope whose length keeps the load at its height "
    "(paper assumption 5); rope and swing limits are flagged, not modelled.",
    "Prescribed piston speed (paper eq. 19, 20): the hydraulics are ideal, the cylinder is rigid.",
    "Every run starts at rest in static equilibrium.",
    "Load cases (docs/load_cases.md): wind as a drag force q·c·A on the load and on the boom's "
    "projected width, without aerodynamic damping; a slope tilts gravity in the boom plane; "
    "lifting off the ground is a separate run (crane-chart simulate --motion lift_off).",
    "Rated load = tipping load / safety factor (or × stability %), capped by the structural limit.",
]


#: A chart folder (or its description) that does not verify: :class:`~.verify.FolderError`.
ReportError = FolderError


def _esc(x) -> str:
    return html.escape(str(x), quote=True)


def _fmt(v) -> str:
    if isinstance(v, (float, np.floating)):
        if math.isnan(v):
            return ""
        if math.isinf(v):
            return "∞" if v > 0 else "−∞"
        return f"{v:.4g}" if abs(v) < 1e4 else f"{v:.6g}"
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    return str(v)


def table_html(df: pd.DataFrame, table_id: str, caption: str = "") -> str:
    """An HTML table of every row of ``df`` (header from the columns)."""
    head = "".join(f"<th>{_esc(c)}</th>" for c in df.columns)
    body = "\n".join("<tr>" + "".join(f"<td>{_esc(_fmt(v))}</td>" for v in row) + "</tr>"
                     for row in df.itertuples(index=False))
    cap = f"<caption>{_esc(caption)}</caption>" if caption else ""
    return (f'<div class="wide"><table id="{_esc(table_id)}">{cap}<thead><tr>{head}</tr></thead>'
            f"<tbody>\n{body}\n</tbody></table></div>")


def rated_chart_csv(files: dict, motion: str) -> tuple[pd.DataFrame, list[str]] | None:
    """The rated chart among the folder's verified files (``rated_chart[_<motion>].csv``: the
    manufacturers' form) and its '#' header lines (basis, step rule, configurations), or None
    if the chart has none."""
    import io

    name = "rated_chart.csv" if motion is None else f"rated_chart_{motion}.csv"
    if name not in files:
        return None
    text = files[name].decode("utf-8")
    header = [ln[1:].strip() for ln in text.splitlines() if ln.startswith("#")]
    return (pd.read_csv(io.StringIO(text), comment="#", keep_default_na=False, na_values=[""]),
            header)


def tipping_table(chart: pd.DataFrame, cfg=None) -> pd.DataFrame:
    """One row per radius: static, every dynamic curve, envelope, the published rated load
    (rated_chart.csv's envelope_kN, step rule applied) and the governing curve."""
    from ..charts.chart import curve_name, rated_chart
    from ..charts.coverage import definition_labels, motion_of

    labels = definition_labels(cfg)
    chart = chart.assign(motion=motion_of(chart))
    g, cap = (cfg.gravity_m_s2, cfg.chart.structural_limit_kN) if cfg is not None else (9.81, None)
    published = rated_chart(chart.replace([np.inf, -np.inf], np.nan), g, cap, labels)
    published = dict(zip(published.radius_m.round(9), published.envelope_kN))
    radii = sorted(chart.loc[chart.curve == "envelope", "radius_m"].astype(float))
    out = []
    for r in radii:
        at = chart[np.isclose(chart.radius_m.astype(float), r)]
        row = {"radius_m": r, "theta_deg": float(at.theta_deg.iloc[0])}
        st = at[at.curve == "static"]
        row["static_kN"] = float(st.tipping_load_kN.iloc[0]) if len(st) else np.nan
        for _, d in at[at.curve == "dynamic"].iterrows():
            row[f"{curve_name(d, labels).removeprefix('dynamic ')} (kN)"] = float(d.tipping_load_kN)
        env = at[at.curve == "envelope"].iloc[0]
        row.update(envelope_kN=float(env.tipping_load_kN),
                   rated_kN=float(published.get(round(r, 9), np.nan)),
                   governing=env.governing_curve, validity=env.validity)
        out.append(row)
    return pd.DataFrame(out)


def _figure_html(name: str, png: bytes) -> str:
    data = base64.b64encode(png).decode("ascii")
    return (f'<figure><img alt="{_esc(name)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{_esc(name)}</figcaption></figure>")


def _validity_words(chart: pd.DataFrame) -> str:
    from ..charts.chart import curve_name

    items = []
    dyn = chart[chart.curve == "dynamic"]
    for _, r in dyn.iterrows():
        v = str(r.validity)
        if v in ("ok", "", "nan"):
            continue
        words = "; ".join(FLAG_WORDS.get(f, f) for f in v.split("+"))
        items.append(f"<li>R = {r.radius_m:g} m, {_esc(curve_name(r).removeprefix('dynamic '))}: "
                     f"{_esc(words)}.</li>")
    legend = "".join(f"<dt>{_esc(k)}</dt><dd>{_esc(v)}</dd>" for k, v in FLAG_WORDS.items())
    listing = (f"<ul>{''.join(items)}</ul>" if items
               else "<p>Every dynamic chart point is inside the model's validity limits.</p>")
    return f"<dl>{legend}</dl>\n<h3>Flagged chart points</h3>\n{listing}"


def self_checks(cfg, chart: pd.DataFrame, manifest: dict, n_verified: int) -> list[tuple]:
    """Quick checks of this crane's model and artifacts: (name, passed, detail). The first is
    bookkeeping: a report is only built once every file and the description verified."""
    from ..model.crane import build_model
    from ..dynamics.simulate import settings_from_config, simulate
    from ..charts.tipping import rigid_tipping_loads_kN, static_tipping_load_N

    checks = [("config and every chart file match the manifest (SHA-256)", True,
               f"config {str(manifest.get('config_sha256'))[:16]}…, {n_verified} files of "
               f"files_sha256 (verified before the report was built; it refuses otherwise)")]
    dyn = chart[chart.curve == "dynamic"]
    tol = float(manifest.get("settings", {}).get("tolerance_kN", np.nan))
    widest = float(dyn.bracket_kN.astype(float).max()) if len(dyn) else 0.0
    checks.append(("every dynamic chart bracket within the tolerance", bool(widest <= tol * (1 + 1e-9)),
                   f"widest bracket {widest:.3g} kN, tolerance {tol:g} kN"))
    model = build_model(cfg)
    res = simulate(model, settings_from_config(cfg, motion_time_s=float(cfg.motion.times_s[-1]),
                                               direction="up"))
    diff = float(np.abs(res.F_A_N - res.F_A_dalembert_N).max())
    W = cfg.motion.hook_load_kN * 1e3
    checks.append(("F_A: equation (21) vs d'Alembert, one run", diff <= 1e-6 * W,
                   f"max difference {diff:.2e} N over T = {cfg.motion.times_s[-1]:g} s up at "
                   f"{cfg.motion.hook_load_kN:g} kN (limit 1e-6 of the load weight)"))
    rigid = model.as_rigid()
    radii = np.array(sorted(chart.loc[chart.curve == "static", "radius_m"].astype(float)))
    mid = radii[len(radii) // 2: len(radii) // 2 + 1]
    slow = rigid_tipping_loads_kN(rigid, settings_from_config(cfg, motion_time_s=300.0,
                                                              direction="up", gust_rise_s=0.0),
                                  mid)  # steady wind, as the static curve (docs/load_cases.md)
    static = static_tipping_load_N(rigid, rigid.geometry.theta_at_radius(mid)) / 1e3
    rel = float(abs(slow[0] / static[0] - 1))
    checks.append(("slow rigid motion (300 s) reproduces the static closed form", rel < 2e-3,
                   f"R = {mid[0]:g} m: {slow[0]:.3f} vs {static[0]:.3f} kN (relative {rel:.1e})"))
    return checks


@dataclass(frozen=True)
class ConfigSource:
    """The crane description a chart was made from: ``label`` (the manifest's ``config``), the
    bytes that were hashed into ``config_sha256`` and the parsed description (a family member:
    the expanded member) before any command-line override. ``sweep --report`` hands over the
    ones it read once; ``report`` reads them (:func:`resolve_config`)."""

    label: str
    data: bytes
    cfg: object


def resolve_config(manifest: dict, config_path=None, member: str | None = None) -> ConfigSource | None:
    """The description of a chart, verified against its manifest: ``--config`` or the file the
    manifest names (the built-in one for ``<built-in ...>``). Its bytes must have the
    manifest's ``config_sha256``; a family member is expanded from the family file and must
    have the manifest's ``crane_sha256`` (that covers the base file). :class:`FolderError` on a
    mismatch; None if the manifest's file is gone (the report then says so). ``member``: the
    family member to take when the manifest does not name it (charts of an older version: the
    folder's name)."""
    import yaml

    from ..config.messages import ConfigError
    from ..config.reading import BUILTIN_NAME, load_config, read_config_bytes
    from .chart_files import crane_description_sha256

    label = str(manifest.get("config", ""))
    key = "--config" if config_path is not None else "config"
    if config_path is not None:
        path = Path(config_path)
    elif label.startswith("<built-in"):
        path = None
    else:
        path = Path(label)
        if not path.exists():
            return None
    try:
        data = read_config_bytes(path)
    except ConfigError as exc:
        raise FolderError(key, path, exc.problems[0]) from None
    shown = path if path is not None else f"<built-in {BUILTIN_NAME}>"
    sha, want = hashlib.sha256(data).hexdigest(), str(manifest.get("config_sha256"))
    if sha != want:
        raise FolderError(key, shown, f"SHA-256 {sha[:12]}… is not the chart's config_sha256 "
                          f"{want[:12]}… (manifest.json): not the crane description this chart was "
                          f"made from; give that one with --config, or re-run crane-chart sweep")
    family = manifest.get("family")
    try:
        raw = yaml.safe_load(data.decode("utf-8", "replace")) if path is not None else None
    except yaml.YAMLError:
        raw = None  # load_config below says what is wrong
    try:
        if isinstance(family, dict) or (isinstance(raw, dict) and "family" in raw):
            from ..config.family import expand_family

            label = family.get("member") if isinstance(family, dict) else member
            _, members = expand_family(raw, str(shown), path.parent)
            cfg = next((m.cfg for m in members if m.label == label), None)
            if cfg is None:
                raise FolderError(key, shown, f"the family has no member {label!r} (any more): "
                                  f"re-run crane-chart sweep")
        else:
            cfg = load_config(path, data)
    except ConfigError as exc:
        raise FolderError(key, shown, f"does not load: {exc.problems[0]}") from None
    want = manifest.get("crane_sha256")
    if want is not None and crane_description_sha256(cfg) != want:
        raise FolderError(key, shown, f"describes another crane than the chart's crane_sha256 "
                          f"{str(want)[:12]}… (a family's base file changed, or another package "
                          f"version): re-run crane-chart sweep")
    return ConfigSource(label, data, cfg)


def build_report(folder: Path, config_path=None, run_checks: bool = True,
                 source: ConfigSource | None = None) -> str:
    """The report's HTML text for one crane's chart folder, from the folder's verified files
    (:func:`~.verify.verify_chart_folder`) and its verified description (``source``, else
    :func:`resolve_config`). :class:`FolderError` if anything does not verify."""
    folder = Path(folder)
    verified = verify_chart_folder(folder)
    charts = verified.charts()
    _, chart, manifest = charts[0]
    for _, _, other in charts[1:]:
        if other.get("config_sha256") != manifest.get("config_sha256"):
            raise FolderError("FOLDER", folder, "holds charts of two crane descriptions (their "
                              "manifests' config_sha256 differ): re-run crane-chart sweep")
    if source is None:
        source = resolve_config(manifest, config_path, member=folder.name)
    elif hashlib.sha256(source.data).hexdigest() != manifest.get("config_sha256"):
        raise FolderError("config", source.label, "is not the description the chart was made from")
    text = source.data.decode("utf-8", "replace") if source is not None else None
    cfg = source.cfg if source is not None else None
    name = manifest.get("crane", folder.name)
    parts = [f"<h1>{_esc(name)}: load chart report</h1>"]
    s = manifest.get("settings", {})
    prov = pd.DataFrame([
        ("package version (chart)", manifest.get("package_version", "")),
        ("package version (report)", __version__),
        ("config", manifest.get("config", "")),
        ("config sha256", manifest.get("config_sha256", "")),
        ("chart created (UTC)", verified.created_utc),
        ("report written (UTC)", time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())),
        ("charts in this folder", ", ".join("load_chart.csv (default)" if m is None
                                             else f"load_chart_{m}.csv" for m, _, _ in charts)),
        ("envelope = lowest of", s.get("envelope_covers", "static; the full-range motions")),
        ("not covered", s.get("not_covered", "") or "nothing left out"),
        ("boom", "rigid" if s.get("rigid") else "flexible"),
        ("motion times (s)", ", ".join(f"{t:g}" for t in s.get("motion_times_s", []))),
        ("directions", ", ".join(s.get("directions", []))),
        ("tolerance (kN)", s.get("tolerance_kN", "")),
        ("simulations", manifest.get("n_simulations", "")),
        ("files verified (SHA-256 of the manifest)", len(verified.files)),
    ], columns=["item", "value"])
    parts.append("<h2>Provenance</h2>" + table_html(prov, "provenance"))
    parts.append("<h2>Load case</h2>" + _load_case_html(manifest, cfg))
    for motion, ch, _ in charts:
        what = "" if motion is None else f" (motion: {motion} only, docs/operator_motions.md)"
        sfx = "" if motion is None else f"-{motion}"
        rated = rated_chart_csv(verified.files, motion)
        if rated is not None:  # the manufacturers' form, as rated_chart.csv prints it
            table, header = rated
            parts.append(f"<h2>Rated load chart{_esc(what)}</h2>"
                         + "".join(f"<p>{_esc(h)}</p>" for h in header[1:])
                         + table_html(table, f"rated-chart{sfx}", header[0] if header else ""))
        parts.append(f"<h2>Tipping loads{_esc(what)}</h2>" + table_html(
            tipping_table(ch, cfg), f"tipping-loads{sfx}",
            "tipping loads per curve, envelope, published rated load (kN, rated_chart.csv) and "
            "the governing curve"))
    parts.append("<h2>Figures</h2>" + "\n".join(_figure_html(n, data) for n, data in verified.pngs()))
    parts.append("<h2>Validity flags</h2>" + _validity_words(pd.concat([c for _, c, _ in charts])))
    for stem, title in (("safe_luffing_time", "Safe luffing time"), ("lmi_table", "LMI table")):
        table = verified.table(f"{stem}.csv")
        if table is not None:
            parts.append(f"<h2>{title}</h2>" + table_html(table, stem.replace("_", "-")))
    pads = verified.table("outrigger_loads.csv")
    if pads is not None:  # docs/lift_planning.md: the envelope rows (the CSV has every curve)
        from .outrigger_figures import REPORT_COLUMNS

        env = pads[pads.curve == "envelope"]
        parts.append("<h2>Outrigger pad forces and ground pressure</h2>" + table_html(
            env[[c for c in REPORT_COLUMNS if c in env]], "outrigger-loads",
            "largest pad force per sector and radius over every curve at the load of the row "
            "(outrigger_loads.csv holds each curve; docs/lift_planning.md)"))
    parts.append("<h2>Verification</h2>")
    if run_checks and cfg is not None:
        rows = [(n, "passed" if ok else "FAILED", d) for n, ok, d in self_checks(
            cfg, pd.concat([c for _, c, _ in charts]), manifest, len(verified.files))]
        parts.append("<p>Checks run now on this crane's model and artifacts:</p>"
                     + table_html(pd.DataFrame(rows, columns=["check", "status", "detail"]), "checks"))
    else:
        why = "--no-checks" if not run_checks else "the crane description was not found"
        parts.append(f"<p>No checks were run for this report ({why}); every chart file was "
                     f"verified against the manifest's SHA-256.</p>")
    parts.append("<p>Checked by the project's test suite (not re-run here): F_A eq. (21) vs "
                 "d'Alembert; energy balance; augmented-multiplier formulation vs the reduced "
                 "solver; beam frequencies vs closed forms; slow motion vs the static balance; "
                 "piston force at rest vs virtual work; safe luffing times by fresh runs above "
                 "and below the reported time.</p>")
    parts.append("<h2>Inputs and assumptions</h2><ul>"
                 + "".join(f"<li>{_esc(a)}</li>" for a in ASSUMPTIONS) + "</ul>")
    if text is not None:
        assumed = [ln.strip() for ln in text.splitlines() if "assumed" in ln.lower()]
        parts.append("<h3>Values marked as assumed in the crane description</h3><ul>"
                     + "".join(f"<li><code>{_esc(a)}</code></li>" for a in assumed) + "</ul>")
        if cfg is not None:
            op, sl = cfg.operator_motions, cfg.safe_luffing
            parts.append(f"<p>Operator motions: LMI stop ramp {op.lmi_stop_ramp_s:g} s, dwell after a "
                         f"stop {op.dwell_s:g} s. Safe luffing: margin {sl.margin_kN:g} kN, ramps "
                         f"{sl.ramp_s:g} s, T from {sl.shortest_time_s:g} to {sl.longest_time_s:g} s.</p>")
        family = manifest.get("family")
        member = (f", family member {family.get('member')}" if isinstance(family, dict) else "")
        parts.append(f"<h3>Crane description ({_esc(manifest.get('config', ''))}{_esc(member)})</h3>"
                     f"<pre>{_esc(text)}</pre>")
    else:
        parts.append(f"<p>The crane description {_esc(manifest.get('config', ''))} was not "
                     f"found.</p>")
    style = ("body{font-family:sans-serif;max-width:75em;margin:1em auto;padding:0 1em}"
             "table{border-collapse:collapse;margin:0.5em 0;font-size:0.85em}"
             "td,th{border:1px solid #bbb;padding:2px 6px;text-align:right;white-space:nowrap}"
             ".wide{overflow-x:auto;max-width:100%}"
             "th{background:#eee}caption{text-align:left;font-style:italic}"
             "img{max-width:100%}pre{background:#f6f6f6;padding:0.5em;font-size:0.8em;overflow:auto}")
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{_esc(name)}: load chart report</title><style>{style}</style></head><body>\n"
            + "\n".join(parts) + "\n</body></html>\n")


def report_lock_dirs(folder: Path) -> list[Path]:
    """The directories whose lock a sweep writing ``folder`` holds: the folder's parent (where
    its chart swap happens) and, for a family member, the sweep's ``--out`` above it."""
    folder = Path(folder)
    dirs = [folder.parent]
    try:
        man = json.loads(read_regular_file(folder / "manifest.json", 1 << 20))
    except (OSError, ValueError):
        man = {}
    if isinstance(man, dict) and isinstance(man.get("family"), dict):
        dirs.insert(0, folder.parent.parent)
    return dirs


def chart_folders(folder: Path) -> list[Path]:
    """The chart folders ``report FOLDER`` covers: FOLDER itself if it holds a manifest, else
    its subfolders that do, and the members of the family folders among them (never through a
    symbolic link)."""
    def is_chart(d: Path) -> bool:
        return any(p.name.startswith("manifest") and p.name.endswith(".json") for p in d.iterdir())

    folder = Path(folder)
    if is_chart(folder):
        return [folder]
    out = []
    for sub in sorted(p for p in folder.iterdir() if p.is_dir() and not p.is_symlink()):
        if is_chart(sub):
            out.append(sub)
        else:
            out += sorted(m for m in sub.iterdir() if m.is_dir() and not m.is_symlink() and is_chart(m))
    return out


def _load_case_html(manifest: dict, cfg) -> str:
    """The wind speed, the slope and the hoisting case the chart covers (docs/load_cases.md)."""
    from ..charts.load_case_basis import HOISTING_CASE, load_case_values

    v = manifest.get("load_cases") or (load_case_values(cfg) if cfg is not None else None)
    if v is None:
        return (f"<p>Still air, level stand; {_esc(HOISTING_CASE)} (the chart's config has no "
                f"wind or ground section).</p>")
    wind = (f"in-service wind {v['wind_speed_m_s']:g} m/s, horizontal in the boom plane, pushing "
            f"the load outward: steady for the static curve, a (1 − cos) gust from still air "
            f"over {v['gust_rise_s']:g} s as the motion starts for the dynamic curves"
            if v["wind_speed_m_s"] > 0 else "still air")
    tilt = (f"stand {v['tilt_percent']:g} % out of level, falling toward the load"
            if v["tilt_percent"] > 0 else "level stand")
    rows = [("wind", wind), ("stand", tilt), ("hoisting", v.get("hoisting", HOISTING_CASE))]
    h = v.get("hoist")
    if h:
        rows.append(("hoist (lift-off runs)", f"hook speed {h['hook_speed_m_s']:g} m/s, "
                                              f"{h['parts_of_line']} falls of E·A "
                                              f"{h['rope_axial_stiffness_N']:g} N"))
    return table_html(pd.DataFrame(rows, columns=["item", "value"]), "load-case")


def write_reports(folders: list[Path], config_path=None, run_checks: bool = True) -> list[Path]:
    """Write ``report.html`` into each chart folder, holding the locks a sweep writing them
    holds (:func:`report_lock_dirs`) from the first read to the last write: no sweep replaces a
    folder while its report is built, and a report goes into the very folder it read. Every
    report is built (and verified) before the first is written: one that fails writes none."""
    from contextlib import ExitStack

    from .commit import OutputLock, StagedOutput

    folders = [Path(f) for f in folders]
    with ExitStack() as locks:
        for d in dict.fromkeys(d for f in folders for d in report_lock_dirs(f)):
            locks.enter_context(OutputLock(d))
        built = [(f, os.lstat(f).st_ino, build_report(f, config_path, run_checks)) for f in folders]
        for f, inode, text in built:
            with StagedOutput(f) as stage:
                if os.lstat(f).st_ino != inode:  # pragma: no cover - the locks exclude it
                    raise FolderError("FOLDER", f, "was replaced while the report was built")
                stage.write_text(REPORT_NAME, text)
    return [f / REPORT_NAME for f in folders]


def write_report(folder: Path, config_path=None, run_checks: bool = True) -> Path:
    """Write ``report.html`` into one chart folder (:func:`write_reports`)."""
    return write_reports([folder], config_path, run_checks)[0]
