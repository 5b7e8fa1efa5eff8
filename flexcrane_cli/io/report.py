"""One self-contained HTML report per crane (docs/report.md).

Reads the artifacts of a chart folder (``load_chart*.csv``, ``manifest*.json``, the PNG
figures, ``safe_luffing_time.csv``, ``lmi_table.csv``) and the crane description, runs a few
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
import time
from pathlib import Path

import numpy as np
import pandas as pd

from .._version import __version__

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
    "Rated load = tipping load / safety factor (or × stability %), capped by the structural limit.",
]


class ReportError(RuntimeError):
    """The chart folder lacks what a report needs."""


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


def rated_chart_table(chart: pd.DataFrame, cfg=None) -> pd.DataFrame:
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


def _figure_html(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return (f'<figure><img alt="{_esc(path.name)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{_esc(path.name)}</figcaption></figure>")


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


def self_checks(cfg, chart: pd.DataFrame, manifest: dict, config_sha: str | None) -> list[tuple]:
    """Quick checks of this crane's model and artifacts: (name, passed, detail)."""
    from ..model.crane import build_model
    from ..dynamics.simulate import settings_from_config, simulate
    from ..charts.tipping import rigid_tipping_loads_kN, static_tipping_load_N

    checks = []
    if config_sha is None:
        checks.append(("config matches the chart's config_sha256", False,
                       "the config file was not found; the chart could not be tied to it"))
    else:
        same = config_sha == manifest.get("config_sha256")
        checks.append(("config matches the chart's config_sha256", same,
                       f"sha256 {config_sha[:16]}… vs manifest {str(manifest.get('config_sha256'))[:16]}…"))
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
                                                              direction="up"), mid)
    static = static_tipping_load_N(rigid, rigid.geometry.theta_at_radius(mid)) / 1e3
    rel = float(abs(slow[0] / static[0] - 1))
    checks.append(("slow rigid motion (300 s) reproduces the static closed form", rel < 2e-3,
                   f"R = {mid[0]:g} m: {slow[0]:.3f} vs {static[0]:.3f} kN (relative {rel:.1e})"))
    return checks


def _config_text_and_hash(manifest: dict, config_path) -> tuple[str | None, str | None, object]:
    """The crane description the chart was made from: explicit path, the manifest's, or built-in."""
    from importlib import resources

    from ..config.reading import BUILTIN_NAME

    src = manifest.get("config", "")
    if config_path is not None:
        p = Path(config_path)
    elif src.startswith("<built-in"):
        p = None
    else:
        p = Path(src)
    if p is None:
        data = resources.files("flexcrane_cli.data").joinpath(f"{BUILTIN_NAME}.yaml").read_bytes()
        return data.decode("utf-8"), hashlib.sha256(data).hexdigest(), None
    if not p.is_file():
        return None, None, p
    data = p.read_bytes()
    return data.decode("utf-8", "replace"), hashlib.sha256(data).hexdigest(), p


def chart_sets(folder: Path) -> list[tuple[str, pd.DataFrame, dict]]:
    """(motion definition, chart, manifest) of every chart in the folder, the default chart
    (load_chart.csv: every definition the config covers, motion None) first."""
    from ..dynamics.motion import MOTION_KINDS

    out = []
    for m in (None, *MOTION_KINDS):
        sfx = "" if m is None else f"_{m}"
        c, j = folder / f"load_chart{sfx}.csv", folder / f"manifest{sfx}.json"
        if c.is_file() and j.is_file():
            out.append((m, pd.read_csv(c, keep_default_na=False, na_values=[""]),
                        json.loads(j.read_text())))
    return out


def build_report(folder: Path, config_path=None, run_checks: bool = True) -> str:
    """The report's HTML text for one crane's chart folder."""
    from ..config.reading import load_config

    folder = Path(folder)
    charts = chart_sets(folder)
    if not charts:
        raise ReportError(f"'{folder}': no load_chart.csv and manifest.json (run crane-chart sweep "
                          f"--out {folder.parent} first)")
    _, chart, manifest = charts[0]
    text, sha, p = _config_text_and_hash(manifest, config_path)
    cfg = load_config(p) if text is not None else None
    name = manifest.get("crane", folder.name)
    parts = [f"<h1>{_esc(name)}: load chart report</h1>"]
    s = manifest.get("settings", {})
    prov = pd.DataFrame([
        ("package version (chart)", manifest.get("package_version", "")),
        ("package version (report)", __version__),
        ("config", manifest.get("config", "")),
        ("config sha256", manifest.get("config_sha256", "")),
        ("chart created (UTC)", _run_log(folder).get("created_utc", "not recorded")),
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
    ], columns=["item", "value"])
    parts.append("<h2>Provenance</h2>" + table_html(prov, "provenance"))
    for motion, ch, _ in charts:
        what = "" if motion is None else f" (motion: {motion} only, docs/operator_motions.md)"
        parts.append(f"<h2>Rated load chart{_esc(what)}</h2>" + table_html(
            rated_chart_table(ch, cfg), "rated-chart" if motion is None else f"rated-chart-{motion}",
            "tipping loads per curve, envelope, published rated load (kN, rated_chart.csv) and "
            "the governing curve"))
    figs = sorted(folder.glob("*.png"), key=lambda q: (q.name != "load_chart.png", q.name))
    parts.append("<h2>Figures</h2>" + "\n".join(_figure_html(f) for f in figs))
    parts.append("<h2>Validity flags</h2>" + _validity_words(pd.concat([c for _, c, _ in charts])))
    for stem, title in (("safe_luffing_time", "Safe luffing time"), ("lmi_table", "LMI table")):
        f = folder / f"{stem}.csv"
        if f.is_file():
            parts.append(f"<h2>{title}</h2>" + table_html(
                pd.read_csv(f, keep_default_na=False, na_values=[""]), stem.replace("_", "-")))
    parts.append("<h2>Verification</h2>")
    if run_checks and cfg is not None:
        rows = [(n, "passed" if ok else "FAILED", d) for n, ok, d in self_checks(
            cfg, pd.concat([c for _, c, _ in charts]), manifest, sha)]
        parts.append("<p>Checks run now on this crane's model and artifacts:</p>"
                     + table_html(pd.DataFrame(rows, columns=["check", "status", "detail"]), "checks"))
    else:
        why = "--no-checks" if not run_checks else "the crane description was not found"
        parts.append(f"<p>No checks were run for this report ({why}).</p>")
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
        parts.append(f"<h3>Crane description ({_esc(manifest.get('config', ''))})</h3>"
                     f"<pre>{_esc(text)}</pre>")
    else:
        parts.append(f"<p>The crane description {_esc(p)} was not found.</p>")
    style = ("body{font-family:sans-serif;max-width:75em;margin:1em auto;padding:0 1em}"
             "table{border-collapse:collapse;margin:0.5em 0;font-size:0.85em}"
             "td,th{border:1px solid #bbb;padding:2px 6px;text-align:right;white-space:nowrap}"
             ".wide{overflow-x:auto;max-width:100%}"
             "th{background:#eee}caption{text-align:left;font-style:italic}"
             "img{max-width:100%}pre{background:#f6f6f6;padding:0.5em;font-size:0.8em;overflow:auto}")
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{_esc(name)}: load chart report</title><style>{style}</style></head><body>\n"
            + "\n".join(parts) + "\n</body></html>\n")


def _run_log(folder: Path) -> dict:
    """The untracked run log of the chart folder (timings, creation time), or {}."""
    try:
        return json.loads((Path(folder) / "run_log.json").read_text())
    except (OSError, ValueError):
        return {}


def write_report(folder: Path, cfg=None, config_path=None, run_checks: bool = True) -> Path:
    """Write ``report.html`` into the chart folder (all-or-nothing)."""
    from .commit import StagedOutput

    text = build_report(folder, config_path, run_checks)
    with StagedOutput(folder) as stage:
        stage.write_text(REPORT_NAME, text)
    return Path(folder) / REPORT_NAME
