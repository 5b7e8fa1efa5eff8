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

from .model import CraneModel
from .simulate import RunSettings, simulate_batch


def static_tipping_load_N(model: CraneModel, theta) -> np.ndarray:
    """W_tip(θ) = [F_C·C − Σ m_i g (x_i − x_B)] / (x_C − x_B): rigid crane at rest
    (docs/model.md §6.2).

    Every moving mass at its rigid position: the boom's mass cloud, the bracket rod, the piston,
    the cylinder tube and the oil column; the rope hangs vertically from the tip.
    """
    theta = np.atleast_1d(np.asarray(theta, float))
    geo, g = model.geometry, model.gravity
    xB = geo.jack_front[0]
    b = model.boom
    moment = (b.fe.cloud_m[None] * (geo.A0[0] + np.outer(np.cos(theta), b.fe.cloud_s) - xB)).sum(1)
    ang = theta + model.bracket_angle_rad
    moment += model.bracket.mass_kg * (geo.A0[0] + model.bracket.centroid_m * np.cos(ang) - xB)
    D = geo.eye_position(theta)
    rel = D - np.asarray(geo.B0)
    s = np.hypot(rel[:, 0], rel[:, 1])
    ex = rel[:, 0] / s
    head = s - geo.piston_length
    moment += model.piston.mass_kg * (geo.B0[0] + (head + model.piston.centroid_m) * ex - xB)
    moment += model.cylinder.mass_kg * (geo.B0[0] + model.cylinder.centroid_m * ex - xB)
    moment += model.oil_density * model.oil_area_m2 * head * (geo.B0[0] + head / 2 * ex - xB)
    x_tip = geo.A0[0] + geo.tip_station * np.cos(theta)
    return (model.chassis_weight_N * geo.arm_chassis_m - g * moment) / (x_tip - xB)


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
        if not np.isfinite(self.hi_kN):
            return np.inf
        return 0.5 * (self.lo_kN + self.hi_kN)

    @property
    def bracket_kN(self) -> float:
        return self.hi_kN - self.lo_kN


@dataclass
class SearchLog:
    n_simulations: int = 0
    n_batches: int = 0
    samples: dict = field(default_factory=dict)  # W_kN -> g (nr,) in N
    on_batch: object = None  # called with the log after every batched integration (progress)

    def batch_done(self, n_loads: int) -> None:
        """Count one batched integration of ``n_loads`` loads and report it."""
        self.n_simulations += n_loads
        self.n_batches += 1
        if self.on_batch is not None:
            self.on_batch(self)


def _jack_reactions(model, settings, loads_kN):
    _, theta, FA = simulate_batch(model, settings, loads_kN, jack_only=True)
    return theta, FA


def rigid_tipping_loads_kN(model: CraneModel, settings: RunSettings, radii_m,
                           log: SearchLog | None = None) -> np.ndarray:
    """Exact rigid-boom dynamic tipping loads: F_A(t; W) = a(t) + W b(t), from two loads.

    Any two loads give a and b exactly; they are taken on the crane's scale, half and all of
    the static tipping load at the chart's largest radius (docs/model.md §6)."""
    rigid = model if model.rigid else model.as_rigid()
    radii = np.asarray(radii_m, float)
    w2 = float(static_tipping_load_N(rigid, rigid.geometry.theta_at_radius(radii.max()))[0]) / 1e3
    w2 = w2 if np.isfinite(w2) and w2 > 0 else rigid.chassis_weight_N / 1e3
    w1 = 0.5 * w2
    theta, FA = _jack_reactions(rigid, settings, [w1, w2])
    if log is not None:
        log.batch_done(2)
    slope = (FA[1] - FA[0]) / (w2 - w1)  # N per kN
    base = FA[0] - w1 * slope
    theta_R = rigid.geometry.theta_at_radius(np.asarray(radii_m, float))
    with np.errstate(divide="ignore", invalid="ignore"):
        w_zero = np.where(slope < 0, -base / slope, np.where(base <= 0, 0.0, np.inf))
    w_zero = np.maximum(w_zero, 0.0)
    # the smallest load that tips anywhere at θ ≥ θ_R (min over the steps; the boundary step
    # is included through interpolation of base and slope)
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


def dynamic_tipping_loads(model: CraneModel, settings: RunSettings, radii_m, tolerance_kN: float,
                          guess_kN, scan_factors=(0.6, 0.8, 0.9, 1.0, 1.1, 1.25),
                          fragility_fraction: float = 0.05,
                          max_load_kN: float | None = None, max_rounds: int = 40,
                          batch_size: int = 128, log: SearchLog | None = None,
                          g_of_loads=None) -> list[ChartPoint]:
    """Smallest W with g_R(W) ≤ 0 at each radius, to within ``tolerance_kN``.

    ``scan_factors`` (chart.scan_factors_of_rigid) and ``fragility_fraction``
    (chart.fragility_fraction_of_load) come from the config (docs/model.md §6).

    1. scan: loads around the guesses (the rigid chart), all radii sharing every simulation;
       a radius without a finite positive guess starts from its static tipping load;
    2. per radius the bracket is [largest sampled W below the smallest tipping sample, that
       sample]; extend it down or up when no sample tips or the lowest one does;
    3. refine: per round and radius, two loads around the secant root of the bracket (g is close
       to affine in W), clipped inside it, until every bracket is ≤ the tolerance.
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
    cap = max_load_kN if max_load_kN is not None else 20.0 * guess.max()
    floor = 1e-3 * max(tolerance_kN, 1e-3)
    samples = log.samples

    def evaluate(loads):
        loads = sorted({round(float(w), 9) for w in loads if w > 0} - set(samples))
        for k in range(0, len(loads), batch_size):
            chunk = loads[k:k + batch_size]
            # g_of_loads(loads) -> g (n_loads, n_columns): another reaction (slewing sectors)
            g = (g_of_loads(chunk) if g_of_loads is not None
                 else min_reaction_beyond(*_jack_reactions(model, settings, chunk), theta_R))
            for w, gw in zip(chunk, g):
                samples[w] = gw
            log.batch_done(len(chunk))

    evaluate([gi * f for gi in guess for f in scan_factors])
    points: list[ChartPoint | None] = [None] * len(radii_m)
    for _ in range(max_rounds):
        proposals = []
        W = np.array(sorted(samples))
        G = np.array([samples[w] for w in W])  # (nW, nr)
        for i in range(len(radii_m)):
            j = _first_tipping(G[:, i])
            if j is None:
                if W[-1] >= cap:
                    points[i] = ChartPoint(radii_m[i], theta_R[i], W[-1], np.inf)
                else:
                    proposals.append(min(W[-1] * 1.5, cap))
                continue
            if j == 0:
                if W[0] <= floor:
                    points[i] = ChartPoint(radii_m[i], theta_R[i], 0.0, W[0])
                else:
                    proposals.append(max(W[0] * 0.5, floor))
                continue
            lo, hi = W[j - 1], W[j]
            if hi - lo <= tolerance_kN * (1 + 1e-9):
                points[i] = _with_fragility(ChartPoint(radii_m[i], theta_R[i], lo, hi), W, G[:, i],
                                            fragility_fraction)
                continue
            proposals.extend(_refinement_loads(lo, hi, G[j - 1, i], G[j, i], tolerance_kN))
        if not proposals:
            break
        evaluate(proposals)
    W = np.array(sorted(samples))
    for i, p in enumerate(points):
        if p is None:  # not converged in max_rounds: report the bracket as it stands
            j = _first_tipping(np.array([samples[w][i] for w in W]))
            hi = W[j] if j is not None else np.inf
            lo = W[j - 1] if j else 0.0
            points[i] = ChartPoint(radii_m[i], theta_R[i], lo, hi)
    return points


def _first_tipping(g) -> int | None:
    """Index of the lowest sampled load (loads ascending) with g_R ≤ 0, or None."""
    tips = np.nonzero(np.asarray(g) <= 0)[0]
    return int(tips[0]) if len(tips) else None


def _refinement_loads(lo, hi, g_lo, g_hi, tol, n_split=4):
    """Loads to sample in a bracket: two around the secant root (g is close to affine in W,
    so these usually close the bracket at once) and an even split of the bracket (which
    guarantees progress and samples a sawtooth of g inside it)."""
    width = hi - lo
    root = lo + width * g_lo / (g_lo - g_hi)
    inner = (lo + 0.02 * width, hi - 0.02 * width)
    pts = [min(max(root + d, inner[0]), inner[1]) for d in (-0.45 * tol, 0.45 * tol)]
    if width > 2 * tol:
        pts += list(lo + width * np.arange(1, n_split) / n_split)
    return pts


def _with_fragility(p: ChartPoint, W, g, fraction: float) -> ChartPoint:
    """Loads where g first falls to +f·W and to −f·W, W the tipping load's weight (linear
    between samples): far apart = a flat, fragile root."""
    level_N = fraction * p.tipping_load_kN * 1e3
    for level, attr in ((level_N, "fragile_plus_kN"), (-level_N, "fragile_minus_kN")):
        below = np.nonzero(g <= level)[0]
        if len(below) == 0:
            continue
        j = below[0]
        if j == 0:
            val = W[0]
        else:
            val = W[j - 1] + (W[j] - W[j - 1]) * (g[j - 1] - level) / (g[j - 1] - g[j])
        setattr(p, attr, float(val))
    return p


def rated_load_kN(tipping_kN, safety_factor=None, stability_percent=None, structural_limit_kN=None):
    """Rated load = tipping load / safety factor (or × stability %), capped by a structural limit."""
    t = np.asarray(tipping_kN, float)
    rated = t * (stability_percent / 100.0) if stability_percent is not None else t / (safety_factor or 1.0)
    if structural_limit_kN is not None:
        rated = np.minimum(rated, structural_limit_kN)
    return rated
