"""``crane-chart lift-check``: one lift as a planner writes it, checked against the crane's
rating for every case the chart covers (docs/lift_planning.md §3).

The load is the load plus the hook block, the slings and the rigging (ASME B30.5 §5-1.1.1
counts "the weight of all auxiliary handling devices such as lower load block, hooks, and
slings" as part of the load). Per radius of the lift's path (its radii and the chart radii
between them) and per case:

* ``static``: the crane at rest, the lowest tipping load over the lift's slew range (closed
  form: :func:`~flexcrane_cli.charts.slewing.static_sector_tipping_kN`, or eq. (21)'s
  :func:`~flexcrane_cli.charts.tipping.static_tipping_load_N` without a footprint);
* each luffing motion of ``chart.covered_motions`` (full range, start at R, stop at R, LMI stop)
  in its direction(s), at each luffing time the operator will use: the dynamic tipping load,
  the crane tipping about any footprint edge anywhere in the slew range (the planar chart's
  search, :func:`~flexcrane_cli.charts.tipping.dynamic_tipping_loads`, on the slew range's
  lowest equivalent edge reaction; rigid boom: exact from two loads);
* with a slew time: the slew through the lift's slew range with the load swinging
  (:func:`~flexcrane_cli.charts.slew_chart.slew_point`).

The rated load of a case is the chart's rule on its tipping load (chart.safety_factor,
stability_percent or rating_preset; capped at chart.structural_limit_kN), its utilisation
load / rated. **GO** when every utilisation is at most 100 %, no run at the lift's load has a
slack rope or lifts the rear jacks (F_B ≤ 0) and, with pads.allowed_pressure_kPa and a bearing
size, the ground pressure is allowed; **NO-GO** otherwise, naming why. The model-validity flags
of the runs (large swing, large deflection, buckling ratio) are shown beside the verdict. The pad forces are those of
the lift's own load (at rest and in every run), the largest over the slew range.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from .slewing import Sector

#: Exit codes of ``crane-chart lift-check`` (docs/lift_planning.md §3).
EXIT_GO, EXIT_NO_GO = 0, 3
#: Validity flags of the lift's runs that make it NO-GO: the crane itself fails. The others
#: (large_swing, large_deflection, buckling: the model's own limits) are shown beside the
#: verdict, as the rated chart marks its flagged values.
NO_GO_FLAGS = ("slack_rope", "rear_tipping")
_INSIDE = 1e-9  # an operator motion's whole run counts (as charts.operator_curves)
OVER_FRONT = "over the front"


@dataclass(frozen=True)
class LiftPlan:
    """One lift: loads in kN, the radius path (from, to), the slew range, the motion times."""

    load_kN: float
    hook_block_kN: float = 0.0
    slings_kN: float = 0.0
    rigging_kN: float = 0.0
    radius_from_m: float = 0.0
    radius_to_m: float = 0.0
    slew: str | None = None  # parse_slew text of one sector (None: the boom over the front)
    luffing_times_s: tuple = ()
    slew_time_s: float | None = None
    description: str = ""
    mat_size_m: tuple | None = None  # the mat under every pad for this lift (else pads.bearing_*)
    allowed_pressure_kPa: float | None = None  # the site's (else pads.allowed_pressure_kPa)

    @property
    def total_kN(self) -> float:
        """The load the crane lifts: the standards count the hook block, slings and rigging."""
        return self.load_kN + self.hook_block_kN + self.slings_kN + self.rigging_kN


#: The keys of a lift file and the options that override them.
LIFT_KEYS = {"load_kN": "--load", "hook_block_kN": "--hook-block", "slings_kN": "--slings",
             "rigging_kN": "--rigging", "radius_m": "--radius", "slew": "--slew",
             "luffing_time_s": "--luffing-time", "slew_time_s": "--slew-time",
             "mat_size_m": "--mat-size", "allowed_pressure_kPa": "--allowed-pressure",
             "description": None}


def _number(value, key: str, problems: list, positive: bool = False):
    try:
        if isinstance(value, bool):
            raise ValueError
        x = float(value)
    except (TypeError, ValueError):
        problems.append(f"{key}: {value!r}: expected a number")
        return None
    if not math.isfinite(x) or (x <= 0 if positive else x < 0):
        problems.append(f"{key}: {value!r}: must be {'> 0' if positive else '>= 0'}")
        return None
    return x


def _radius_path(value, key: str, problems: list):
    """``10`` or ``8:12`` (from:to) -> (from, to)."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        r = _number(value, key, problems, positive=True)
        return (r, r) if r is not None else None
    parts = str(value).split(":")
    if len(parts) not in (1, 2):
        problems.append(f"{key}: {value!r}: a radius in m (10) or a path FROM:TO (8:12)")
        return None
    vals = [_number(p.strip(), key, problems, positive=True) for p in parts]
    if any(v is None for v in vals):
        return None
    return (vals[0], vals[-1])


def lift_plan(cfg, data: dict, names: dict | None = None):
    """A checked :class:`LiftPlan` from a lift file's mapping (or options: the same keys);
    ConfigError with one line per problem, named by the option (``names``) or the key."""
    from ..config.messages import ConfigError
    from .slewing import footprint_from_config, parse_slew

    names = names or {}
    name = lambda k: names.get(k) or k  # noqa: E731
    problems: list[str] = []
    unknown = [k for k in data if k not in LIFT_KEYS]
    if unknown:
        raise ConfigError([f"{unknown[0]}: unknown key of a lift; allowed: {', '.join(LIFT_KEYS)}"])
    if data.get("load_kN") is None:
        problems.append(f"{name('load_kN')}: missing: the load to lift in kN (without hook block "
                        f"and rigging, given apart)")
    load = _number(data["load_kN"], name("load_kN"), problems, True) if data.get("load_kN") is not None else None
    parts = {k: _number(data.get(k) or 0.0, name(k), problems) for k in
             ("hook_block_kN", "slings_kN", "rigging_kN")}
    if data.get("radius_m") is None:
        problems.append(f"{name('radius_m')}: missing: the radius in m (or a path FROM:TO)")
        path = None
    else:
        path = _radius_path(data["radius_m"], name("radius_m"), problems)
    times = data.get("luffing_time_s")
    if times is None:
        times = list(cfg.motion.times_s)
    elif not isinstance(times, (list, tuple)):
        times = [t for t in str(times).split(",") if t.strip()] if isinstance(times, str) else [times]
    luffing = tuple(t for t in (_number(t, name("luffing_time_s"), problems, True) for t in times)
                    if t is not None)
    slew_time = (None if data.get("slew_time_s") is None
                 else _number(data["slew_time_s"], name("slew_time_s"), problems, True))
    slew = data.get("slew")
    if slew is not None:
        if cfg.footprint is None:
            problems.append(f"{name('slew')}: {slew!r}: the config has no footprint section (the "
                            f"jacks in plan); without it a lift is checked over the front only")
        else:
            try:
                sectors = parse_slew(str(slew), footprint_from_config(cfg))
            except ValueError as exc:
                problems.append(f"{name('slew')}: {exc}")
            else:
                if len(sectors) != 1:
                    problems.append(f"{name('slew')}: {slew!r}: one slew range (front, 360, 90 or "
                                    f"30:120), not {len(sectors)}")
    if slew_time is not None:
        from .slew_chart import slew_problems

        problems += [p.replace("--slew-motion", name("slew_time_s")) for p in
                     slew_problems(cfg, name("slew_time_s"))]
        if slew is None or (slew is not None and ":" not in str(slew) and str(slew) not in
                            ("front", "left", "rear", "right", "360")):
            problems.append(f"{name('slew_time_s')}: {slew_time:g}: a slew needs a slew range "
                            f"({name('slew')} FROM:TO in deg, or a sector name)")
    mat = None
    if data.get("mat_size_m") is not None:
        mat = _mat_size(data["mat_size_m"], name("mat_size_m"), problems)
    allowed = (None if data.get("allowed_pressure_kPa") is None else
               _number(data["allowed_pressure_kPa"], name("allowed_pressure_kPa"), problems, True))
    if (mat is not None or allowed is not None) and cfg.footprint is None:
        problems.append(f"{name('mat_size_m' if mat is not None else 'allowed_pressure_kPa')}: the "
                        f"config has no footprint section: no pad forces without the jacks in plan")
    if problems:
        raise ConfigError(problems)
    if path is not None:
        _check_radii(cfg, path, name("radius_m"))
    return LiftPlan(load, parts["hook_block_kN"], parts["slings_kN"], parts["rigging_kN"],
                    path[0], path[1], None if slew is None else str(slew), luffing, slew_time,
                    str(data.get("description") or ""), mat, allowed)


def _mat_size(value, key: str, problems: list):
    """``1.2`` (square), ``1.2x0.9`` or [1.2, 0.9] (m) -> (length, width)."""
    parts = (list(value) if isinstance(value, (list, tuple)) else
             str(value).lower().replace("x", " ").replace(",", " ").split())
    vals = [_number(p, key, problems, positive=True) for p in parts] if 1 <= len(parts) <= 2 else None
    if vals is None:
        problems.append(f"{key}: {value!r}: a mat's side in m (1.2) or LENGTHxWIDTH (1.2x0.9)")
        return None
    if any(v is None for v in vals):
        return None
    return (vals[0], vals[-1])


def _check_radii(cfg, path, key: str) -> None:
    """The path lies inside the working range (the chart's radii checks)."""
    from ..config.messages import ConfigError
    from ..geometry.linkage import CraneGeometry

    geo = CraneGeometry.from_config(cfg)
    lo, hi = cfg.motion.working_range_deg
    r_lo, r_hi = (float(geo.radius_m(math.radians(a))) for a in (hi, lo))
    for r in path:
        if not r_lo < r < r_hi:
            raise ConfigError([f"{key}: {r:g}: a radius inside the working range, {r_lo:.2f} < R "
                               f"< {r_hi:.2f} m"])


@dataclass
class Case:
    """One case of the check at one radius: its tipping and rated load, the lift's load, the
    validity flags of its run at that load and the pad forces there."""

    name: str
    radius_m: float
    tipping_load_kN: float
    rated_load_kN: float
    load_kN: float
    flags: list = field(default_factory=list)
    max_pad_force_kN: float = math.nan
    max_pad: str = ""
    psi_at_max_deg: float = math.nan
    max_pressure_kPa: float = math.nan

    @property
    def utilisation(self) -> float:
        """The lift's load over the case's rated load (1 = 100 %)."""
        return self.load_kN / self.rated_load_kN if self.rated_load_kN > 0 else math.inf

    @property
    def tipping_factor(self) -> float:
        """The case's tipping load over the lift's load (> 1: the crane stands)."""
        return self.tipping_load_kN / self.load_kN


@dataclass
class LiftCheck:
    """The verdict of one lift (``crane-chart lift-check``; docs/lift_planning.md §3)."""

    crane_name: str
    plan: LiftPlan
    sector: Sector
    cases: list
    rating: str
    reasons: list
    allowed_pressure_kPa: float | None = None
    required_mat_side_m: float | None = None
    boom: str = ""
    gravity_m_s2: float = 9.81

    @property
    def go(self) -> bool:
        return not self.reasons

    @property
    def verdict(self) -> str:
        return "GO" if self.go else "NO-GO"

    @property
    def exit_code(self) -> int:
        return EXIT_GO if self.go else EXIT_NO_GO

    @property
    def governing(self) -> Case:
        return max(self.cases, key=lambda c: (c.utilisation, -c.tipping_load_kN))

    @property
    def utilisation(self) -> float:
        return self.governing.utilisation

    @property
    def stability_margin(self) -> float:
        """The lowest tipping load of all cases over the lift's load (> 1: it stands)."""
        return min(c.tipping_factor for c in self.cases)

    @property
    def largest_pad(self) -> Case | None:
        with_pads = [c for c in self.cases if np.isfinite(c.max_pad_force_kN)]
        return max(with_pads, key=lambda c: c.max_pad_force_kN) if with_pads else None

    @property
    def flags(self) -> list[str]:
        return sorted({f"{c.name} at {c.radius_m:g} m: {f}" for c in self.cases for f in c.flags})

    def to_dict(self) -> dict:
        """The check as JSON-ready data (``--json``)."""
        p, g, pad = self.plan, self.governing, self.largest_pad
        num = lambda x: None if x is None or not np.isfinite(x) else round(float(x), 6)  # noqa: E731
        return dict(
            verdict=self.verdict, go=self.go, reasons=list(self.reasons), crane=self.crane_name,
            boom=self.boom, description=p.description,
            load_kN=dict(load=p.load_kN, hook_block=p.hook_block_kN, slings=p.slings_kN,
                         rigging=p.rigging_kN, total=p.total_kN),
            radius_m=dict(start=p.radius_from_m, end=p.radius_to_m),
            slew_deg=list(self.sector.range_deg), slew=self.sector.name,
            luffing_times_s=list(p.luffing_times_s), slew_time_s=p.slew_time_s,
            rating=self.rating, utilisation_percent=num(100 * self.utilisation),
            governing=dict(case=g.name, radius_m=g.radius_m, rated_load_kN=num(g.rated_load_kN),
                           tipping_load_kN=num(g.tipping_load_kN)),
            stability_margin=num(self.stability_margin),
            largest_pad=None if pad is None else dict(
                force_kN=num(pad.max_pad_force_kN), pad=pad.max_pad, case=pad.name,
                radius_m=pad.radius_m, psi_deg=num(pad.psi_at_max_deg),
                pressure_kPa=num(max((c.max_pressure_kPa for c in self.cases
                                      if np.isfinite(c.max_pressure_kPa)), default=math.nan)),
                allowed_pressure_kPa=self.allowed_pressure_kPa,
                required_mat_side_m=num(self.required_mat_side_m)),
            validity_flags=self.flags,
            cases=[dict(case=c.name, radius_m=c.radius_m, tipping_load_kN=num(c.tipping_load_kN),
                        rated_load_kN=num(c.rated_load_kN), utilisation_percent=num(100 * c.utilisation),
                        max_pad_force_kN=num(c.max_pad_force_kN), max_pad=c.max_pad,
                        psi_at_max_deg=num(c.psi_at_max_deg), max_pressure_kPa=num(c.max_pressure_kPa),
                        flags=list(c.flags)) for c in self.cases])


def path_radii(plan: LiftPlan, chart_radii) -> list[float]:
    """The radii a lift is checked at: its path's ends and the chart radii between them."""
    lo, hi = sorted((plan.radius_from_m, plan.radius_to_m))
    return sorted({lo, hi} | {float(r) for r in chart_radii if lo < r < hi})


def lift_sector(cfg, plan: LiftPlan) -> Sector:
    """The lift's slew range (default: the boom over the front, ψ = 0)."""
    from .slewing import footprint_from_config, parse_slew

    if plan.slew is None:
        return Sector(OVER_FRONT, 0.0, 0.0)
    return parse_slew(plan.slew, footprint_from_config(cfg))[0]


def check_lift(crane, plan: LiftPlan) -> LiftCheck:
    """Every case of the module docstring for a :class:`plan.BuiltCrane` and a checked plan."""
    from ..model.pads import bearing_areas_m2, pad_support_from_config
    from .chart import boom_text, rating_basis
    from .coverage import chart_definitions, definition_directions, definition_labels
    from .outriggers import static_carrier_load
    from .slewing import footprint_from_config, static_sector_tipping_kN
    from .tipping import rated_load_kN, static_tipping_load_N

    cfg, model = crane.cfg, crane.run_model
    ch = cfg.chart
    fp = footprint_from_config(cfg) if cfg.footprint is not None else None
    sup = pad_support_from_config(cfg) if fp is not None else None
    areas = bearing_areas_m2(cfg) if fp is not None else None
    if plan.mat_size_m is not None:  # the lift's mats under every pad
        areas = np.full(4, plan.mat_size_m[0] * plan.mat_size_m[1])
    sector = lift_sector(cfg, plan)
    W = plan.total_kN
    radii = path_radii(plan, ch.radii_m)
    theta = model.geometry.theta_at_radius(np.array(radii))

    def rated(w):
        return float(rated_load_kN(np.array([w]), ch.safety_factor, ch.stability_percent,
                                   ch.structural_limit_kN)[0])

    def with_pads(case, ext, k=0):
        if ext is not None and np.isfinite(ext.max_N[k]):
            from ..model.pads import PAD_NAMES

            case.max_pad_force_kN = float(ext.max_N[k]) / 1e3
            case.max_pad = PAD_NAMES[int(ext.max_pad[k])]
            case.psi_at_max_deg = math.degrees(float(ext.max_psi_rad[k]))
            if ext.max_kPa is not None:
                case.max_pressure_kPa = float(ext.max_kPa[k])
        return case

    cases = []
    static = (static_sector_tipping_kN(crane.model, fp, sector, theta) if fp is not None
              else static_tipping_load_N(crane.model, theta) / 1e3)
    rest = None
    if fp is not None:
        from .outriggers import pad_extremes

        rest = pad_extremes(sup, fp, static_carrier_load(crane.model, fp, theta, np.full(len(radii), W)),
                            sector, areas)
    for i, r in enumerate(radii):
        cases.append(with_pads(Case("static (at rest)", r, float(static[i]), rated(static[i]), W),
                               rest, i))
    labels = definition_labels(cfg)
    for T in plan.luffing_times_s:
        for kind in chart_definitions(cfg):
            for d in definition_directions(cfg, kind):
                for r, th in zip(radii, theta):
                    cases.append(_luffing_case(crane, fp, sup, areas, sector, kind, d, T, r, th, W,
                                               f"luffing {d} in {T:g} s, {labels[kind]}", rated,
                                               with_pads))
    if plan.slew_time_s is not None:
        for r in radii:
            cases.append(_slew_case(crane, fp, sup, areas, sector, plan.slew_time_s, r, W, rated))
    reasons = []
    for c in cases:
        if c.utilisation > 1.0 + 1e-12:
            reasons.append(f"{100 * c.utilisation:.1f} % of the rated load {c.rated_load_kN:.2f} kN "
                           f"({c.name}, R = {c.radius_m:g} m)"
                           + (": the crane tips" if c.tipping_factor <= 1.0 else ""))
    out = LiftCheck(cfg.name, plan, sector, cases, rating_basis(ch)["text"], reasons,
                    boom=boom_text(cfg, model.rigid), gravity_m_s2=cfg.gravity_m_s2)
    physical = [f for f in out.flags if f.rsplit(": ", 1)[-1] in NO_GO_FLAGS]
    if physical:
        reasons.append("at the lift's load " + "; ".join(physical) + " (a slack rope snatches the "
                       "load; F_B <= 0 tips the crane backwards; docs/model.md §7)")
    pads = getattr(cfg, "pads", None)
    allowed = plan.allowed_pressure_kPa or (pads.allowed_pressure_kPa if pads is not None else None)
    out.allowed_pressure_kPa = allowed
    big = out.largest_pad
    if allowed is not None and big is not None:
        out.required_mat_side_m = math.sqrt(big.max_pad_force_kN / allowed)
        worst = max((c for c in cases if np.isfinite(c.max_pressure_kPa)),
                    key=lambda c: c.max_pressure_kPa, default=None)
        if worst is not None and worst.max_pressure_kPa > allowed:
            reasons.append(f"ground pressure {worst.max_pressure_kPa:.0f} kPa above the allowed "
                           f"{allowed:g} kPa ({worst.name}, R = {worst.radius_m:g} m): a mat of "
                           f"at least {out.required_mat_side_m:.2f} m x {out.required_mat_side_m:.2f} m "
                           f"under every pad")
    return out


def _luffing_case(crane, fp, sup, areas, sector, kind, direction, T, r, th, W, name, rated,
                  with_pads) -> Case:
    """One luffing motion at one radius: its tipping load over the slew range, and its run at
    the lift's load W (validity flags, pad forces)."""
    from ..dynamics.simulate import settings_from_config, simulate
    from .operator_curves import operator_settings

    cfg, model = crane.cfg, crane.run_model
    st = (settings_from_config(cfg, motion_time_s=T, direction=direction) if kind == "full"
          else operator_settings(cfg, kind, T, th))
    r_eval = r if kind == "full" else r * (1 + _INSIDE)
    w_tip = dynamic_tipping_kN(crane, st, r, r_eval, fp, sector)
    run = simulate(model, replace(st, load_kN=W))
    steps = run.theta >= th - 1e-12 if kind == "full" else np.ones(len(run.t), bool)
    flags = [k for k, v in run.flags.items() if np.asarray(v)[steps].any()]
    case = Case(name, r, w_tip, rated(w_tip), W, flags)
    if fp is not None:
        from .outriggers import carrier_load, pad_extremes, planar_slew_axis_loads

        V, M = planar_slew_axis_loads(model, run.F_A0_N, run.F_B0_N)
        ext = pad_extremes(sup, fp, carrier_load(fp, V[None], M[None]), sector, areas, steps[None])
        with_pads(case, ext)
    return case


def dynamic_tipping_kN(crane, settings, radius_m: float, radius_eval_m: float, fp=None,
                       sector: Sector | None = None) -> float:
    """The smallest hook load that tips the crane in one run's deciding steps (θ ≥ θ at
    ``radius_eval_m``): about the tipping edge (F_A, eq. (21)) without a footprint, about any
    footprint edge over the sector with one. Rigid boom: exact from two loads; flexible: the
    chart's bracketing search from the rigid value × the static sag ratio."""
    from .sectors import rigid_sector_tipping_kN, slew_axis_loads
    from .slewing import sector_reaction_N
    from .tipping import (dynamic_tipping_loads, first_guess_kN, min_reaction_beyond,
                          rigid_tipping_loads_kN)

    cfg, model = crane.cfg, crane.run_model
    if fp is None:
        rigid = float(rigid_tipping_loads_kN(model, settings, [radius_eval_m])[0])
    else:
        rigid = float(rigid_sector_tipping_kN(model, fp, settings, [sector], [radius_eval_m])[0, 0])
    if model.rigid and model.load_case.load_drag_is_affine:
        return rigid
    theta_R = model.geometry.theta_at_radius(np.array([radius_m]))
    guess = first_guess_kN(model, np.array([rigid]), theta_R, crane.sag_ratio([radius_m]))
    g = None
    if fp is not None:
        th_eval = model.geometry.theta_at_radius(np.array([radius_eval_m]))

        def g(loads):
            th, V, M = slew_axis_loads(model, settings, loads)
            return min_reaction_beyond(th, sector_reaction_N(fp, V, M, sector), th_eval)
    ch = cfg.chart
    point = dynamic_tipping_loads(model, settings, [radius_eval_m], ch.tolerance_kN, guess,
                                  scan_factors=tuple(ch.scan_factors_of_rigid),
                                  fragility_fraction=ch.fragility_fraction_of_load, g_of_loads=g)[0]
    return float(point.tipping_load_kN)


def _slew_case(crane, fp, sup, areas, sector, slew_time_s, r, W, rated) -> Case:
    """The slew through the lift's slew range at one radius (docs/slewing_motion.md): its
    dynamic tipping load, and its run at the lift's load."""
    from ..model.pads import PAD_NAMES
    from .outriggers import run_extremes, slew_pad_forces_N
    from .slew_chart import slew_point

    lo, hi = sector.lo_rad, sector.hi_rad
    point = slew_point(crane, r, slew_time_s, (lo, hi), crane.cfg.chart.tolerance_kN)
    w_tip = float(point["tipping_load_kN"])
    _, psi, F, flags = slew_pad_forces_N(crane, fp, sup, r, slew_time_s, lo, hi, W)
    case = Case(f"slewing {math.degrees(lo):g} to {math.degrees(hi):g} deg in {slew_time_s:g} s", r,
                w_tip, rated(w_tip), W, flags)
    ex = run_extremes(F, psi, areas)
    if np.isfinite(ex.max_N[0]):
        case.max_pad_force_kN, case.max_pad = float(ex.max_N[0]) / 1e3, PAD_NAMES[int(ex.max_pad[0])]
        case.psi_at_max_deg = math.degrees(float(ex.max_psi_rad[0]))
        if ex.max_kPa is not None:
            case.max_pressure_kPa = float(ex.max_kPa[0])
    return case
