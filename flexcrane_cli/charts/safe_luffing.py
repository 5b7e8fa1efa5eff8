"""Safe luffing time: the shortest motion time T that keeps F_A ≥ margin (docs/safe_luffing.md).

For a chart radius R (boom angle θ_R), a hook load W, a direction and a motion definition,
let h(T) = min F_A over the part of the run that decides the chart point (θ ≥ θ_R for the
paper's full-range motion; the whole run for the operator motions) − margin. The motion time
T fixes the luffing speed (cruise stroke speed v0 = Δs / (T − ramp), one ramp length for
every T: ``safe_luffing.ramp_s``). The safe luffing time is the smallest T with h(T') ≥ 0 for
every sampled T' ≥ T.

h is not monotone in T in general (the load swing and the boom mode are excited with a
phase that depends on T), so the search is conservative: a geometric scan of T, then the
bracket [largest sampled unsafe T, next sampled safe T] is refined by secant steps on log T
and splits; the reported time is the safe end of the final bracket. If a safe sample lies
below the bracket, h is not monotone there and the point says so. The fragility band gives
the times at which h would be +2 kN and −2 kN, as for the load chart.

As T → ∞ the run becomes static: the safe time diverges as W approaches the static capacity
minus the margin (:func:`~flexcrane_cli.charts.tipping.static_tipping_load_N`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..dynamics.motion import MOTION_DIRECTION
from ..dynamics.simulate import settings_from_config, simulate_batch
from .tipping import min_reaction_beyond

KN = 1000.0
_INSIDE = 1e-9  # rad: samples at rest at θ_R belong to the deciding part (round-off)


@dataclass
class SafeTimePoint:
    """Shortest safe motion time at one radius and load; bracket [unsafe_s, safe_s]."""

    radius_m: float
    theta_rad: float
    load_kN: float
    direction: str
    motion: str
    unsafe_s: float  # largest sampled T that violates the margin (nan: none)
    safe_s: float  # smallest sampled T above it that keeps the margin (inf: none)
    fragile_plus_s: float = np.nan  # T at which h first falls to +f·W (coming from long T)
    fragile_minus_s: float = np.nan  # T at which h first falls to −f·W
    non_monotone: bool = False  # a safe sample lies below the bracket
    status: str = "ok"
    validity: str = ""

    @property
    def shortest_time_s(self) -> float:
        return self.safe_s


def run_settings(cfg, motion_time_s: float, direction: str, motion: str, theta_R: float):
    """Settings of one run of the search: the safe-luffing ramp for every T."""
    ramp = cfg.safe_luffing.ramp_s
    if motion == "full":
        return settings_from_config(cfg, motion_time_s=motion_time_s, direction=direction,
                                    ramp_s=ramp)
    return settings_from_config(cfg, motion_time_s=motion_time_s, direction=MOTION_DIRECTION[motion],
                                motion_kind=motion, theta_chart_rad=float(theta_R), ramp_s=ramp)


def deciding_reactions_N(model, cfg, motion_time_s: float, direction: str, motion: str, pairs):
    """min F_A (N) over the deciding part of the run for each (radius_m, load_kN) pair, or,
    where lower, the front-jack reaction's minimum over the whole run plus the margin: a time
    is safe only if the crane tips neither forwards (F_A ≥ margin) nor backwards (F_B > 0,
    docs/standing.md).

    Full-range motion: one batched run of all loads serves every radius. Operator motions:
    one batched run per radius (each radius has its own motion).
    """
    from .standing import jack_reactions_N

    margin_N = cfg.safe_luffing.margin_kN * KN
    geo = model.geometry
    out = np.empty(len(pairs))
    groups = {None: list(range(len(pairs)))} if motion == "full" else {}
    if motion != "full":
        for k, (r, _) in enumerate(pairs):
            groups.setdefault(float(r), []).append(k)
    for r_key, idx in groups.items():
        th_key = float(geo.theta_at_radius(r_key)) if r_key is not None else 0.0
        st = run_settings(cfg, motion_time_s, direction, motion, th_key)
        loads = sorted({float(pairs[k][1]) for k in idx})
        _, theta, FA, FB = jack_reactions_N(model, st, loads)
        radii = sorted({float(pairs[k][0]) for k in idx})
        th_R = geo.theta_at_radius(np.array(radii)) - _INSIDE
        g = np.minimum(min_reaction_beyond(theta, FA, th_R),  # (n_loads, n_radii)
                       FB.min(-1)[:, None] + margin_N)
        for k in idx:
            out[k] = g[loads.index(float(pairs[k][1])), radii.index(float(pairs[k][0]))]
    return out


def safe_luffing_times(model, cfg, radii_m, loads_kN, direction: str = "up", motion: str = "full",
                       max_rounds: int = 30, with_validity: bool = True, stats: dict | None = None
                       ) -> list[SafeTimePoint]:
    """Shortest safe motion time for every radius and load (``loads_kN[i]``: the loads at
    ``radii_m[i]``)."""
    sl = cfg.safe_luffing
    margin_N = sl.margin_kN * KN
    tol = sl.time_tolerance_fraction
    if motion != "full":
        direction = MOTION_DIRECTION[motion]
    pairs = [(float(r), float(w)) for r, ws in zip(radii_m, loads_kN) for w in ws]
    samples: list[dict] = [{} for _ in pairs]
    stats = stats if stats is not None else {}
    stats.setdefault("n_runs", 0)

    def evaluate(T, which):
        h = deciding_reactions_N(model, cfg, T, direction, motion, [pairs[k] for k in which])
        stats["n_runs"] += 1
        for k, v in zip(which, h):
            samples[k][T] = v - margin_N

    for T in np.geomspace(sl.shortest_time_s, sl.longest_time_s, sl.scan_points):
        evaluate(float(T), list(range(len(pairs))))
    done: list[SafeTimePoint | None] = [None] * len(pairs)

    def level(k):  # fragility band: ± the chart's fraction of the load weight
        return cfg.chart.fragility_fraction_of_load * pairs[k][1] * KN

    for _ in range(max_rounds):
        proposals: dict[float, list[int]] = {}
        for k in range(len(pairs)):
            if done[k] is not None:
                continue
            Ts, h = _sorted(samples[k])
            unsafe = np.nonzero(h < 0)[0]
            if len(unsafe) == 0 or unsafe[-1] == len(Ts) - 1:
                done[k] = _point(pairs[k], model, direction, motion, Ts, h, level(k))
                continue
            j = unsafe[-1]
            lo, hi = Ts[j], Ts[j + 1]
            if hi / lo - 1 <= tol * (1 + 1e-9):
                done[k] = _point(pairs[k], model, direction, motion, Ts, h, level(k))
                continue
            for T in _refinement_times(lo, hi, h[j], h[j + 1], tol):
                proposals.setdefault(round(T, 9), []).append(k)
        if not proposals:
            break
        for T, which in sorted(proposals.items()):
            evaluate(T, which)
    for k in range(len(pairs)):
        if done[k] is None:  # not converged: the bracket as it stands
            Ts, h = _sorted(samples[k])
            done[k] = _point(pairs[k], model, direction, motion, Ts, h, level(k))
            done[k].status += "; bracket not converged"
    if with_validity:
        _add_validity(model, cfg, done)
    return done


def _sorted(samples: dict):
    Ts = np.array(sorted(samples))
    return Ts, np.array([samples[T] for T in Ts])


def _refinement_times(lo, hi, h_lo, h_hi, tol):
    """Two times around the secant root of h on log T, and the geometric middle of a wide
    bracket (progress guaranteed; samples a sawtooth of h inside)."""
    a, b = math.log(lo), math.log(hi)
    x = a + (b - a) * h_lo / (h_lo - h_hi)
    d = 0.45 * math.log1p(tol)
    inner = (a + 0.02 * (b - a), b - 0.02 * (b - a))
    out = [math.exp(min(max(x + s, inner[0]), inner[1])) for s in (-d, d)]
    if hi / lo > (1 + tol) ** 2:
        out.append(math.sqrt(lo * hi))
    return out


def _point(pair, model, direction, motion, Ts, h, level_N: float = 2000.0) -> SafeTimePoint:
    r, w = pair
    th = float(model.geometry.theta_at_radius(r))
    unsafe = np.nonzero(h < 0)[0]
    if len(unsafe) == 0:
        p = SafeTimePoint(r, th, w, direction, motion, np.nan, float(Ts[0]),
                          status="safe at the shortest time considered")
    elif unsafe[-1] == len(Ts) - 1:
        p = SafeTimePoint(r, th, w, direction, motion, float(Ts[-1]), np.inf,
                          status="unsafe at every time up to the longest considered")
    else:
        j = unsafe[-1]
        p = SafeTimePoint(r, th, w, direction, motion, float(Ts[j]), float(Ts[j + 1]))
        below_safe = np.nonzero(h[:j] >= 0)[0]
        if len(below_safe):
            p.non_monotone = True
            p.status = (f"not monotone in T: also safe at {Ts[below_safe[0]]:.3g} s but unsafe at "
                        f"{Ts[j]:.3g} s; reported conservatively")
    p.fragile_plus_s = _fragility(Ts, h, level_N)
    p.fragile_minus_s = _fragility(Ts, h, -level_N)
    return p


def _fragility(Ts, h, level) -> float:
    """The time at which h, coming down from the longest T, first falls to ``level``."""
    below = np.nonzero(h <= level)[0]
    if len(below) == 0:
        return np.nan
    j = below[-1]
    if j == len(Ts) - 1:
        return float(Ts[-1])
    x0, x1 = math.log(Ts[j]), math.log(Ts[j + 1])
    x = x0 + (x1 - x0) * (h[j] - level) / (h[j] - h[j + 1])
    return float(math.exp(x))


def _add_validity(model, cfg, points) -> None:
    """Model-validity flags of the run at the reported time, over its deciding part."""
    groups: dict = {}
    for p in points:
        if np.isfinite(p.safe_s):
            key = (p.safe_s, None if p.motion == "full" else p.radius_m)
            groups.setdefault(key, []).append(p)
    for (T, _), pts in groups.items():
        st = run_settings(cfg, T, pts[0].direction, pts[0].motion, pts[0].theta_rad)
        res = {r.settings.load_kN: r for r in simulate_batch(model, st, sorted({p.load_kN for p in pts}))}
        for p in pts:
            r = res[p.load_kN]
            part = r.theta >= p.theta_rad - _INSIDE
            flags = [k for k, v in r.flags.items() if v[part].any()]
            p.validity = "ok" if not flags else "+".join(flags)
    for p in points:
        if not p.validity:
            p.validity = "no safe time found" if not np.isfinite(p.safe_s) else "ok"


def stroke_speed_m_s(model, cfg, motion_time_s: float) -> float:
    """Cruise piston speed v0 of the full-range motion of time T (the operator's lever)."""
    from ..dynamics.simulate import piston_motion

    mot, _, _ = piston_motion(model, run_settings(cfg, motion_time_s, "up", "full", 0.0))
    return abs(mot.v0)


def to_rows(model, cfg, points) -> list[dict]:
    """Table rows of ``safe_luffing_time.csv``."""
    lo, hi = cfg.motion.working_range_deg
    rows = []
    for p in points:
        T = p.safe_s
        finite = np.isfinite(T)
        rows.append(dict(motion=p.motion, direction=p.direction, radius_m=p.radius_m,
                         theta_deg=math.degrees(p.theta_rad), load_kN=p.load_kN,
                         margin_kN=cfg.safe_luffing.margin_kN, shortest_time_s=T,
                         bracket_low_s=p.unsafe_s,
                         stroke_speed_mm_s=1e3 * stroke_speed_m_s(model, cfg, T) if finite else 0.0,
                         mean_boom_speed_deg_s=(hi - lo) / T if finite else 0.0,
                         fragile_plus_s=p.fragile_plus_s, fragile_minus_s=p.fragile_minus_s,
                         non_monotone=p.non_monotone, status=p.status, validity=p.validity))
    return rows
