"""Tipping loads (docs/model.md §6): static closed form, and dynamic tipping loads by root finding.

Criterion: the rear jack lifts off when F_A ≤ 0 (equation 21). For a chart radius R (boom
angle θ_R) and a hook load W, let

    g_R(W) = min { F_A(t) : θ(t) ≥ θ_R }

the lowest jack reaction over the part of the motion at boom angles at or above θ_R. The
tipping boundary θ*(W) (the largest angle at which F_A ≤ 0) reaches θ_R exactly when
g_R(W) = 0, so the dynamic tipping load at R is the smallest W with g_R(W) ≤ 0.

One simulation gives F_A over the whole motion, hence g_R(W) for every radius at once; all
samples are kept and shared between radii. With a flexible boom g_R is not monotone in W
(a lightly damped boom mode beats against the load), so the root is bracketed by a scan over
W before it is refined, and the smallest bracket is always the one below the lowest W that
tips. With a rigid boom and the prescribed kinematics the swing does not depend on the load's
mass, so F_A is affine in W and two loads give the rigid chart exactly.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..dynamics.equations import static_equilibrium
from ..dynamics.forces import jack_rear_from_invariants
from ..geometry.linkage import rot
from ..model.crane import CraneModel
from ..dynamics.simulate import RunSettings, simulate_batch


def static_tipping_load_N(model: CraneModel, theta) -> np.ndarray:
    """W_tip(θ) = [F_C·C − Σ m_i g (x_i − x_B)] / (x_C − x_B): rigid crane at rest
    (docs/model.md §6.2).

    Every moving mass at its rigid position: the boom's mass cloud, the bracket rod, the piston,
    the cylinder tube and the oil column; the rope hangs vertically from the tip.
    """
    theta = np.atleast_1d(np.asarray(theta, float))
    lc = model.load_case
    if lc.tilt_rad != 0.0 or lc.has_wind:
        return _static_tipping_load_cases_N(model, theta)
    geo, g = model.geometry, model.gravity
    xB = geo.jack_front[0]
    moment = moving_mass_moment_kg_m(model, theta, xB)
    x_tip = geo.A0[0] + geo.tip_station * np.cos(theta)
    return (model.chassis_weight_N * geo.arm_chassis_m - g * moment) / (x_tip - xB)


def moving_mass_moment_kg_m(model: CraneModel, theta, x_ref_m: float) -> np.ndarray:
    """Σ m_i (x_i − x_ref) of every moving mass at its rigid position at rest (the boom's mass
    cloud, the bracket rod, the piston, the cylinder tube and the oil column), per boom angle."""
    theta = np.atleast_1d(np.asarray(theta, float))
    geo = model.geometry
    b = model.boom
    moment = (b.fe.cloud_m[None] * (geo.A0[0] + np.outer(np.cos(theta), b.fe.cloud_s) - x_ref_m)).sum(1)
    ang = theta + model.bracket_angle_rad
    moment += model.bracket.mass_kg * (geo.A0[0] + model.bracket.centroid_m * np.cos(ang) - x_ref_m)
    D = geo.eye_position(theta)
    rel = D - np.asarray(geo.B0)
    s = np.hypot(rel[:, 0], rel[:, 1])
    ex = rel[:, 0] / s
    head = s - geo.piston_length
    moment += model.piston.mass_kg * (geo.B0[0] + (head + model.piston.centroid_m) * ex - x_ref_m)
    moment += model.cylinder.mass_kg * (geo.B0[0] + model.cylinder.centroid_m * ex - x_ref_m)
    moment += model.oil_density * model.oil_area_m2 * head * (geo.B0[0] + head / 2 * ex - x_ref_m)
    return moment


def dead_mass_points(model: CraneModel, theta):
    """Masses (k,) and rigid positions x, y (nt, k) of every moving body's mass at boom angles
    θ (nt,), the hook load excepted: the boom's cloud, bracket, piston, tube and oil column."""
    geo = model.geometry
    b = model.boom
    c, s_ = np.cos(theta)[:, None], np.sin(theta)[:, None]
    xs = [geo.A0[0] + c * b.fe.cloud_s[None]]
    ys = [geo.A0[1] + s_ * b.fe.cloud_s[None]]
    ang = theta + model.bracket_angle_rad
    xs.append((geo.A0[0] + model.bracket.centroid_m * np.cos(ang))[:, None])
    ys.append((geo.A0[1] + model.bracket.centroid_m * np.sin(ang))[:, None])
    D = geo.eye_position(theta)
    rel = D - np.asarray(geo.B0)
    sl = np.hypot(rel[:, 0], rel[:, 1])
    ex, ey = rel[:, 0] / sl, rel[:, 1] / sl
    head = sl - geo.piston_length
    masses = [np.broadcast_to(b.fe.cloud_m, (len(theta), len(b.fe.cloud_m))),
              np.full((len(theta), 1), model.bracket.mass_kg)]
    for along, m in ((head + model.piston.centroid_m, model.piston.mass_kg),
                     (np.full_like(head, model.cylinder.centroid_m), model.cylinder.mass_kg),
                     (head / 2, model.oil_density * model.oil_area_m2 * head)):
        xs.append((geo.B0[0] + along * ex)[:, None])
        ys.append((geo.B0[1] + along * ey)[:, None])
        masses.append(np.broadcast_to(np.asarray(m, float), head.shape)[:, None])
    return np.concatenate(masses, 1), np.concatenate(xs, 1), np.concatenate(ys, 1)


def _static_tipping_load_cases_N(model: CraneModel, theta) -> np.ndarray:
    """:func:`static_tipping_load_N` in wind and on a tilted stand (docs/load_cases.md §4).

    Moments about the tipping edge B, counter-clockwise; with α the slope, X̂ = (cos α, sin α)
    the wind's direction and γ = g (−sin α, cos α) (crane frame):

      A F_A = M_C − Σ m g [(x − x_B) cos α + (y − y_B) sin α]         dead masses
                  + F_b Σ λ_g [(x_g − x_B) sin α − (y_g − y_B) cos α]     the boom's drag
                  − W (r_x cos α + r_y sin α) + F_w (r_x sin α − r_y cos α),

    r = C − B the undeformed tip (the rope force m_L g⃗ + F_w X̂ acts at the tip, whatever the
    rope's angle), M_C the chassis' moment (:attr:`CraneModel.chassis_moment_Nm`) and the
    load's drag F_w = β W + F_0 (β = q c A_per_kg / g, F_0 = q c A). F_A = 0 gives W_tip."""
    geo, g, lc = model.geometry, model.gravity, model.load_case
    a = lc.tilt_rad
    ca, sa = np.cos(a), np.sin(a)
    xB, yB = geo.jack_front
    m, x, y = dead_mass_points(model, theta)
    H_dead = g * (m * ((x - xB) * ca + (y - yB) * sa)).sum(1)
    M = model.chassis_moment_Nm - H_dead
    if lc.has_wind and lc.boom_width_area_m2 is not None:
        b = model.boom
        xg = geo.A0[0] + np.cos(theta)[:, None] * b.fe.cloud_s[None]
        yg = geo.A0[1] + np.sin(theta)[:, None] * b.fe.cloud_s[None]
        M = M + lc.boom_wind_N(theta) * (lc.boom_width_area_m2 * ((xg - xB) * sa - (yg - yB) * ca)).sum(1)
    rx = geo.A0[0] + geo.tip_station * np.cos(theta) - xB
    ry = geo.A0[1] + geo.tip_station * np.sin(theta) - yB
    q = lc.dynamic_pressure_Pa if lc.has_wind else 0.0
    beta, F0 = q * lc.load_drag_area_m2_per_kg / g, q * lc.load_drag_area_m2
    c_wind = rx * sa - ry * ca
    return (M + F0 * c_wind) / (rx * ca + ry * sa - beta * c_wind)


def jack_reaction_at_rest_N(model: CraneModel, theta: float, loads_kN) -> np.ndarray:
    """F_A of the crane at rest at boom angle θ with the boom in static equilibrium (sagged
    under its weight and the hook load, rope vertical; docs/model.md §6.2), per load (kN).

    The sag η(W) is :func:`~flexcrane_cli.dynamics.equations.static_equilibrium` (second order: P-δ-amplified, with the
    tip's foreshortening); F_A is d'Alembert's moment balance (eq. 21) with every velocity and
    acceleration zero, the load hanging below the sagged tip."""
    loads = np.atleast_1d(np.asarray(loads_kN, float))
    m_load = loads * 1e3 / model.gravity
    eta = static_equilibrium(model, theta, m_load)  # (n_loads, n); steady wind, if any
    wind = np.ones(1) if model.load_case.has_wind else None
    b = model.boom
    out = np.empty(len(loads))
    zero = np.zeros(1)
    for k, (m, e) in enumerate(zip(m_load, eta)):
        q_tip = np.array([model.geometry.tip_station, 0.0]) + b.phi_tip @ e
        if b.second_order and b.n_modes:
            q_tip[0] -= 0.5 * e @ b.fs_tip @ e
        tip = np.asarray(model.geometry.A0) + rot(np.array([theta]))[0] @ q_tip
        out[k] = jack_rear_from_invariants(model, np.array([theta]), zero, zero, e[None],
                                           np.zeros_like(e)[None], np.zeros_like(e)[None],
                                           tip[None], np.zeros((1, 2)), float(m), wind)[0]
    return out


def static_tipping_load_sagged_N(model: CraneModel, theta) -> np.ndarray:
    """Static tipping load of the crane with the boom sagged at rest (F_A = 0 in
    :func:`jack_reaction_at_rest_N`; equals :func:`static_tipping_load_N` for a rigid boom).

    The sag moves the tip outwards, so this is below the rigid closed form (second-order
    statics: the sag grows with the load). Root by Brent's method on [W_rigid / 4, W_rigid],
    else on [W_rigid / 4, 4 W_rigid] with the upper end kept below the load at which the boom
    buckles at rest (:func:`~flexcrane_cli.dynamics.modal.buckling_load_kN`: near it the P-δ
    sag grows without bound and its foreshortening pulls the tip back, beyond it the
    equilibrium has no meaning); NaN where F_A does not change sign there."""
    from ..dynamics.modal import buckling_load_kN
    from .roots import brent_root

    theta = np.atleast_1d(np.asarray(theta, float))
    rigid_N = static_tipping_load_N(model, theta)
    out = np.full(len(theta), np.nan)
    for i, (th, w) in enumerate(zip(theta, rigid_N)):
        if not (np.isfinite(w) and w > 0):
            continue

        def f(w_kN):
            return float(jack_reaction_at_rest_N(model, th, [w_kN])[0])

        a, c = 0.25 * w / 1e3, 4.0 * w / 1e3
        if model.boom.second_order and model.boom.n_modes:
            c = min(c, (1.0 - 1e-6) * buckling_load_kN(model, th))
        fa = f(a)
        for end in (min(w / 1e3, c), c):
            if not end > a:
                continue
            fc = f(end)
            if np.isfinite(fa) and np.isfinite(fc) and fa > 0 >= fc:
                out[i] = 1e3 * brent_root(f, a, end, xtol=1e-9 * w / 1e3, rtol=1e-12)
                break
    return out


def sag_ratio(model: CraneModel, theta_R) -> np.ndarray:
    """Sagged over rigid static tipping load at each angle (the factor of :func:`first_guess_kN`)."""
    rigid_N = static_tipping_load_N(model, theta_R)
    sagged_N = static_tipping_load_sagged_N(model, theta_R)
    with np.errstate(divide="ignore", invalid="ignore"):
        return sagged_N / rigid_N


def first_guess_kN(model: CraneModel, rigid_dynamic_kN, theta_R, ratio=None) -> np.ndarray:
    """The flexible search's first guess: the exact rigid dynamic chart scaled by the ratio of
    the sagged to the rigid static tipping load at each radius (docs/model.md §6.4).

    The rigid chart is exact for a rigid boom; the flexible boom's difference is the static sag
    (second-order P-δ: the tip moves outwards under the load) plus the boom's dynamics, which
    this leaves out. Rigid boom, or a radius where either static load is not finite: the
    rigid value unchanged. ``ratio``: :func:`sag_ratio` at θ_R if already known."""
    guess = np.asarray(rigid_dynamic_kN, float).copy()
    if model.rigid or model.boom.n_modes == 0:
        return guess
    ratio = sag_ratio(model, theta_R) if ratio is None else np.asarray(ratio, float)
    usable = np.isfinite(ratio) & (ratio > 0)
    if usable.all():
        return guess * ratio
    rigid_N = static_tipping_load_N(model, theta_R)  # only to tell a lost root from a lost radius
    lost = ~usable & np.isfinite(rigid_N) & (rigid_N > 0)
    if lost.any():  # never a silent fall-back (the preflight makes the boom stand there)
        from ..dynamics.simulate import SimulationError

        i = int(np.argmax(lost))
        raise SimulationError(
            f"chart radius at theta = {np.degrees(np.atleast_1d(theta_R)[i]):.2f} deg: the sagged "
            f"boom has no static tipping load between a quarter of and four times the rigid "
            f"one ({rigid_N[i] / 1e3:.4g} kN) below its buckling load; check boom.youngs_modulus_Pa "
            f"and boom.section (docs/numerics.md, a boom that stands)")
    return np.where(usable, guess * np.where(usable, ratio, 1.0), guess)


def min_reaction_beyond(theta, F_A, theta_R) -> np.ndarray:
    """g_R = min F_A over the steps with θ ≥ θ_R, including F_A interpolated at θ_R itself.

    theta: (nt,) monotone in time; F_A: (..., nt); theta_R: (nr,). Returns (..., nr).
    """
    theta = np.asarray(theta)
    F_A = np.asarray(F_A)
    order = np.argsort(theta)
    th_sorted = theta[order]
    out = np.empty(F_A.shape[:-1] + (len(theta_R),))
    for i, thr in enumerate(np.atleast_1d(theta_R)):
        mask = theta >= thr
        vals = F_A[..., mask].min(-1) if mask.any() else np.full(F_A.shape[:-1], np.inf)
        if th_sorted[0] <= thr <= th_sorted[-1]:
            at = np.apply_along_axis(lambda f: np.interp(thr, th_sorted, f[order]), -1, F_A)
            vals = np.minimum(vals, at)
        out[..., i] = vals
    return out


@dataclass
class ChartPoint:
    """One dynamic chart point: the bracket [lo, hi] of the smallest tipping load (kN)."""

    radius_m: float
    theta_rad: float
    lo_kN: float
    hi_kN: float
    fragile_plus_kN: float = np.nan  # load at which g_R first falls to +f·W (fragility band)
    fragile_minus_kN: float = np.nan  # load at which g_R first falls to −f·W

    @property
    def tipping_load_kN(self) -> float:
        """The published chart load: the safe end of the final bracket, the largest sampled
        load known not to tip (g_R(lo) > 0), never its midpoint (docs/numerics.md); inf when
        nothing tips below the search cap."""
        if not np.isfinite(self.hi_kN):
            return np.inf
        return self.lo_kN

    @property
    def bracket_kN(self) -> float:
        return self.hi_kN - self.lo_kN


@dataclass
class SearchLog:
    n_simulations: int = 0
    n_batches: int = 0
    samples: dict = field(default_factory=dict)  # W_kN -> g (nr,) in N
    on_batch: object = None  # called with the log after every batched integration (progress)
    # W_kN -> the validity flags' witness of its run (dynamics.witness; the validity column
    # of a chart point is read from the run that sampled its load, not from a second run)
    witness: dict = field(default_factory=dict)

    def batch_done(self, n_loads: int) -> None:
        """Count one batched integration of ``n_loads`` loads and report it."""
        self.n_simulations += n_loads
        self.n_batches += 1
        if self.on_batch is not None:
            self.on_batch(self)


def _jack_reactions(model, settings, loads_kN, witness: dict | None = None):
    """θ(t) and F_A (n_loads, nt) of one batch; with ``witness`` (a dict) the witness of each
    run's validity flags is stored in it under its load."""
    if witness is None:
        _, theta, FA = simulate_batch(model, settings, loads_kN, jack_only=True)
        return theta, FA
    _, theta, FA, wit = simulate_batch(model, settings, loads_kN, jack_only=True, witness=True)
    witness.update(zip((float(w) for w in loads_kN), wit))
    return theta, FA


def rigid_tipping_loads_kN(model: CraneModel, settings: RunSettings, radii_m,
                           log: SearchLog | None = None) -> np.ndarray:
    """Exact rigid-boom dynamic tipping loads: F_A(t; W) = a(t) + W b(t), from two loads.

    Any two loads give a and b exactly; they are taken on the crane's scale, half and all of
    the static tipping load at the chart's largest radius (docs/model.md §6)."""
    rigid = model if model.rigid else model.as_rigid()
    w1, w2 = rigid_probe_loads_kN(rigid, radii_m)
    theta, FA = _jack_reactions(rigid, settings, [w1, w2])
    if log is not None:
        log.batch_done(2)
    return rigid_zero_loads_kN(theta, FA, w1, w2, rigid.geometry.theta_at_radius(
        np.asarray(radii_m, float)))


def rigid_probe_loads_kN(rigid: CraneModel, radii_m) -> tuple[float, float]:
    """The two loads of :func:`rigid_tipping_loads_kN` (kN)."""
    radii = np.asarray(radii_m, float)
    w2 = float(static_tipping_load_N(rigid, rigid.geometry.theta_at_radius(radii.max()))[0]) / 1e3
    w2 = w2 if np.isfinite(w2) and w2 > 0 else rigid.chassis_weight_N / 1e3
    return 0.5 * w2, w2


def rigid_zero_loads_kN(theta, FA, w1: float, w2: float, theta_R) -> np.ndarray:
    """The smallest load that tips anywhere at θ ≥ θ_R, from the rigid runs of two loads:
    ``FA`` (2, nt) of the loads w1, w2 over the steps θ(t)."""
    slope = (FA[1] - FA[0]) / (w2 - w1)  # N per kN
    base = FA[0] - w1 * slope
    with np.errstate(divide="ignore", invalid="ignore"):
        w_zero = np.where(slope < 0, -base / slope, np.where(base <= 0, 0.0, np.inf))
    w_zero = np.maximum(w_zero, 0.0)
    # the smallest load that tips anywhere at θ ≥ θ_R (min over the steps; the boundary step
    # is included through interpolation of base and slope)
    theta_R = np.atleast_1d(theta_R)
    out = np.empty(len(theta_R))
    order = np.argsort(theta)
    for i, thr in enumerate(theta_R):
        cand = list(w_zero[theta >= thr])
        if theta[order][0] <= thr <= theta[order][-1]:
            a = np.interp(thr, theta[order], base[order])
            b = np.interp(thr, theta[order], slope[order])
            cand.append(-a / b if b < 0 else (0.0 if a <= 0 else np.inf))
        out[i] = min(cand) if cand else np.inf
    return out


DEFAULT_SCAN_FACTORS = (0.97, 1.03)
#: Loads integrated together at most (one batch): bounds the memory of a search whatever the
#: number of radii (a batch holds every load's states at every output step).
BATCH_LOADS = 32


def dynamic_tipping_loads(model: CraneModel, settings: RunSettings, radii_m, tolerance_kN: float,
                          guess_kN, scan_factors=DEFAULT_SCAN_FACTORS,
                          fragility_fraction: float = 0.05,
                          max_load_kN: float | None = None, max_rounds: int = 40,
                          batch_size: int = BATCH_LOADS, log: SearchLog | None = None,
                          g_of_loads=None) -> list[ChartPoint]:
    """Smallest W with g_R(W) ≤ 0 at each radius, to within ``tolerance_kN``
    (docs/model.md §6.3–6.4).

    ``guess_kN``: the first guess per radius (the chart uses :func:`first_guess_kN`); a radius
    without a finite positive guess starts from its static tipping load. ``scan_factors``
    (chart.scan_factors_of_rigid) and ``fragility_fraction`` (chart.fragility_fraction_of_load)
    come from the config. ``g_of_loads(loads) -> g (n_loads, n_columns)`` replaces the jack
    reaction (slewing sectors); the search itself is :func:`bracket_search`.
    """
    log = log or SearchLog()
    radii_m = np.asarray(radii_m, float)
    theta_R = model.geometry.theta_at_radius(radii_m)
    guess = np.asarray(guess_kN, float)
    finite = np.isfinite(guess) & (guess > 0)
    if not finite.all():
        static_kN = static_tipping_load_N(model, theta_R) / 1e3
        usable = np.isfinite(static_kN) & (static_kN > 0)
        fallback = np.where(usable, static_kN, model.chassis_weight_N / 1e3)
        guess = np.where(finite, guess, fallback)
    if g_of_loads is None:
        def g_of_loads(loads):
            return min_reaction_beyond(*_jack_reactions(model, settings, loads, log.witness),
                                       theta_R)
    brackets = bracket_search(g_of_loads, guess, tolerance_kN, scan_factors, fragility_fraction,
                              max_load_kN, max_rounds, batch_size, log)
    return [ChartPoint(r, th, *b) for r, th, b in zip(radii_m, theta_R, brackets)]


def bracket_search(g_of_loads, guess_kN, tolerance_kN: float, scan_factors=DEFAULT_SCAN_FACTORS,
                   fragility_fraction: float = 0.05, max_load_kN: float | None = None,
                   max_rounds: int = 40, batch_size: int = BATCH_LOADS,
                   log: SearchLog | None = None) -> list[tuple]:
    """:func:`bracket_rounds` with every round's loads evaluated by ``g_of_loads`` (in batches of
    at most ``batch_size`` loads); samples are kept in ``log.samples``."""
    log = log or SearchLog()
    samples = log.samples

    def evaluate(loads):
        loads = new_loads(loads, samples)
        for chunk in np.array_split(loads, -(-len(loads) // batch_size)) if loads else []:
            chunk = [float(w) for w in chunk]
            for w, gw in zip(chunk, np.asarray(g_of_loads(chunk), float)):
                samples[w] = gw
            log.batch_done(len(chunk))

    rounds = bracket_rounds(guess_kN, tolerance_kN, scan_factors, fragility_fraction,
                            max_load_kN, max_rounds, samples)
    try:
        while True:
            evaluate(next(rounds))
    except StopIteration as stop:
        return stop.value


def new_loads(loads, samples) -> list[float]:
    """The loads of a round not sampled yet, as :func:`bracket_rounds` keys them (rounded)."""
    return sorted({round(float(w), 9) for w in loads if w > 0} - set(samples))


def bracket_rounds(guess_kN, tolerance_kN: float, scan_factors=DEFAULT_SCAN_FACTORS,
                   fragility_fraction: float = 0.05, max_load_kN: float | None = None,
                   max_rounds: int = 40, samples: dict | None = None):
    """The search as a generator: it yields the loads to sample next; before resuming it,
    the caller stores g(W) (n_columns,) of each new load (:func:`new_loads`) in ``samples``
    (W → g). Its return value (``StopIteration.value``) is the result of :func:`bracket_search`.

    Per column i the bracket [lo, hi] of the smallest sampled load that tips,
    g_i(lo) > 0 ≥ g_i(hi), hi − lo ≤ ``tolerance_kN`` (docs/model.md §6.4); pure search logic:
    ``g_of_loads(loads) -> (n_loads, n_columns)`` is the only physics, every sample is shared
    by all columns.

    1. scan: ``guess × scan_factors`` per column;
    2. the bracket of a column is [largest sampled W below its smallest tipping sample, that
       sample]. Not bracketed yet: a secant step from the two sampled loads nearest the
       missing side (at most ×0.5 down, ×1.5 up), sampled at the step × ``scan_factors``;
    3. refine: per round, the two loads ±0.45 tol around the root estimated in the bracket
       (:func:`_root_estimate`: quadratic through the bracket and its nearest sample, else
       regula falsi; g is smooth over a bracket, so these usually close it); only when the
       bracket did not at least halve since the last round, also its midpoint (guaranteed
       progress, and a sample inside a sawtooth of g).

    4. fragility (:func:`fragility_loads`) from the samples, with an extra load per band end
       where no sample lies close outside it (:func:`_fragility_probes`; at most 2 rounds).

    Returns (lo, hi, fragile_plus, fragile_minus) per column; hi = inf when nothing tips up to
    ``max_load_kN`` (default 20 × the largest guess), lo = 0 when the smallest load tips.
    """
    guess = np.asarray(guess_kN, float)
    factors = np.asarray(scan_factors, float)
    cap = max_load_kN if max_load_kN is not None else 20.0 * guess.max()
    floor = 1e-3 * max(tolerance_kN, 1e-3)
    samples = {} if samples is None else samples
    n_col = len(guess)

    yield [min(gi * f, cap) for gi in guess for f in factors]
    done: list[tuple | None] = [None] * n_col
    last_width = np.full(n_col, np.inf)
    probed = np.zeros(n_col, int)  # rounds of fragility probes (at most 2 per column)
    for _ in range(max_rounds):
        proposals = []
        W = np.array(sorted(samples))
        G = np.array([samples[w] for w in W])  # (nW, n_col)
        for i in range(n_col):
            if done[i] is not None:
                continue
            j = _first_tipping(G[:, i])
            if j is None:
                if W[-1] >= cap:
                    done[i] = (W[-1], np.inf, np.nan, np.nan)
                else:
                    step = _secant_step(W[-2:], G[-2:, i], W[-1], min(1.5 * W[-1], cap), up=True)
                    proposals += _around(step, factors, W[-1], min(1.5 * W[-1], cap))
                continue
            if j == 0:
                if W[0] <= floor:
                    done[i] = (0.0, W[0], np.nan, np.nan)
                else:
                    step = _secant_step(W[:2], G[:2, i], max(0.5 * W[0], floor), W[0], up=False)
                    proposals += _around(step, factors, max(0.5 * W[0], floor), W[0])
                continue
            lo, hi = W[j - 1], W[j]
            width = hi - lo
            if width <= tolerance_kN * (1 + 1e-9):
                probes = [] if probed[i] >= 2 else _fragility_probes(W, G[:, i], lo, hi,
                                                                         fragility_fraction, cap)
                probed[i] += 1
                if probes:
                    proposals += probes
                    continue
                done[i] = (lo, hi, *fragility_loads(W, G[:, i], 0.5 * (lo + hi),
                                                    fragility_fraction))
                continue
            proposals += _refinement_loads(lo, hi, _root_estimate(W, G[:, i], j), tolerance_kN,
                                           split=width > 0.5 * last_width[i])
            last_width[i] = width
        if not proposals:
            break
        yield proposals
    W = np.array(sorted(samples))
    for i in range(n_col):
        if done[i] is None:  # not converged in max_rounds: report the bracket as it stands
            j = _first_tipping(np.array([samples[w][i] for w in W]))
            done[i] = (W[j - 1] if j else 0.0, W[j] if j is not None else np.inf, np.nan, np.nan)
    return done


def _first_tipping(g) -> int | None:
    """Index of the lowest sampled load (loads ascending) with g_R ≤ 0, or None."""
    tips = np.nonzero(np.asarray(g) <= 0)[0]
    return int(tips[0]) if len(tips) else None


def _secant_step(W2, g2, lo, hi, up: bool) -> float:
    """Root of the secant through two samples, kept in [lo, hi]; the far end of [lo, hi]
    (``hi`` going up, ``lo`` going down: the largest allowed step) when the secant is not
    usable (one sample, g not falling with W)."""
    far = hi if up else lo
    if len(W2) < 2 or not np.all(np.isfinite(g2)) or W2[1] == W2[0]:
        return far
    slope = (g2[1] - g2[0]) / (W2[1] - W2[0])
    if not slope < 0:
        return far
    root = W2[-1] - g2[-1] / slope
    return float(min(max(root, lo), hi))


def _around(step, factors, lo, hi) -> list[float]:
    """The scan pattern ``step × factors`` restricted to the open interval (lo, hi) still
    unknown; the step itself if no factor lands there."""
    pts = [step * f for f in factors if lo < step * f < hi]
    return pts or [min(max(step, lo), hi)]


def _root_estimate(W, g, j) -> float:
    """Root of g in the bracket [W[j−1], W[j]]: the quadratic through the bracket ends and
    the nearest sample outside it (within 10 % of the bracket's load), when that quadratic has
    exactly one root in the bracket (smooth g: error O(h³)); else regula falsi."""
    lo, hi, g_lo, g_hi = W[j - 1], W[j], g[j - 1], g[j]
    secant = lo + (hi - lo) * g_lo / (g_lo - g_hi)
    near = [k for k in (j - 2, j + 1) if 0 <= k < len(W) and abs(W[k] - 0.5 * (lo + hi)) < 0.1 * hi]
    if not near:
        return secant
    k = min(near, key=lambda k: min(abs(W[k] - lo), abs(W[k] - hi)))
    x, y = np.array([lo, hi, W[k]]), np.array([g_lo, g_hi, g[k]])
    if not np.all(np.isfinite(y)):
        return secant
    coef = np.polyfit(x - lo, y, 2)
    roots = np.roots(coef) + lo if coef[0] != 0 else np.array([secant])
    inside = [r.real for r in np.atleast_1d(roots) if abs(r.imag) < 1e-12 and lo < r.real < hi]
    return inside[0] if len(inside) == 1 else secant


def _refinement_loads(lo, hi, root, tol, split=False):
    """Loads to sample in a bracket: the two ±0.45 tol around the estimated root (they close
    the bracket when the root is within 0.45 tol of the estimate), kept inside the bracket;
    with ``split`` its midpoint as well (halves the bracket whatever g does)."""
    width = hi - lo
    inner = (lo + 0.02 * width, hi - 0.02 * width)
    pts = [min(max(root + d, inner[0]), inner[1]) for d in (-0.45 * tol, 0.45 * tol)]
    if split:
        pts.append(lo + 0.5 * width)
    return pts


def _fragility_probes(W, g, lo, hi, fraction: float, cap: float) -> list[float]:
    """Loads that let :func:`fragility_loads` interpolate each band end between near samples.

    The band half-width is estimated as f·W_tip / |slope| with the secant of g across the
    samples nearest to ±10 % of the bracket (the bracket's own ends are too close for a
    slope). A band end is "missing" when no sample on its outer side lies within 2 half-widths
    of the bracket: +f·W needs a sample below with g > +f·W, −f·W one above with g ≤ −f·W.
    The probe sits 1.5 half-widths out (exactly the band end's outer neighbour if g is affine).
    """
    mid = 0.5 * (lo + hi)
    level = fraction * mid * 1e3
    near = (W >= 0.9 * mid) & (W <= 1.1 * mid)
    a, b = np.nonzero(near & (W <= lo))[0], np.nonzero(near & (W >= hi))[0]
    ia = a[0] if len(a) else np.searchsorted(W, lo)
    ib = b[-1] if len(b) else np.searchsorted(W, hi)
    if W[ib] <= W[ia] or not g[ib] < g[ia]:
        return []
    half = level / ((g[ia] - g[ib]) / (W[ib] - W[ia]))  # kN
    out = []
    below = W < lo
    if not np.any(below & (W >= mid - 2 * half) & (g > level)):
        out.append(mid - 1.5 * half)
    above = W > hi
    if not np.any(above & (W <= mid + 2 * half) & (g <= -level)):
        out.append(min(mid + 1.5 * half, cap))
    return [w for w in out if w > 0]


def fragility_loads(W, g, tipping_kN: float, fraction: float) -> tuple[float, float]:
    """Loads where g first falls to +f·W_tip and to −f·W_tip (linear between the samples;
    NaN when no sample reaches the level): far apart = a flat, fragile root."""
    level_N = fraction * tipping_kN * 1e3
    out = []
    for level in (level_N, -level_N):
        below = np.nonzero(g <= level)[0]
        if len(below) == 0:
            out.append(np.nan)
            continue
        j = below[0]
        out.append(float(W[0] if j == 0 else
                         W[j - 1] + (W[j] - W[j - 1]) * (g[j - 1] - level) / (g[j - 1] - g[j])))
    return out[0], out[1]


def _with_fragility(p: ChartPoint, W, g, fraction: float) -> ChartPoint:
    """The point with its fragility band (:func:`fragility_loads`), its level f·W taken at
    the bracket's middle (the root's estimate), as :func:`bracket_search` does."""
    mid = 0.5 * (p.lo_kN + p.hi_kN) if np.isfinite(p.hi_kN) else np.inf
    p.fragile_plus_kN, p.fragile_minus_kN = fragility_loads(W, g, mid, fraction)
    return p


def rated_load_kN(tipping_kN, safety_factor=None, stability_percent=None, structural_limit_kN=None):
    """Rated load = tipping load / safety factor (or × stability %), capped by a structural limit."""
    t = np.asarray(tipping_kN, float)
    rated = t * (stability_percent / 100.0) if stability_percent is not None else t / (safety_factor or 1.0)
    if structural_limit_kN is not None:
        rated = np.minimum(rated, structural_limit_kN)
    return rated
