"""``outrigger_loads.csv``: the largest pad force and ground pressure per chart radius, slewing
sector and curve, at the chart's rated load (docs/lift_planning.md §1, §2).

Per radius R and sector the load is the published rated load at R (``rated_chart.csv``,
envelope column: the one rated load every output quotes; the boom over the front), but at most
the sector's static rating (:func:`sector_loads`): the largest load the chart allows in the
sector. Hook block and rigging are part of it, as of every chart load. Per sector (front,
left, rear, right, 360 or the ``--slew`` list) and curve:

* ``static``: the rigid crane at rest (closed form over the sector, :mod:`.outriggers`);
* every dynamic curve of the chart (motion definition, time, direction): the run at that load,
  its pad forces at every output step and every slew angle of the sector (the luffing
  dynamics do not depend on ψ on a level stand, docs/slewing.md). A full-range run counts at
  the steps with θ ≥ θ_R (the part of the motion the chart point at R stands for, as the
  chart's own criterion); an operator motion (start / stop / LMI stop at R) over the whole run;
* with ``--slew-motion``: the slew through ``slewing.from_to_deg`` per slew time (its own
  sector), its pad forces at the slew angle of each instant;
* ``envelope``: the largest of them, the governing curve named.

Where that load tips the crane somewhere in a sector in a motion (the planar chart rates the
boom over the front; a sector's dynamics are charted by ``--slew``), the row says so and has no
pad forces.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..model.pads import PAD_NAMES, bearing_areas_m2, pad_support_from_config
from .outriggers import carrier_load, pad_extremes, static_carrier_load
from .slewing import Sector, footprint_from_config, parse_slew, standard_sectors

OUTRIGGER_COLUMNS = [
    "sector", "slew_from_deg", "slew_to_deg", "curve", "motion", "direction", "motion_time_s",
    "radius_m", "theta_deg", "load_kN", "load_basis", "max_pad_force_kN", "max_pad", "psi_at_max_deg",
    "t_at_max_s", "min_pad_force_kN", "min_pad", "psi_at_min_deg", "pad_lifts",
    "bearing_area_m2", "max_pressure_kPa", "max_pressure_pad", "allowed_pressure_kPa",
    "required_mat_area_m2", "required_mat_side_m", "ground", "status", "governing_curve"]
DEFAULT_SECTORS = "front,left,rear,right,360"
TIPS = "tips in this sector at this load"
RATED_BASIS = "rated_chart.csv"
TEXT_COLUMNS = ("max_pad", "min_pad", "max_pressure_pad", "ground", "status", "governing_curve",
                "motion", "direction", "load_basis")


def outrigger_problems(cfg, option: str = "--outriggers") -> list[str]:
    """What a config lacks for the pad forces (one line each), else []."""
    if cfg.footprint is None:
        return [f"{option}: the config has no footprint section (the four jacks in plan and "
                f"the slewing weight split; docs/lift_planning.md)"]
    gr = getattr(cfg, "ground", None)
    if gr is not None and gr.tilt_percent > 0:
        return [f"ground.tilt_percent: {gr.tilt_percent:g}: {option} computes the dynamic pad "
                f"forces for a level stand only (on a slope the luffing motion changes with the "
                f"slew angle, as for --slew; docs/load_cases.md §2); use 0"]
    return []


def sectors_of(cfg, slew: str | None) -> list[Sector]:
    """The sectors of the table: ``--slew``'s, else front, left, rear, right and 360."""
    return parse_slew(slew or DEFAULT_SECTORS, footprint_from_config(cfg))


def _rows(s: Sector, ex, base: dict, radii, theta, loads, basis, t_of=None, areas=None,
          allowed=None) -> list[dict]:
    """One row per radius of one sector and curve from its :class:`PadExtremes`."""
    rows = []
    for i, r in enumerate(radii):
        row = dict(base, sector=s.name, slew_from_deg=s.range_deg[0], slew_to_deg=s.range_deg[1],
                   radius_m=r, theta_deg=math.degrees(theta[i]), load_kN=loads[i],
                   load_basis=basis[i])
        if ex.tips[i] or not np.isfinite(ex.max_N[i]):
            rows.append(dict(row, status=TIPS if ex.tips[i] else "no pad forces",
                             pad_lifts=False, ground=""))
            continue
        fmax = float(ex.max_N[i])
        row.update(max_pad_force_kN=fmax / 1e3, max_pad=PAD_NAMES[int(ex.max_pad[i])],
                   psi_at_max_deg=math.degrees(ex.max_psi_rad[i]),
                   t_at_max_s=t_of(i, int(ex.max_step[i])) if t_of else np.nan,
                   min_pad_force_kN=float(ex.min_N[i]) / 1e3, min_pad=PAD_NAMES[int(ex.min_pad[i])],
                   psi_at_min_deg=math.degrees(ex.min_psi_rad[i]), pad_lifts=bool(ex.lifts[i]),
                   status="ok")
        row.update(_ground(fmax, ex, i, areas, allowed))
        rows.append(row)
    return rows


def sector_loads(crane, fp, sector: Sector, theta, rated_kN) -> tuple[np.ndarray, list[str]]:
    """The load of the table per radius in a sector: the chart's rated load, but at most the
    sector's static rating (the chart's rating rule on the static tipping load over the
    sector, the step rule and rounding of rated_chart.csv; docs/slewing.md): the largest load
    the chart allows there; and which of the two it is."""
    from .slewing import static_sector_tipping_kN
    from .tipping import rated_load_kN

    ch = crane.cfg.chart
    tip = static_sector_tipping_kN(crane.model, fp, sector, theta)
    rated = np.asarray(rated_load_kN(tip, ch.safety_factor, ch.stability_percent,
                                     ch.structural_limit_kN), float)
    stepped = np.floor(np.fmin.accumulate(np.where(np.isfinite(rated), rated, np.inf)) * 10 + 1e-9) / 10
    loads = np.minimum(rated_kN, stepped)
    basis = [RATED_BASIS if c >= w - 1e-9 else f"static rating of sector {sector.name}"
             for w, c in zip(rated_kN, loads)]
    return loads, basis


def _ground(fmax, ex, i, areas, allowed) -> dict:
    """Bearing pressure under the pads and the mat size needed (uniform pressure under a mat
    stiff enough to spread the pad force; docs/lift_planning.md §2)."""
    out = dict(ground="")
    if areas is not None:
        out.update(bearing_area_m2=float(areas[int(ex.max_pad[i])]),
                   max_pressure_kPa=float(ex.max_kPa[i]),
                   max_pressure_pad=PAD_NAMES[int(ex.max_kPa_pad[i])])
    if allowed is not None:
        need = fmax / (allowed * 1e3)
        out.update(allowed_pressure_kPa=allowed, required_mat_area_m2=need,
                   required_mat_side_m=math.sqrt(need))
        if areas is not None:
            out["ground"] = "ok" if ex.max_kPa[i] <= allowed else "exceeds the allowed pressure"
    return out


def outrigger_table(crane, chart: pd.DataFrame, radii_m, loads_kN, slew: str | None = None) -> pd.DataFrame:
    """The rows of ``outrigger_loads.csv`` (module docstring) for a :class:`plan.BuiltCrane`,
    its assembled ``chart`` and the published rated load per radius."""
    from ..dynamics.simulate import output_times_s, settings_from_config
    from .operator_curves import operator_settings
    from .sectors import slew_axis_loads

    cfg, model = crane.cfg, crane.run_model
    fp, sup = footprint_from_config(cfg), pad_support_from_config(cfg)
    areas = bearing_areas_m2(cfg)
    allowed = cfg.pads.allowed_pressure_kPa if getattr(cfg, "pads", None) is not None else None
    sectors = sectors_of(cfg, slew)
    keep = [i for i, w in enumerate(loads_kN) if np.isfinite(w) and w > 0]
    radii = np.array([radii_m[i] for i in keep], float)
    rated = np.array([loads_kN[i] for i in keep], float)
    if not len(radii):
        return pd.DataFrame(columns=OUTRIGGER_COLUMNS)
    theta = model.geometry.theta_at_radius(radii)
    opts = dict(areas=areas, allowed=allowed)
    per_sector = {s.name: sector_loads(crane, fp, s, theta, rated) for s in sectors}
    rows = []
    for s in sectors:  # the config's crane at rest, closed form over the sector
        loads, basis = per_sector[s.name]
        static = static_carrier_load(crane.model, fp, theta, loads)
        rows += _rows(s, pad_extremes(sup, fp, static, s, areas), dict(curve="static"), radii,
                      theta, loads, basis, **opts)
    dyn = chart[chart.curve == "dynamic"]
    curves = sorted({(str(m) or "full", str(d), float(T)) for m, d, T in
                     zip(dyn.motion, dyn.direction, dyn.motion_time_s)},
                    key=lambda k: (k[0] != "full", k[0], k[1] != "up", -k[2]))
    for kind, d, T in curves:
        runs = {}  # (radius index, load): one run serves every sector of that load

        def run(i, w):
            if (i, w) not in runs:
                st = (settings_from_config(cfg, motion_time_s=T, direction=d) if kind == "full"
                      else operator_settings(cfg, kind, T, theta[i]))
                th_t, V, M = slew_axis_loads(model, st, [w])
                steps = (th_t >= theta[i] - 1e-12)[None] if kind == "full" else None
                runs[(i, w)] = (output_times_s(model, st), carrier_load(fp, V, M), steps)
            return runs[(i, w)]

        base = dict(curve="dynamic", motion=kind, direction=d, motion_time_s=T)
        for s in sectors:
            loads, basis = per_sector[s.name]
            got = [run(i, float(w)) for i, w in enumerate(loads)]
            ex = _stack([pad_extremes(sup, fp, load, s, areas, steps) for _, load, steps in got])
            rows += _rows(s, ex, base, radii, theta, loads, basis,
                          lambda i, k: float(got[i][0][k]), **opts)
    rows += _slewing_rows(crane, chart, fp, sup, radii, theta, rated, opts)
    df = pd.DataFrame(rows)
    df = pd.concat([df, _envelope(df)], ignore_index=True)
    for c in OUTRIGGER_COLUMNS:
        if c not in df:
            df[c] = np.nan if c not in TEXT_COLUMNS else ""
    df = df.sort_values("sector", key=lambda c: c.map({s.name: k for k, s in enumerate(sectors)}),
                        kind="stable")
    return df[OUTRIGGER_COLUMNS].reset_index(drop=True)


def _slewing_rows(crane, chart, fp, sup, radii, theta, rated, opts) -> list[dict]:
    """The slewing motion's rows (``sweep --slew-motion``, docs/slewing_motion.md): per slew time
    and radius the slew at the load of its slew range (its own sector) over its run."""
    from .outriggers import run_extremes, slew_pad_forces_N

    slews = chart[chart.curve == "slewing"]
    if not len(slews) or getattr(crane.cfg, "slewing", None) is None:
        return []
    a, b = (math.radians(x) for x in crane.cfg.slewing.from_to_deg)
    s = Sector(f"slew {math.degrees(a):g}-{math.degrees(b):g}deg", min(a, b), max(a, b))
    loads, basis = sector_loads(crane, fp, s, theta, rated)
    rows = []
    for T in sorted({float(t) for t in slews.motion_time_s}, reverse=True):
        runs = [slew_pad_forces_N(crane, fp, sup, r, T, a, b, w) for r, w in zip(radii, loads)]
        ex = _stack([run_extremes(F, psi, opts["areas"]) for _, psi, F, _ in runs])
        rows += _rows(s, ex, dict(curve="slewing", motion="slew", direction=s.name[len("slew "):],
                                  motion_time_s=T), radii, theta, loads, basis,
                      lambda i, k: float(runs[i][0][k]), **opts)
    return rows


def _stack(exts):
    """PadExtremes of one radius each -> one PadExtremes over the radii."""
    from .outriggers import PadExtremes

    fields = PadExtremes.__dataclass_fields__
    return PadExtremes(**{f: (None if getattr(exts[0], f) is None else
                              np.concatenate([np.atleast_1d(getattr(e, f)) for e in exts]))
                          for f in fields})


def _envelope(df: pd.DataFrame) -> pd.DataFrame:
    """Per sector and radius: the row of the largest pad force over the curves that stand,
    its curve named; the curves that tip the crane there are named in its status (no curve
    stands: the first that tips)."""
    out = []
    for _, g in df.groupby(["sector", "radius_m"], sort=False):
        ok = g[g.status == "ok"]
        tipped = g[g.status != "ok"]
        if not len(ok):
            pick, status = tipped.iloc[0], tipped.iloc[0].status
        else:
            pick = ok.loc[ok.max_pad_force_kN.astype(float).idxmax()]
            status = "ok" if not len(tipped) else (
                f"{TIPS} in: " + "; ".join(_curve_name(r) for _, r in tipped.iterrows()))
        out.append(dict(pick) | dict(curve="envelope", motion="", direction="", motion_time_s=np.nan,
                                     governing_curve=_curve_name(pick), status=status))
    return pd.DataFrame(out)


def _curve_name(row) -> str:
    if row.curve == "static":
        return "static"
    if row.curve == "slewing":
        return f"slewing {row.direction} in {float(row.motion_time_s):g} s"
    return f"dynamic {float(row.motion_time_s):g} s {row.direction}, {row.motion}"


def figure_meta(crane, df: pd.DataFrame, psi_step_deg: float = 1.0) -> dict:
    """What ``outrigger_loads.png`` shows beside the table: the four pad forces at rest over
    ψ at the radius of the largest static pad force, the sectors' edges and the notes."""
    from .outriggers import static_pad_forces_N

    cfg, model = crane.cfg, crane.model
    fp, sup = footprint_from_config(cfg), pad_support_from_config(cfg)
    st = df[(df.curve == "static") & (df.status == "ok")]
    meta = dict(crane_name=cfg.name, notes=notes(cfg, df))
    if len(st):
        row = st.loc[st.max_pad_force_kN.astype(float).idxmax()]
        psi = np.arange(0.0, 360.0 + 1e-9, psi_step_deg)
        F = static_pad_forces_N(model, fp, sup, math.radians(row.theta_deg), float(row.load_kN),
                                np.radians(psi)) / 1e3
        meta.update(psi_deg=psi, psi_forces_kN=F, psi_radius_m=float(row.radius_m),
                    psi_load_kN=float(row.load_kN))
    meta["sector_edges_deg"] = {n: s.range_deg for n, s in standard_sectors(fp).items() if n != "360"}
    pads = getattr(cfg, "pads", None)
    areas = bearing_areas_m2(cfg)
    if pads is not None and pads.allowed_pressure_kPa is not None and areas is not None:
        meta["allowed_force_kN"] = float(pads.allowed_pressure_kPa * areas.min())
    if areas is not None and np.allclose(areas, areas[0]):
        meta["bearing_area_m2"] = float(areas[0])
    return meta


def notes(cfg, df: pd.DataFrame) -> list[str]:
    """The assumptions and findings printed under the figure (and in the report)."""
    pads = getattr(cfg, "pads", None)
    support = ("four elastic pads of the given stiffnesses (pads.stiffness_N_per_m)"
               if pads is not None and pads.support == "given_stiffness"
               else "four elastic pads of equal stiffness")
    out = [f"Rigid carrier on {support}; a pad that would pull lifts off and the other three "
           f"carry the load (docs/lift_planning.md). Load per radius and sector: the rated load "
           f"of rated_chart.csv (the boom over the front; hook block and rigging are part of "
           f"it), at most the sector's static rating. At rest: the rigid crane, rope vertical; "
           f"all curves: the largest over the chart's motions at that load (a full-range run at "
           f"radii <= R, an operator motion over its run)."]
    env = df[df.curve == "envelope"]
    tipped = df[(df.curve != "envelope") & (df.status != "ok")]
    if len(tipped):
        per = {}
        for _, r in tipped.iterrows():
            per.setdefault((r.sector, _curve_name(r)), []).append(f"{r.radius_m:g}")
        out.append("x: at that load the crane tips in the sector in "
                   + "; ".join(f"{c} ({k}, R = {', '.join(v)} m)" for (k, c), v in per.items())
                   + ": the chart does not cover that there (chart the sector with --slew); the "
                   "point is the largest pad force of the curves that stand.")
    areas = bearing_areas_m2(cfg)
    if pads is not None and areas is not None:
        sizes = (pads.bearing_sizes_m or [pads.bearing_size_m] * 4)
        out.append("Bearing size per pad (m): " + ", ".join(
            f"{n.replace('_', ' ')} {a:g} x {b:g}" for n, (a, b) in zip(PAD_NAMES, sizes))
                   + "; uniform pressure under each (a mat stiff enough to spread the force).")
    if pads is not None and pads.allowed_pressure_kPa is not None:
        ok = env[env.status == "ok"]
        need = ok.required_mat_side_m.astype(float).max() if len(ok) else float("nan")
        out.append(f"Allowed bearing pressure {pads.allowed_pressure_kPa:g} kPa: a square mat of "
                   f"at least {need:.2f} m under every pad carries the largest pad force here.")
    return out


def manifest_entry(cfg, df: pd.DataFrame) -> dict:
    """The manifest's ``outrigger_loads``: the support assumption, the load, the sectors."""
    pads = getattr(cfg, "pads", None)
    env = df[df.curve == "envelope"]
    return dict(support=pads.support if pads is not None else "equal_stiffness",
                load="the rated load of rated_chart.csv at each radius",
                sectors={n: [float(a), float(b)] for n, a, b in
                         env[["sector", "slew_from_deg", "slew_to_deg"]].drop_duplicates().itertuples(index=False)},
                allowed_pressure_kPa=pads.allowed_pressure_kPa if pads is not None else None,
                largest_pad_force_kN=float(env.max_pad_force_kN.astype(float).max())
                if env.max_pad_force_kN.notna().any() else None)
