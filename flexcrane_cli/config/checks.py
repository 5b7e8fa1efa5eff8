"""Cross-field checks of a crane description (stations in order, wall thickness vs section,
mesh, stroke and dead point of the linkage over the working range, chart radii, rating basis,
...). Each returns a list of messages ``key.path: value: what is allowed``; the models of
:mod:`.description` run them as validators of the smallest model holding all the fields
involved, so that each message can name its key path.

The linkage check evaluates the crane's geometry (:mod:`flexcrane_cli.geometry.linkage`), the
layer below the config; checks that need the crane's model (unloaded stability, the
footprint's weights) run before any work in :mod:`flexcrane_cli.charts.preflight`."""
from __future__ import annotations

import math

from pydantic_core import PydanticCustomError

from .messages import _d, _g, _key_unit, _one_line, _show
from .values import (FORMULA_TEXT, MANUFACTURER_RADIUS_M, MAX_CHART_RADII, MAX_ELEMENTS, MAX_MANUFACTURER_POINTS,
                     MAX_MOTION_TIMES, MAX_OUTPUT_STEPS, MAX_PLOT_STATIONS, NUMERICAL_BOUNDS,
                     PLAUSIBLE, STATION_TOL_M, starts_formula)


def _raise_problems(check, obj, where: str):
    """Run a consistency check inside a model validator; problems -> one pydantic error."""
    try:
        problems = check(obj)
    except Exception as exc:  # a check must never crash the validation (no traceback)
        problems = [f"{where}: could not be checked ({type(exc).__name__}: "
                    f"{_one_line(str(exc))})"]
    if problems:
        raise PydanticCustomError("cfg_consistency", "{problems}", {"problems": "\n".join(problems)})


def _check_safe_luffing(sl) -> list[str]:
    out = []
    if not sl.shortest_time_s > 2 * sl.ramp_s:
        out.append(f"safe_luffing.shortest_time_s: {_g(sl.shortest_time_s)}: must be longer "
                   f"than its two ramps of safe_luffing.ramp_s = {_g(sl.ramp_s)} s")
    if sl.scan_points < 3:
        out.append(f"safe_luffing.scan_points: {sl.scan_points}: must be at least 3")
    if not sl.longest_time_s > sl.shortest_time_s:
        out.append(f"safe_luffing.longest_time_s: {_g(sl.longest_time_s)}: must be longer "
                   f"than safe_luffing.shortest_time_s = {_g(sl.shortest_time_s)} s")
    return out


def _check_slewing(sl) -> list[str]:
    out = []
    for i, t_s in enumerate(sl.times_s):
        if not t_s > 2 * sl.ramp_s:
            out.append(f"slewing.times_s[{i}]: {_g(t_s)}: must be longer than its two ramps of "
                       f"slewing.ramp_s = {_g(sl.ramp_s)} s")
    lo, hi = sl.from_to_deg
    if not abs(hi - lo) <= 3600:
        out.append(f"slewing.from_to_deg: {_show([lo, hi])}: at most 10 turns (3600 deg) apart")
    return out


def _check_points(p) -> list[str]:
    out = []
    rear, front = p.jack_rear_m[0], p.jack_front_m[0]
    if not rear < front:
        out.append(f"points.jack_rear_m: x = {_g(rear)}: must be behind (less than) the front "
                   f"jack, points.jack_front_m x = {_g(front)}")
    elif not rear < p.chassis_cg_x_m < front:
        out.append(f"points.chassis_cg_x_m: {_g(p.chassis_cg_x_m)}: must lie between the jacks, "
                   f"points.jack_rear_m x = {_g(rear)} and points.jack_front_m x = {_g(front)}")
    return out


def _check_piston(p) -> list[str]:
    if 2 * p.wall_thickness_m >= p.outer_diameter_m:
        return [f"piston.wall_thickness_m: {_g(p.wall_thickness_m)}: must be less than half the "
                f"outer diameter piston.outer_diameter_m = {_g(p.outer_diameter_m)} m"]
    return []


def _check_cylinder(c) -> list[str]:
    if c.inner_diameter_m >= c.outer_diameter_m:
        return [f"cylinder.inner_diameter_m: {_g(c.inner_diameter_m)}: must be less than "
                f"cylinder.outer_diameter_m = {_g(c.outer_diameter_m)} m"]
    return []


def _check_boom(b) -> list[str]:
    out: list[str] = []
    st, L = b.stations, b.length_m
    n = len(st)
    # stations: 0 = A0, increasing, inside the boom, the last one at the tip
    if st[0].s_m != 0.0:
        out.append(f"boom.stations[0].s_m: {_g(st[0].s_m)}: must be 0 (the first station is the "
                   f"boom foot A0)")
    flagged = False  # the previous station was reported already: do not compare against it
    for i in range(1, n):
        s, prev = st[i].s_m, st[i - 1].s_m
        n_before = len(out)
        if i == n - 1 and abs(s - L) > STATION_TOL_M:
            out.append(f"boom.stations[{i}].s_m: {_g(s)}: must equal boom.length_m = {_g(L)} "
                       f"(the last station is the tip C)")
        elif i < n - 1 and s > L:
            out.append(f"boom.stations[{i}].s_m: {_g(s)}: outside the boom; stations lie within "
                       f"[0, boom.length_m = {_g(L)}]")
        elif s <= prev and not flagged:
            out.append(f"boom.stations[{i}].s_m: {_g(s)}: must be larger than the previous "
                       f"station's boom.stations[{i - 1}].s_m = {_g(prev)} (stations in order "
                       f"from A0 to the tip)")
        flagged = len(out) > n_before
    if not b.bracket_station_m < L:
        out.append(f"boom.bracket_station_m: {_g(b.bracket_station_m)}: must lie inside the boom, "
                   f"between 0 and boom.length_m = {_g(L)}")
    stations_ok = not out  # the mesh checks below need valid stations and A
    # section: the wall and the chamfer must fit the smallest station
    t = b.section.wall_thickness_m
    i_min = min(range(n), key=lambda k: min(st[k].height_m, st[k].width_m))
    h, w = st[i_min].height_m, st[i_min].width_m
    side = min(h, w)
    where = f"the section at boom.stations[{i_min}] ({_g(h)} x {_g(w)} m)"
    if 2 * t >= side:
        out.append(f"boom.section.wall_thickness_m: {_g(t)}: too large for {where}; must be less "
                   f"than half the smaller side, {_g(side / 2)} m")
    elif b.section.shape == "octagonal_box":
        c = b.section.chamfer_m
        c_max = side / 2 - (math.sqrt(2) - 1) * t
        if c >= c_max:
            out.append(f"boom.section.chamfer_m: {_g(c)}: too large for {where} with wall "
                       f"{_g(t)} m; must be less than {_d(c_max)} m (half the smaller side minus "
                       f"(sqrt 2 - 1) x wall thickness)")
        elif c - (2 - math.sqrt(2)) * t < 0:
            out.append(f"boom.section.chamfer_m: {_g(c)}: too small for the wall thickness "
                       f"{_g(t)} m; must be at least (2 - sqrt 2) x boom.section.wall_thickness_m "
                       f"= {_d((2 - math.sqrt(2)) * t)} m (the inner chamfer must not be negative)")
    # mesh: elements per segment XOR an explicit node list
    eps, nodes = b.elements_per_segment, b.node_stations_m
    mesh_ok = False
    if eps is not None and nodes is not None:
        out.append(f"boom.node_stations_m: {_show(nodes)}: give either boom.elements_per_segment "
                   f"or boom.node_stations_m, not both")
    elif eps is None and nodes is None:
        out.append("boom.elements_per_segment: missing required key; expected a list of whole "
                   "numbers >= 1, one per segment (or give boom.node_stations_m, an explicit "
                   "node list)")
    elif not stations_ok:
        pass
    elif eps is not None:
        bp = b.breakpoints_m()
        nseg = len(bp) - 1
        if len(eps) != nseg:
            out.append(f"boom.elements_per_segment: {_show(eps)}: must list {nseg} counts, one per "
                       f"segment between the breakpoints {_show(bp)} (stations and A)")
        elif sum(eps) > MAX_ELEMENTS:
            out.append(f"boom.elements_per_segment: {_show(eps)}: {sum(eps)} elements in all; at "
                       f"most {MAX_ELEMENTS} are allowed")
        else:
            mesh_ok = True
    else:
        mesh_ok = _check_node_list(b, out)
    # modes: at least one for a flexible boom, no more than the mesh has
    m = b.modes
    if not b.rigid and m.axial + m.bending_foot_span + m.bending_tip_span == 0:
        out.append("boom.modes: 0 modes in all: a flexible boom needs at least one (or set "
                   "boom.rigid: true)")
    if mesh_ok:
        s_nodes = b.mesh_nodes_m()
        a = min(range(len(s_nodes)), key=lambda k: abs(s_nodes[k] - b.bracket_station_m))
        avail = {"axial": len(s_nodes) - 1, "bending_foot_span": 2 * a - 1,
                 "bending_tip_span": 2 * (len(s_nodes) - 1 - a)}
        span = {"axial": "the boom", "bending_foot_span": "the foot span A0-A",
                "bending_tip_span": "the tip span A-C"}
        for fam, cap in avail.items():
            k = getattr(m, fam)
            if k > cap:
                out.append(f"boom.modes.{fam}: {k}: must be <= {cap}, the degrees of freedom of "
                           f"{span[fam]} in this mesh (refine the mesh for more modes)")
    return out


def _check_node_list(b, out: list[str]) -> bool:
    """boom.node_stations_m: 0, A, every station and the tip, strictly increasing."""
    nodes, L = b.node_stations_m, b.length_m
    n0 = len(out)
    key = "boom.node_stations_m"
    if len(nodes) - 1 > MAX_ELEMENTS:
        out.append(f"{key}: {len(nodes)} nodes: at most {MAX_ELEMENTS} elements are allowed")
        return False
    if len(nodes) < 2:
        out.append(f"{key}: {_show(nodes)}: must list at least the nodes 0, "
                   f"boom.bracket_station_m and boom.length_m")
        return False
    if nodes[0] != 0.0:
        out.append(f"{key}[0]: {_g(nodes[0])}: must be 0 (the first node is the boom foot A0)")
    for i in range(1, len(nodes)):
        if nodes[i] <= nodes[i - 1]:
            out.append(f"{key}[{i}]: {_g(nodes[i])}: must be larger than the previous node "
                       f"{_g(nodes[i - 1])} (nodes strictly increasing)")
            break
    if abs(nodes[-1] - L) > STATION_TOL_M:
        out.append(f"{key}[{len(nodes) - 1}]: {_g(nodes[-1])}: must equal boom.length_m = {_g(L)} "
                   f"(the last node is the tip C)")

    import bisect

    ordered = sorted(nodes)

    def has(s):  # a node within STATION_TOL_M of s (binary search)
        k = bisect.bisect_left(ordered, s - STATION_TOL_M)
        return k < len(ordered) and ordered[k] <= s + STATION_TOL_M

    if not has(b.bracket_station_m):
        out.append(f"{key}: {_show(nodes)}: no node at the bracket station A, "
                   f"boom.bracket_station_m = {_g(b.bracket_station_m)}; the mesh needs a node there")
    for i, s in enumerate(b.stations[1:-1], start=1):
        if not has(s.s_m):
            label = f" ({s.name})" if s.name else ""
            out.append(f"{key}: {_show(nodes)}: no node at boom.stations[{i}].s_m = {_g(s.s_m)}"
                       f"{label}; every station must be a node")
    return len(out) == n0


def _check_motion(m) -> list[str]:
    out = []
    lo, hi = m.working_range_deg
    if not (-90 < lo < hi < 90):
        out.append(f"motion.working_range_deg: {_show([lo, hi])}: must be [low, high] with "
                   f"-90 < low < high < 90 (deg)")
    times = m.times_s
    for i, t_s in enumerate(times):
        r = m.ramp_s(t_s)
        if 2 * r >= t_s:
            key = m.ramp_table_time(t_s)
            src = (f"motion.ramp_s_by_time[{_g(key)}]" if key is not None
                   else "motion.ramp_fraction_of_time")
            out.append(f"motion.times_s[{i}]: {_g(t_s)}: shorter than its two ramps of {_g(r)} s "
                       f"({src}); the motion time must be longer than {_g(2 * r)} s")
    for t_s, r in m.ramp_s_by_time.items():
        if 2 * r >= t_s and not any(math.isclose(t_s, x, rel_tol=1e-9) for x in times):
            out.append(f"motion.ramp_s_by_time[{_g(t_s)}]: {_g(r)}: two ramps of {_g(r)} s do not "
                       f"fit in the motion time {_g(t_s)} s; must be less than {_g(t_s / 2)} s")
    return out


def _plausible_values(cfg, key: str):
    """(key path, value) for a PLAUSIBLE key, with ``[]`` expanded over the list."""
    items = [("", cfg)]
    for part in key.split("."):
        name, each = (part[:-2], True) if part.endswith("[]") else (part, False)
        nxt = []
        for path, obj in items:
            val = getattr(obj, name, None)
            p = f"{path}.{name}" if path else name
            if val is None:
                continue
            if each:
                nxt.extend((f"{p}[{i}]", v) for i, v in enumerate(val))
            else:
                nxt.append((p, val))
        items = nxt
    return items


def _check_plausible(cfg) -> list[str]:
    """Values no crane can have (PLAUSIBLE), and null where a value is required."""
    out = []
    for key, (lo, hi) in PLAUSIBLE.items():
        for path, v in _plausible_values(cfg, key):
            if not lo <= v <= hi:
                unit = _key_unit(key.split(".")[-1].rstrip("[]"))
                out.append(f"{path}: {_g(v)}: outside the plausible range {lo:g} .. {hi:g} {unit} "
                           f"for a crane (docs/robustness.md, plausibility bounds)".replace("  ", " "))
    for key, (lo, hi) in NUMERICAL_BOUNDS.items():
        for path, v in _plausible_values(cfg, key):
            if not lo <= v <= hi:
                unit = _key_unit(key.split(".")[-1].rstrip("[]"))
                out.append(f"{path}: {_g(v)}: outside the verified range {lo:g} .. {hi:g} {unit} "
                           f"(docs/numerics.md: the chart is checked to converge there)"
                           .replace("  ", " "))
    ch = cfg.chart
    if ch.safety_factor is None and ch.stability_percent is None:
        out.append("chart.safety_factor: null: give a safety factor > 1 (or set "
                   "chart.stability_percent) to rate the chart")
    for key, values, most in (("chart.radii_m", ch.radii_m, MAX_CHART_RADII),
                              ("motion.times_s", cfg.motion.times_s, MAX_MOTION_TIMES),
                              ("plots.stations", cfg.plots.stations, MAX_PLOT_STATIONS),
                              ("chart.manufacturer_kN", ch.manufacturer_kN or {},
                               MAX_MANUFACTURER_POINTS)):
        if len(values) > most:
            out.append(f"{key}: {len(values)} items: at most {most} are allowed "
                       f"(docs/limits.md)")
    if out:
        return out  # the checks below scale with these counts
    for key, values in (("chart.radii_m", ch.radii_m), ("motion.times_s", cfg.motion.times_s),
                        ("motion.directions", cfg.motion.directions)):
        dup = first_duplicate(values)
        if dup is not None:
            i, j = dup
            out.append(f"{key}[{i}]: {_g(values[i])}: given twice (also item {j}); give each once")
    for r, w in (ch.manufacturer_kN or {}).items():
        lo, hi = MANUFACTURER_RADIUS_M
        if not lo <= r <= hi:
            out.append(f"chart.manufacturer_kN[{_g(r)}]: the radius is outside the plausible "
                       f"range {lo:g} .. {hi:g} m for a crane (docs/limits.md)")
            break
        lo, hi = PLAUSIBLE["motion.hook_load_kN"]
        if not lo <= w <= hi:
            out.append(f"chart.manufacturer_kN[{_g(r)}]: {_g(w)}: outside the plausible range "
                       f"{lo:g} .. {hi:g} kN for a crane (docs/robustness.md, plausibility bounds)")
            break
    for i, t_s in enumerate(cfg.motion.times_s):
        steps = t_s / cfg.solver.output_step_s
        if steps > MAX_OUTPUT_STEPS:
            out.append(f"solver.output_step_s: {_g(cfg.solver.output_step_s)}: gives {_d(steps)} "
                       f"output steps for motion.times_s[{i}] = {_g(t_s)} s; at most "
                       f"{MAX_OUTPUT_STEPS} per run (a step of at least "
                       f"{_d(t_s / MAX_OUTPUT_STEPS)} s)")
            break
    return out


def first_duplicate(values) -> tuple[int, int] | None:
    """(i, j), j < i, of the earliest item i equal to (numbers: within 1e-9 relative of) an
    earlier item j, or None; O(n log n): numbers close to each other are neighbours once
    sorted."""
    if all(isinstance(v, str) for v in values):
        first: dict = {}
        for i, v in enumerate(values):
            if v in first:
                return i, first[v]
            first.setdefault(v, i)
        return None
    order = sorted(range(len(values)), key=lambda k: values[k])
    best = None
    for a, b in zip(order[:-1], order[1:]):
        if math.isclose(values[a], values[b], rel_tol=1e-9):
            pair = (max(a, b), min(a, b))
            best = pair if best is None or pair < best else best
    return best


def _check_crane(cfg) -> list[str]:
    """Checks across sections: plausibility, piston in cylinder, linkage vs working range,
    chart radii."""
    out: list[str] = _check_plausible(cfg)
    if starts_formula(cfg.name):  # the name reaches CSV cells (rated_chart.csv's header)
        out.append(f"name: {cfg.name[:60]!r}: {FORMULA_TEXT}")
    if out:
        return out  # the geometry of implausible numbers is not worth evaluating
    pi, cy = cfg.piston, cfg.cylinder
    if pi.outer_diameter_m >= cy.inner_diameter_m:
        out.append(f"piston.outer_diameter_m: {_g(pi.outer_diameter_m)}: must be less than "
                   f"cylinder.inner_diameter_m = {_g(cy.inner_diameter_m)} m (the piston runs "
                   f"inside the cylinder)")
    s_D = cfg.boom.bracket_station_m + cfg.bracket.eye_along_m
    if not 0 < s_D < cfg.boom.length_m:
        out.append(f"bracket.eye_along_m: {_g(cfg.bracket.eye_along_m)}: puts the rod eye D at "
                   f"{_d(s_D)} m along the boom; D must lie between A0 and the tip, so the value "
                   f"must be between {_d(-cfg.boom.bracket_station_m)} and "
                   f"{_d(cfg.boom.length_m - cfg.boom.bracket_station_m)} m")
        return out
    out.extend(_check_linkage(cfg))
    out.extend(_check_counterweight(cfg))
    if cfg.footprint is not None:
        out.extend(_check_footprint(cfg))
    from .lift_planning import crane_pads_problems

    out.extend(crane_pads_problems(cfg))
    out.extend(_check_tilt(cfg))
    return out


def _check_wind(w) -> list[str]:
    """Exactly one load area: wind.load_area_m2_per_t XOR wind.load_area_m2."""
    a, b = w.load_area_m2_per_t, w.load_area_m2
    if (a is None) == (b is None):
        what = "both are given" if a is not None else "neither is given"
        return [f"wind.load_area_m2_per_t: {_g(a) if a is not None else 'missing'}: give either "
                f"wind.load_area_m2_per_t (m² per t of the hook load) or wind.load_area_m2 "
                f"(m², any load), not both; {what}"]
    return []


def _check_tilt(cfg) -> list[str]:
    """A tilted stand needs the heights of the fixed weights (docs/load_cases.md §2)."""
    gr = getattr(cfg, "ground", None)
    if gr is None or gr.tilt_percent == 0:
        return []
    p, c = cfg.points, cfg.chassis
    out = []
    if p.chassis_cg_y_m is None:
        out.append(f"points.chassis_cg_y_m: missing: needed with ground.tilt_percent = "
                   f"{_g(gr.tilt_percent)} (y of the centre of chassis.weight_N, m: on a slope "
                   f"its height moves its weight's line of action)")
    elif not p.chassis_cg_y_m > p.jack_front_m[1]:
        out.append(f"points.chassis_cg_y_m: {_g(p.chassis_cg_y_m)}: must lie above the jack "
                   f"contacts (points.jack_front_m y = {_g(p.jack_front_m[1])} m)")
    if c.counterweight_N > 0 and c.counterweight_y_m is None:
        out.append(f"chassis.counterweight_y_m: missing: needed with chassis.counterweight_N = "
                   f"{_g(c.counterweight_N)} and ground.tilt_percent = {_g(gr.tilt_percent)} "
                   f"(y of the counterweight's centre, m)")
    return out


def _check_counterweight(cfg) -> list[str]:
    c, p = cfg.chassis, cfg.points
    if c.counterweight_N > 0 and c.counterweight_x_m is None:
        return [f"chassis.counterweight_x_m: missing: needed with chassis.counterweight_N = "
                f"{_g(c.counterweight_N)} (x of its centre in the boom plane, m)"]
    if c.counterweight_N > 0:
        x = (c.weight_N * p.chassis_cg_x_m + c.counterweight_N * c.counterweight_x_m) / \
            (c.weight_N + c.counterweight_N)
        rear, front = p.jack_rear_m[0], p.jack_front_m[0]
        if not rear < x < front:
            return [f"chassis.counterweight_x_m: {_g(c.counterweight_x_m)}: puts the centre of "
                    f"chassis.weight_N + chassis.counterweight_N at x = {_d(x)} m, outside the "
                    f"jacks ({_g(rear)} .. {_g(front)} m): the crane tips without a load"]
    return []


def _check_footprint(cfg) -> list[str]:
    """The four jacks form a convex polygon (front right, front left, rear left, rear right
    anticlockwise in plan)."""
    f = cfg.footprint
    names = ("jack_front_right_m", "jack_front_left_m", "jack_rear_left_m", "jack_rear_right_m")
    pts = [getattr(f, n) for n in names]
    bad = []
    for i in range(4):
        a, b, q = pts[i - 1], pts[i], pts[(i + 1) % 4]
        turn = (b[0] - a[0]) * (q[1] - b[1]) - (b[1] - a[1]) * (q[0] - b[0])
        if not turn > 0:
            bad.append(f"footprint.{names[i]}: {_show(list(b))}: the jacks must form a convex "
                       f"polygon in the order front right, front left, rear left, rear right "
                       f"(anticlockwise in plan, y to the left): it turns the wrong way at this jack")
    return bad


def _check_rating_basis(ch) -> list[str]:
    """Exactly one rating basis: chart.safety_factor XOR chart.stability_percent."""
    f, p = ch.safety_factor, ch.stability_percent
    if f is not None and p is not None:
        return [f"chart.safety_factor: {_g(f)}: give either chart.safety_factor or "
                f"chart.stability_percent (= {_g(p)}), not both: the rating basis must be single"]
    if f is None and p is None:
        given = "null" if "safety_factor" in ch.model_fields_set else "missing required key"
        return [f"chart.safety_factor: {given}; the rating basis is either "
                "chart.safety_factor (rated = tipping load / factor, > 1) or "
                "chart.stability_percent (rated = tipping load x percent / 100, in (0, 100])"]
    return []


def _check_covered_motions(ch) -> list[str]:
    """chart.covered_motions: each definition once."""
    seen, out = set(), []
    for i, m in enumerate(ch.covered_motions):
        if m in seen:
            out.append(f"chart.covered_motions[{i}]: {m!r}: listed twice; give each motion "
                       f"definition once")
        seen.add(m)
    return out


def _check_plots(cfg) -> list[str]:
    """plots.stations: known names, distances on the boom."""
    out: list[str] = []
    names = cfg.station_names_m()
    L = cfg.boom.length_m
    for i, spec in enumerate(cfg.plots.stations):
        key = f"plots.stations[{i}]"
        if isinstance(spec, str) and spec not in names:
            out.append(f"{key}: {spec!r}: unknown station; use a distance from A0 in m or one of "
                       f"{', '.join(names)}")
        elif isinstance(spec, float) and not -STATION_TOL_M <= spec <= L + STATION_TOL_M:
            out.append(f"{key}: {_g(spec)}: outside the boom; must be in [0, boom.length_m = "
                       f"{_g(L)}] m")
    return out


def _check_linkage(cfg) -> list[str]:
    """Stroke, dead point and radii over the working range, guarded against overflow."""
    import numpy as np

    from ..geometry.linkage import CraneGeometry  # local: geometry needs a valid config

    out: list[str] = []
    p = cfg.points
    lo, hi = cfg.motion.working_range_deg
    key = "motion.working_range_deg"
    try:
        with np.errstate(all="ignore"):
            g = CraneGeometry.from_config(cfg)
            # s(θ)² = K0 + 2 (P cos θ + Q sin θ): a dead point where -P sin θ + Q cos θ = 0
            ax, ay = g.A0[0] - g.B0[0], g.A0[1] - g.B0[1]
            dx, dy = g.eye_local
            P, Q = ax * dx + ay * dy, ay * dx - ax * dy
            heads = {ang: float(g.piston_head_position_m(math.radians(ang))) for ang in (lo, hi)}
            r_lo = float(g.radius_m(math.radians(max(abs(lo), abs(hi)))))
            r_hi = float(g.radius_m(math.radians(min(max(0.0, lo), hi))))
    except Exception as exc:
        return [f"points: the linkage geometry cannot be evaluated ({type(exc).__name__}: "
                f"{_one_line(str(exc))})"]
    if not all(math.isfinite(x) for x in (P, Q, r_lo, r_hi, *heads.values())):
        inputs = {"points.boom_foot_A0_m": max(map(abs, p.boom_foot_A0_m)),
                  "points.cylinder_base_B0_m": max(map(abs, p.cylinder_base_B0_m)),
                  "points.slew_axis_x_m": abs(p.slew_axis_x_m),
                  "boom.length_m": cfg.boom.length_m,
                  "boom.bracket_station_m": cfg.boom.bracket_station_m,
                  "bracket.eye_offset_m": cfg.bracket.eye_offset_m,
                  "bracket.eye_along_m": abs(cfg.bracket.eye_along_m),
                  "piston.length_m": cfg.piston.length_m}
        worst = max(inputs, key=inputs.get)
        return [f"{worst}: {_g(inputs[worst])}: too large to evaluate the linkage geometry "
                f"(the lengths of the crane must be realistic, in m)"]
    if P == 0 and Q == 0:
        out.append(f"{key}: {_show([lo, hi])}: the cylinder length does not change with the boom "
                   f"angle (points.cylinder_base_B0_m and the rod eye D)")
        return out
    dead = math.degrees(math.atan2(Q, P))
    for k in range(-2, 3):
        th = dead + 180.0 * k
        if lo - 1e-9 <= th <= hi + 1e-9:
            out.append(f"{key}: {_show([lo, hi])}: the lift cylinder passes its dead point at "
                       f"{_d(th)} deg (its length is not monotonic there); the range must stay "
                       f"on one side of it")
            break
    for ang, head in heads.items():
        if head < 0:
            out.append(f"{key}: {_g(ang)}: puts the piston head {_d(-head)} m behind B0 (the "
                       f"cylinder cannot retract that far; stroke range 0 .. "
                       f"cylinder.length_m = {_g(cfg.cylinder.length_m)} m)")
        elif head > cfg.cylinder.length_m:
            out.append(f"{key}: {_g(ang)}: puts the piston head {_d(head)} m from B0, past the "
                       f"cylinder length cylinder.length_m = {_g(cfg.cylinder.length_m)} m")
    edge = p.jack_front_m[0]
    radii = list(enumerate(cfg.chart.radii_m))
    outside = [(i, r) for i, r in radii if not r_lo - 1e-9 <= r <= r_hi + 1e-9]
    out_idx = {i for i, _ in outside}
    inside = [(i, r) for i, r in radii if i not in out_idx and r + p.slew_axis_x_m <= edge]
    allowed = f"outside the radii of the working range motion.working_range_deg, " \
              f"[{_d(r_lo)}, {_d(r_hi)}] m"
    tipping = f"must be more than {_d(edge - p.slew_axis_x_m)} m (the tip beyond the tipping " \
              f"edge points.jack_front_m x = {_g(edge)} m)"
    for bad, text in ((outside, allowed), (inside, f"puts the tip inside the tipping edge; {tipping}")):
        if len(bad) == 1:
            out.append(f"chart.radii_m[{bad[0][0]}]: {_g(bad[0][1])}: {text}")
        elif bad:
            out.append(f"chart.radii_m: {_show([r for _, r in bad])} (items "
                       f"{', '.join(str(i) for i, _ in bad)}): {text}")
    return out


def check_consistency(cfg) -> list[str]:
    """All cross-field checks of a configuration; each message is 'key.path: value: allowed'.

    (The model validators run these on construction; this is for an already built config,
    e.g. one made with ``model_copy(update=...)``.)"""
    out: list[str] = []
    for check, obj in ((_check_points, cfg.points), (_check_boom, cfg.boom),
                       (_check_piston, cfg.piston), (_check_cylinder, cfg.cylinder),
                       (_check_motion, cfg.motion), (_check_crane, cfg), (_check_plots, cfg),
                       (_check_rating_basis, cfg.chart)):
        out.extend(check(obj))
    return out
