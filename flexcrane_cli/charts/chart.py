"""Load charts: static, dynamic and envelope curves for one crane (docs/model.md §6).

:mod:`.plan` lists the independent pieces (one per motion time and direction), ``run_task``
computes one full-range curve (pure: task in, rows out — safe to run in worker processes),
``assemble_chart`` adds the static curve, the envelope and the rated loads into one tidy table.
"""
from __future__ import annotations

import math
import time

import numpy as np
import pandas as pd

from ..dynamics.simulate import settings_from_config, simulate_batch
from ..dynamics.motion import MOTION_KINDS
from .coverage import (DEFINITION_LABEL, coverage_text, definition_labels, definitions_text,
                       lowest_per_radius, motion_of)
from .numerics import check_unloaded, motion_key, self_check_planar
from .plan import progress_reporter
from .standing import static_validity
from .tipping import (SearchLog, dynamic_tipping_loads, first_guess_kN, rated_load_kN,
                      rigid_tipping_loads_kN, static_tipping_load_N)

COLUMNS = ["curve", "motion", "direction", "motion_time_s", "radius_m", "theta_deg", "tipping_load_kN",
           "rated_load_kN", "governing_curve", "bracket_kN", "fragile_plus_kN",
           "fragile_minus_kN", "validity", "manufacturer_kN", "ratio_to_manufacturer",
           "rating_basis", "boom"]


#: Full runs (every history column) integrated together by the validity check: bounds its
#: memory whatever the number of radii (each full result holds ~60 columns × every step).
VALIDITY_BATCH_LOADS = 8

_OVERRIDE_OPTIONS = {"motion.times_s": "--times", "motion.directions": "--directions",
                     "chart.radii_m": "--radii", "chart.tolerance_kN": "--tolerance-kN"}


def with_overrides(cfg, times_s=None, directions=None, radii_m=None, tolerance_kN=None):
    """The config with command-line overrides, validated by the config's own checks (ramps vs
    motion time, radii vs working range and tipping edge, ...); problems name the option."""
    from ..config.messages import ConfigError
    from ..config.reading import parse_config

    data = cfg.model_dump(mode="json")
    for (section, key), value in {("motion", "times_s"): times_s, ("motion", "directions"): directions,
                                  ("chart", "radii_m"): radii_m,
                                  ("chart", "tolerance_kN"): tolerance_kN}.items():
        if value is not None:
            data[section][key] = value
    try:
        return parse_config(data)
    except ConfigError as exc:
        lines = []
        for line in exc.problems:
            opt = next((o for k, o in _OVERRIDE_OPTIONS.items() if line.startswith(k)), None)
            lines.append(f"{opt} (overrides {line})" if opt else line)
        raise ConfigError(lines) from None


def run_task(task, progress=None) -> dict:
    """Dynamic tipping loads of one full-range motion (a :class:`plan.CurveTask`): rows plus
    search statistics.

    ``progress``: None or a callable receiving an event dict (``tag``, ``label``, ``event`` =
    'start' | 'batch' | 'validity', ``n_batches``, ``n_simulations``, ``elapsed_s``) when the
    task starts, after every batched integration and before the validity run."""
    t0 = time.perf_counter()

    report = progress_reporter(task, progress, t0)

    report("start")
    cfg, model = task.crane.cfg, task.crane.run_model
    st = settings_from_config(cfg, motion_time_s=task.motion_time_s, direction=task.direction,
                              ramp_s=task.ramp_s)
    log = SearchLog(on_batch=lambda lg: report("batch", lg))
    # the unloaded crane stands over this motion, before the search (docs/standing.md)
    check_unloaded(model, st, motion_key(cfg, task.motion_time_s, task.direction), log)
    radii = np.array(task.radii_m)
    guess = rigid_tipping_loads_kN(model, st, radii, log)
    # exact for a rigid boom unless the load's drag per kg depends on its mass (wind.load_area_m2)
    if model.rigid and model.load_case.load_drag_is_affine:
        points = None
        loads, brackets = guess, np.zeros_like(guess)
        fr_p = fr_m = np.full_like(guess, np.nan)
    else:
        guess = first_guess_kN(model, guess, model.geometry.theta_at_radius(radii),
                               task.crane.sag_ratio(radii))
        points = dynamic_tipping_loads(model, st, radii, task.tolerance_kN, guess,
                                       scan_factors=tuple(cfg.chart.scan_factors_of_rigid),
                                       fragility_fraction=cfg.chart.fragility_fraction_of_load,
                                       log=log)
        loads = np.array([p.tipping_load_kN for p in points])
        brackets = np.array([p.bracket_kN for p in points])
        fr_p = np.array([p.fragile_plus_kN for p in points])
        fr_m = np.array([p.fragile_minus_kN for p in points])
    # halved solver tolerances at a sample of the published points (docs/numerics.md)
    self_check = self_check_planar(model, st, radii, points, loads, task.tolerance_kN,
                                   task.label, log)
    report("validity", log)
    validity = _validity_at(model, st, loads, model.geometry.theta_at_radius(radii), log.witness,
                            log)
    rows = []
    for i, r in enumerate(radii):
        rows.append(dict(curve="dynamic", motion="full", direction=task.direction,
                         motion_time_s=task.motion_time_s,
                         radius_m=r, theta_deg=math.degrees(model.geometry.theta_at_radius(r)),
                         tipping_load_kN=loads[i], bracket_kN=brackets[i],
                         fragile_plus_kN=fr_p[i], fragile_minus_kN=fr_m[i],
                         validity=validity[i]))
    return dict(kind="chart", rows=rows, n_simulations=log.n_simulations, n_batches=log.n_batches,
                wall_s=time.perf_counter() - t0, label=task.label, self_check=self_check)


def _validity_at(model, settings, loads_kN, theta_R, witness=None, log=None) -> list[str]:
    """Model-validity flags of the run at each chart load, over the part of the motion that
    decides the chart point (θ ≥ θ_R): 'ok' or the flags that fired. A load the search has
    sampled is read from its run's witness (``witness``: load -> :class:`~flexcrane_cli.dynamics.
    witness.RunWitness`, docs/speed.md); the others are run again (``log`` counts those runs)."""
    witness = witness or {}
    finite = sorted({float(w) for w in loads_kN if np.isfinite(w) and w > 0} - set(witness))
    theta_of = {}  # load -> the θ_R of its radii
    for w, thr in zip(loads_kN, theta_R):
        if np.isfinite(w) and w > 0:
            theta_of.setdefault(float(w), []).append(thr)
    fired = {}  # (load, θ_R) -> flags; each batch's full results are dropped after use
    for chunk in np.array_split(finite, -(-len(finite) // VALIDITY_BATCH_LOADS)) if finite else []:
        for r in simulate_batch(model, settings, [float(w) for w in chunk], validity_only=True):
            w = r.settings.load_kN
            for thr in theta_of[w]:
                part = r.theta >= thr
                fired[w, thr] = [k for k, v in r.flags.items() if v[part].any()]
    if log is not None:
        log.n_simulations += len(finite)
    out = []
    for w, thr in zip(loads_kN, theta_R):
        if not (np.isfinite(w) and w > 0):
            out.append("no tipping found")
            continue
        flags = (fired[float(w), thr] if float(w) not in witness
                 else witness[float(w)].flags(model, thr))
        out.append("ok" if not flags else "+".join(flags))
    return out


def assemble_chart(crane, dynamic_rows: list[dict]) -> pd.DataFrame:
    """Static curve (closed form, on the crane as its config describes it: ``crane.model``), the
    dynamic curves, the envelope, rated loads and the manufacturer's chart side by side; one
    row per curve and radius. ``crane``: a :class:`plan.BuiltCrane`."""
    cfg, model = crane.cfg, crane.model
    ch = cfg.chart
    radii = sorted({r["radius_m"] for r in dynamic_rows} or set(ch.radii_m))
    radii = np.array(radii, float)
    theta = model.geometry.theta_at_radius(radii)
    static = static_tipping_load_N(model, theta) / 1000.0
    valid = static_validity(model, theta, cfg.validity.max_buckling_ratio)  # the boom at rest
    rows = [dict(curve="static", motion="", direction="", motion_time_s=np.nan, radius_m=r,
                 theta_deg=math.degrees(t), tipping_load_kN=w, validity=v)
            for r, t, w, v in zip(radii, theta, static, valid)]
    rows += dynamic_rows
    df = pd.DataFrame(rows)
    df["motion"] = motion_of(df)
    labels = definition_labels(cfg)
    env = []
    for r, t in zip(radii, theta):
        # the envelope: the lowest of the static curve and every dynamic curve at R
        at = df[np.isclose(df.radius_m, r)]
        k = at.tipping_load_kN.astype(float).idxmin()
        g = at.loc[k]
        env.append(dict(curve="envelope", motion="", direction="", motion_time_s=np.nan,
                        radius_m=r, theta_deg=math.degrees(t), tipping_load_kN=g.tipping_load_kN,
                        governing_curve=curve_name(g, labels), validity=g.validity))
    df = pd.concat([df, pd.DataFrame(env)], ignore_index=True)
    df["rated_load_kN"] = rated_load_kN(df.tipping_load_kN, ch.safety_factor, ch.stability_percent,
                                        ch.structural_limit_kN)
    df["rating_basis"] = rating_basis(ch, coverage_text(df, labels), load_cases=cfg)["text"]
    df["boom"] = boom_text(cfg, crane.run_model.rigid)
    if ch.manufacturer_kN:
        man_r = np.array(sorted(ch.manufacturer_kN), float)
        man_w = np.array([ch.manufacturer_kN[k] for k in sorted(ch.manufacturer_kN)], float)
        df["manufacturer_kN"] = np.where((df.radius_m >= man_r[0]) & (df.radius_m <= man_r[-1]),
                                         np.interp(df.radius_m, man_r, man_w), np.nan)
        df["ratio_to_manufacturer"] = df.tipping_load_kN / df.manufacturer_kN
        man = pd.DataFrame(dict(curve="manufacturer", direction="", motion_time_s=np.nan,
                                radius_m=man_r, theta_deg=np.degrees(model.geometry.theta_at_radius(man_r)),
                                tipping_load_kN=np.nan, rated_load_kN=man_w, manufacturer_kN=man_w))
        df = pd.concat([df, man], ignore_index=True)
    for c in COLUMNS:
        if c not in df:
            df[c] = (np.nan if c not in ("governing_curve", "validity", "rating_basis", "motion",
                                         "boom") else "")
    df["motion"] = df["motion"].fillna("")
    order = {"static": 0, "dynamic": 1, "slewing_static": 2, "slewing": 3, "envelope": 4,
             "manufacturer": 5}
    df["_o"] = df.curve.map(order)
    df["_m"] = df.motion.map({m: i for i, m in enumerate(MOTION_KINDS)}).fillna(-1)
    df = df.sort_values(["_o", "_m", "motion_time_s", "direction", "radius_m"],
                        ascending=[True, True, False, False, True], na_position="first")
    return df[COLUMNS].reset_index(drop=True)


def curve_name(row, labels=None) -> str:
    """'static', 'dynamic 10 s down, stop at R' (time, direction, motion definition), or the
    slewing motion's rows: ``slewing`` per slew time and ``slewing_static``, at rest over the
    slew range (docs/slewing_motion.md)."""
    if row.curve == "slewing":
        return f"slewing {row.direction} in {float(row.motion_time_s):g} s"
    if row.curve == "slewing_static":
        return f"at rest slewed over {row.direction}"
    if row.curve != "dynamic":
        return str(row.curve)
    m = str(row.get("motion", "") or "full")
    m = "full" if m == "nan" else m
    return f"dynamic {float(row.motion_time_s):g} s {row.direction}, {(labels or DEFINITION_LABEL).get(m, m)}"


def boom_text(cfg, rigid: bool) -> str:
    """The boom of a chart's runs, as its files name it: 'rigid' or 'flexible, <boom.theory>'."""
    return "rigid" if rigid else f"flexible, {cfg.boom.theory}"


def rating_basis(chart_cfg, coverage: str | None = None, load_cases=None) -> dict:
    """The config's single rating basis (docs/reading_charts.md, "The rated chart"): the rule,
    its value, the structural cap and one line of text for plots, CSV and manifest; with
    ``coverage`` (:func:`coverage.coverage_text`) the text says what the envelope is the lowest
    of; with ``load_cases`` (the crane's config) it names the wind and slope it covers, when
    not still and level (:func:`~.load_case_basis.basis_clause`)."""
    ch = chart_cfg
    if ch.stability_percent is not None:
        rule, value = "stability_percent", float(ch.stability_percent)
        text = f"rated load = {value:g} % of the tipping load"
    else:
        rule, value = "safety_factor", float(ch.safety_factor)
        text = f"rated load = tipping load / {value:g}"
    label = (f"rated = envelope / {value:g}" if rule == "safety_factor"
             else f"rated = {value:g} % of the envelope")
    from ..config.lift_planning import preset_words

    text += preset_words(ch)  # a standard's preset names its source (docs/lift_planning.md §4)
    cap = ch.structural_limit_kN
    if cap is not None:
        text += f", at most {cap:g} kN (structural limit)"
        label += f", ≤ {cap:g} kN"
    if load_cases is not None:
        from .load_case_basis import basis_clause

        text += basis_clause(load_cases)
    out = dict(rule=rule, value=value, structural_limit_kN=cap, text=text, envelope_label=label)
    if getattr(ch, "rating_preset", None):
        out["preset"] = ch.rating_preset
    if coverage is not None:
        out.update(covers=coverage, text=f"{text}; envelope = lowest of {coverage}")
    return out


#: How to read the rated chart (printed on rated_chart.csv/.png; docs/reading_charts.md, "The rated chart").
STEP_RULE = ("step rule: a value holds for radii above the next smaller radius of the table up "
             "to its own radius (between two rows read the row of the larger radius, never "
             "interpolate); values never rise with the radius; radii outside the table are "
             "not rated")


def _floor(x, step):
    """Round down to a multiple of ``step`` (a printed rating never exceeds the computed one)."""
    x = np.asarray(x, float)
    return np.floor(x / step + 1e-9) * step


def rated_configurations(chart: pd.DataFrame, labels=None) -> list[tuple[str, str, pd.DataFrame]]:
    """(column stem, description, one chart row per radius) per configuration of the rated
    chart: static; each luffing speed and direction (up before down, longer motion time
    first), the row of its lowest tipping load over every motion definition of that time and
    direction (full range, start at R, stop at R, LMI stop: all the operator does at that
    lever position); the envelope (the lowest of all, static included)."""
    out = []
    static = chart[chart.curve == "static"]
    if len(static):
        out.append(("static", "static (crane at rest)", static))
    dyn = chart[chart.curve == "dynamic"]
    dyn = dyn.assign(motion=motion_of(dyn))
    keys = sorted({(d, float(T)) for d, T in zip(dyn.direction, dyn.motion_time_s)},
                  key=lambda k: (k[0] != "up", -k[1]))
    for d, T in keys:
        rows = dyn[(dyn.direction == d) & np.isclose(dyn.motion_time_s.astype(float), T)]
        curves = sorted({(m, d, T) for m in rows.motion},
                        key=lambda k: MOTION_KINDS.index(k[0]) if k[0] in MOTION_KINDS else 99)
        out.append((f"{d}_{T:g}s", f"luffing {d} in {T:g} s ({definitions_text(curves, labels, False)})",
                    lowest_per_radius(rows)))
    out += _slewing_configurations(chart)
    env = chart[chart.curve == "envelope"]
    if len(env):
        out.append(("envelope", "envelope (the lowest of all)", env))
    return out


def _slewing_configurations(chart: pd.DataFrame) -> list[tuple[str, str, pd.DataFrame]]:
    """The slewing motion's columns of the rated chart (docs/slewing_motion.md): at rest over
    the slew range, then each slew time (longest first)."""
    out = []
    rest = chart[chart.curve == "slewing_static"]
    if len(rest):
        out.append(("slewing_at_rest", f"slewed {rest.direction.iloc[0]} (at rest)", rest))
    slewing = chart[chart.curve == "slewing"]
    for T in sorted(set(slewing.motion_time_s.astype(float)), reverse=True):
        rows = slewing[np.isclose(slewing.motion_time_s.astype(float), T)]
        out.append((f"slew_{T:g}s", f"slewing {rows.direction.iloc[0]} in {T:g} s", rows))
    return out


#: Marker of a rated-chart value capped at the static one (rated_chart.png; README "Rated chart").
CAPPED_MARK = "†"
CAPPED_NOTE = (f"{CAPPED_MARK} capped at static: the motion's own tipping load at R is above the "
               "static one (a full-range motion passes R with the load lagging behind); that is "
               "not a capacity, since the load must also be held at rest at R: the static value "
               "is shown")


def rated_chart(chart: pd.DataFrame, gravity_m_s2: float,
                structural_limit_kN: float | None = None, labels=None) -> pd.DataFrame:
    """The rated loads in the manufacturers' form: one row per chart radius, per configuration
    (:func:`rated_configurations`) the rated load in t (mass, g = ``gravity_m_s2``) and in kN,
    with the step rule applied.

    A luffing column never rates more than the static column: where its lowest tipping load at
    R lies above the static one, the static value is used and the column is listed in
    ``capped_at_static`` (:data:`CAPPED_NOTE`).

    Step rule (:data:`STEP_RULE`): the printed value at radius R_i is the lowest rated load at
    the chart radii up to R_i (a running minimum, so values never rise with the radius), rounded
    down to 0.01 t / 0.1 kN; it holds on (R_{i-1}, R_i]. Between two rows the row of the larger
    radius applies, which is below the computed rating at both ends of the interval.
    ``envelope_limit`` says what limits the envelope's value; ``validity_flags`` lists the
    model-validity flags of the chart points behind the values."""
    confs = rated_configurations(chart, labels)
    radii = np.array(sorted({round(float(r), 9) for r in chart.loc[chart.curve != "manufacturer", "radius_m"]}))
    table = pd.DataFrame({"radius_m": radii,
                          "from_radius_m": np.r_[np.nan, radii[:-1]] if len(radii) else radii})
    flags = [[] for _ in radii]
    capped = [[] for _ in radii]
    static_rated = None
    for stem, _, rows in confs:
        at = rows.assign(_r=rows.radius_m.astype(float).round(9)).set_index("_r")
        rated = at["rated_load_kN"].astype(float).reindex(radii).to_numpy()
        rated = np.where(np.isfinite(rated), rated, np.nan)
        if stem == "static":
            static_rated = rated
        elif stem != "envelope" and static_rated is not None:
            above = rated > static_rated + 1e-9
            for i in np.flatnonzero(above):
                capped[i].append(stem)
            rated = np.where(above, static_rated, rated)
        stepped = np.fmin.accumulate(np.where(np.isnan(rated), np.inf, rated))
        stepped = np.where(np.isfinite(stepped) & ~np.isnan(rated), stepped, np.nan)
        kN = _floor(stepped, 0.1)
        table[f"{stem}_t"] = _floor(stepped / gravity_m_s2, 0.01)
        table[f"{stem}_kN"] = kN
        if stem == "envelope":
            table["envelope_limit"] = _limits(at, radii, rated, stepped, structural_limit_kN)
        if "validity" in at:
            for i, r in enumerate(radii):
                v = str(at["validity"].get(r, "ok"))
                if v not in ("ok", "", "nan") and stem not in capped[i]:
                    flags[i].append(f"{stem}: {v}")
    table["capped_at_static"] = ["; ".join(c) for c in capped]
    table["validity_flags"] = ["; ".join(f) for f in flags]
    t_cols = [c for c in table.columns if c.endswith("_t")]
    kn_cols = [c for c in table.columns if c.endswith("_kN")]
    rest = [c for c in table.columns if c not in t_cols + kn_cols + ["radius_m", "from_radius_m"]]
    return table[["radius_m", "from_radius_m", *t_cols, *kn_cols, *rest]]


def _limits(rows: pd.DataFrame, radii, rated, stepped, structural_limit_kN) -> list[str]:
    """What sets the envelope's printed value at each radius."""
    out = []
    governing = (rows["governing_curve"].reindex(radii).astype(str).to_numpy()
                 if "governing_curve" in rows else [""] * len(radii))
    for i in range(len(radii)):
        if np.isnan(rated[i]):
            out.append("not rated")
        elif stepped[i] < rated[i] - 1e-9:
            j = int(np.flatnonzero(np.isclose(rated[:i + 1], stepped[i]))[0])
            out.append(f"rating at {radii[j]:g} m (smaller radius)")
        elif structural_limit_kN is not None and math.isclose(rated[i], structural_limit_kN,
                                                              rel_tol=1e-9):
            out.append("structural limit")
        else:
            out.append(f"tipping ({governing[i]})" if governing[i] not in ("", "nan") else "tipping")
    return out


def rated_load_at(table: pd.DataFrame, radius_m: float, column: str = "envelope_t") -> float:
    """Read the rated chart at any radius by its step rule: the row of the smallest table radius
    ≥ ``radius_m``; NaN outside the table's radii (never interpolated, never extrapolated)."""
    r = table["radius_m"].to_numpy(float)
    if not len(r) or radius_m < r[0] - 1e-9 or radius_m > r[-1] + 1e-9:
        return float("nan")
    i = int(np.searchsorted(r, radius_m - 1e-9))
    return float(table[column].iloc[i])


def compare_charts(fresh: pd.DataFrame, stored: pd.DataFrame, tolerance_kN: float,
                   rel_tol: float = 0.005) -> list[str]:
    """Differences beyond max(tolerance, rel_tol · load) between two load charts."""
    key = ["curve", "motion", "direction", "motion_time_s", "radius_m"]

    problems = []

    def keyed(df, which):
        d = df.copy()
        d["direction"] = d["direction"].fillna("").astype(str)
        d["motion"] = motion_of(d)
        for c in ("motion_time_s", "radius_m", "tipping_load_kN", "rated_load_kN"):
            d[c] = pd.to_numeric(d[c], errors="coerce")
        d["motion_time_s"] = d["motion_time_s"].fillna(-1.0).round(6)
        d["radius_m"] = d["radius_m"].round(6)
        d = d.set_index(key)
        dup = d.index.duplicated()
        for k in d.index[dup].unique():
            problems.append(f"chart point {k} appears more than once in the {which} chart")
        return d[~dup]

    a, b = keyed(fresh, "new"), keyed(stored, "stored")
    missing = a.index.symmetric_difference(b.index)
    for k in missing:
        problems.append(f"chart point {k} is in only one of the two charts")
    for k in a.index.intersection(b.index):
        for col in ("tipping_load_kN", "rated_load_kN"):
            x, y = float(a.loc[k, col]), float(b.loc[k, col])
            if np.isnan(x) and np.isnan(y):
                continue
            if not (np.isfinite(x) and np.isfinite(y)) or abs(x - y) > max(tolerance_kN, rel_tol * abs(y)):
                problems.append(f"{col} at {k}: {x:.3f} now, {y:.3f} stored")
    return problems
