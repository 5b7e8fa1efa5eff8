"""Slewing sectors: tipping about every edge of the outrigger footprint (README "Slewing sectors").

The dynamics stay planar in the boom's vertical plane; the slew angle ψ turns that plane (and
the superstructure with its counterweight) about the slew axis S, while the carrier and its
four jacks stay put. Plan frame: x as the boom plane's x at ψ = 0, y lateral (left), z up; the
jack contacts lie at the ground height z_g (the height of ``points.jack_front_m``).

The moving bodies act on the chassis through A0 and B0 with a planar force system; only two of
its numbers matter for tipping about any horizontal line: the vertical resultant V and the
moment M_S about the slew axis at ground height, S_g = (x_S, z_g), in the boom plane
(M = Σ (r − S_g) × F, counter-clockwise with x towards the boom). A planar force F at (x, z)
sits in plan at S + (x − x_S) u, u = (cos ψ, sin ψ), with horizontal part F_x u. Its moment
about an edge (point P, outward normal n) that holds the crane down is d F_z − h F_n, with
d = n·(r − P) and h = z − z_g (equation (21)'s terms, generalised). Summed:

    M_e(ψ) = n·(S − P) V + (n·u(ψ)) M_S − W_car n·(c_car − P)

(V, M_S include the turning weights: superstructure and counterweight). At ψ = 0 about the
front edge this is A·F_A of equation (21). The crane tips about e when M_e ≤ 0; M_e / a_e,
a_e the largest distance of a jack from the edge, is the "equivalent reaction" (F_A itself
for the front edge at ψ = 0). Over a sector ψ ∈ [ψ1, ψ2], n·u = cos(ψ − φ_n) spans an interval
[c_lo, c_hi] known in closed form, and M_e is affine in it: the sector minimum is exact.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

EDGE_NAMES = ("front", "left", "rear", "right")  # edge k runs from jack k to jack k+1
JACK_KEYS = ("jack_front_right_m", "jack_front_left_m", "jack_rear_left_m", "jack_rear_right_m")
TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class Footprint:
    """The carrier's jacks and weights in plan, and the superstructure's turning weights."""

    jacks_xy_m: np.ndarray  # (4, 2): front right, front left, rear left, rear right (anticlockwise)
    ground_z_m: float  # height of the jack contacts in the boom plane
    slew_axis_xy_m: np.ndarray  # (2,) S in plan
    slew_axis_x_plane_m: float  # x_S in the boom plane (points.slew_axis_x_m)
    carrier_weight_N: float
    carrier_cg_xy_m: np.ndarray  # (2,)
    turning_weights_N: np.ndarray  # (k,) superstructure, counterweight
    turning_x_m: np.ndarray  # (k,) their x in the boom plane


@dataclass(frozen=True)
class Edges:
    """Edges of the support polygon: start point, outward unit normal, lever a_e (m)."""

    point_m: np.ndarray  # (4, 2)
    normal: np.ndarray  # (4, 2)
    lever_m: np.ndarray  # (4,) largest distance of a jack from the edge line

    @property
    def normal_angle_rad(self) -> np.ndarray:
        return np.arctan2(self.normal[:, 1], self.normal[:, 0])


@dataclass(frozen=True)
class Sector:
    """Slew angles ψ in [lo, hi] (rad, hi ≥ lo; hi − lo ≥ 2π is the full circle)."""

    name: str
    lo_rad: float
    hi_rad: float

    @property
    def range_deg(self) -> tuple[float, float]:
        return math.degrees(self.lo_rad), math.degrees(self.hi_rad)


def support_edges(jacks_xy_m) -> Edges:
    """Edges of the convex polygon of the jacks (anticlockwise in plan)."""
    P = np.asarray(jacks_xy_m, float)
    Q = np.roll(P, -1, axis=0)
    t = Q - P
    t = t / np.linalg.norm(t, axis=1)[:, None]
    n = np.stack([t[:, 1], -t[:, 0]], -1)  # right of the direction of travel = outward
    dist = -((P[None, :, :] - P[:, None, :]) * n[:, None, :]).sum(-1)  # (edge, jack), inside > 0
    return Edges(P, n, dist.max(1))


def footprint_from_config(cfg) -> Footprint:
    """The footprint of a config with a ``footprint`` section. The carrier carries the rest of
    chassis.weight_N, its centre x chosen so that the chassis' weight still acts at
    points.chassis_cg_x_m at ψ = 0 (so ψ = 0 reproduces equation (21))."""
    f, c, p = cfg.footprint, cfg.chassis, cfg.points
    jacks = np.array([getattr(f, k) for k in JACK_KEYS], float)
    w_car = c.weight_N - f.superstructure_weight_N
    x_car = (c.weight_N * p.chassis_cg_x_m - f.superstructure_weight_N * f.superstructure_cg_x_m) / w_car
    weights = [f.superstructure_weight_N] + ([c.counterweight_N] if c.counterweight_N > 0 else [])
    xs = [f.superstructure_cg_x_m] + ([c.counterweight_x_m] if c.counterweight_N > 0 else [])
    return Footprint(jacks, float(p.jack_front_m[1]), np.array([p.slew_axis_x_m, f.slew_axis_y_m]),
                     float(p.slew_axis_x_m), float(w_car), np.array([x_car, f.carrier_cg_y_m]),
                     np.array(weights, float), np.array(xs, float))


def mirrored(fp: Footprint) -> Footprint:
    """The carrier mirrored front to rear about the slew axis (x → 2 x_S − x in plan; the
    superstructure turns with the boom and is unchanged): slew angle ψ becomes π − ψ. The
    mirror reverses the jacks' orientation: the new front right jack is the old rear right."""
    xS = fp.slew_axis_xy_m[0]
    j = fp.jacks_xy_m.copy()
    j[:, 0] = 2 * xS - j[:, 0]
    car = fp.carrier_cg_xy_m.copy()
    car[0] = 2 * xS - car[0]
    return Footprint(j[[3, 2, 1, 0]], fp.ground_z_m, fp.slew_axis_xy_m, fp.slew_axis_x_plane_m,
                     fp.carrier_weight_N, car, fp.turning_weights_N, fp.turning_x_m)


def standard_sectors(fp: Footprint) -> dict[str, Sector]:
    """Over front / left / rear / right: the slew angles between the lines from the slew axis
    through the two jacks of that edge; '360': all angles."""
    d = fp.jacks_xy_m - fp.slew_axis_xy_m
    ang = np.arctan2(d[:, 1], d[:, 0])  # FR < 0 < FL for a crane around its slew axis
    out = {}
    for k, name in enumerate(EDGE_NAMES):
        lo, hi = ang[k], ang[(k + 1) % 4]
        while hi <= lo:
            hi += TWO_PI
        if name == "rear" and lo < 0:
            lo, hi = lo + TWO_PI, hi + TWO_PI
        out[name] = Sector(name, float(lo), float(hi))
    out["360"] = Sector("360", 0.0, TWO_PI)
    return out


#: Sectors of one --slew at most: each is a column of every search round (docs/limits.md).
MAX_SECTORS = 16


def _angle_name(text: str) -> str:
    """A sector name from angles: 'psi' in front of a negative one (a CSV cell may not start
    with '-': spreadsheets read it as a formula, docs/limits.md)."""
    return f"psi{text}" if text[:1] in "-+" else text


def parse_slew(text: str, fp: Footprint) -> list[Sector]:
    """``front,rear,360``, single angles (``90``) or ranges (``30:60``), degrees; ValueError
    with what is allowed. At most MAX_SECTORS sectors."""
    std = standard_sectors(fp)
    out = []
    tokens = [t.strip() for t in str(text).split(",") if t.strip()]
    if len(tokens) > MAX_SECTORS:
        raise ValueError(f"{str(text)[:40]!r}...: {len(tokens)} sectors: at most {MAX_SECTORS} "
                         f"per run (docs/limits.md)")
    for tok in tokens:
        if tok in std:
            out.append(std[tok])
            continue
        try:
            parts = [float(v) for v in tok.split(":")]
        except ValueError:
            parts = []
        if len(parts) == 1 and math.isfinite(parts[0]):
            r = math.radians(parts[0])
            out.append(Sector(_angle_name(f"{parts[0]:g}deg"), r, r))
        elif len(parts) == 2 and all(map(math.isfinite, parts)) and parts[0] <= parts[1]:
            out.append(Sector(_angle_name(f"{parts[0]:g}-{parts[1]:g}deg"),
                              math.radians(parts[0]), math.radians(parts[1])))
        else:
            raise ValueError(f"{tok!r}: allowed: {', '.join(std)}, an angle in degrees (90) or a "
                             f"range LOW:HIGH in degrees (30:60), comma-separated")
    if not out:
        raise ValueError(f"{text!r}: no sector given")
    if len({s.name for s in out}) != len(out):
        raise ValueError(f"{text!r}: a sector is given twice")
    return out


def cos_range(sector: Sector, phi_rad) -> tuple[np.ndarray, np.ndarray]:
    """Lowest and highest cos(ψ − φ) over the sector's ψ, per φ (closed form)."""
    phi = np.atleast_1d(np.asarray(phi_rad, float))
    a, b = sector.lo_rad - phi, sector.hi_rad - phi
    ends = np.stack([np.cos(a), np.cos(b)])
    full = sector.hi_rad - sector.lo_rad >= TWO_PI - 1e-12
    # the interval [a, b] holds a multiple of 2π (cos = 1) / an odd multiple of π (cos = −1)
    has_max = full | (np.floor(b / TWO_PI) >= np.ceil(a / TWO_PI))
    has_min = full | (np.floor((b - math.pi) / TWO_PI) >= np.ceil((a - math.pi) / TWO_PI))
    return np.where(has_min, -1.0, ends.min(0)), np.where(has_max, 1.0, ends.max(0))


def turning_loads(fp: Footprint, V_N, M_S_Nm):
    """V and M_S of the moving bodies plus the turning weights (superstructure, counterweight)."""
    W = fp.turning_weights_N
    V = np.asarray(V_N) - W.sum()
    M = np.asarray(M_S_Nm) - (W * (fp.turning_x_m - fp.slew_axis_x_plane_m)).sum()
    return V, M


def edge_margin_terms(fp: Footprint, edges: Edges, V_N, M_S_Nm):
    """M_e = a + c M_S with c = n·u(ψ): returns a (..., 4, nt) and M_S (..., 1, nt), both with
    the turning weights included, for the module docstring's edge moment."""
    V, M = turning_loads(fp, V_N, M_S_Nm)
    to_S = ((fp.slew_axis_xy_m - edges.point_m) * edges.normal).sum(-1)  # n·(S − P), (4,)
    to_car = ((fp.carrier_cg_xy_m - edges.point_m) * edges.normal).sum(-1)
    a = to_S[:, None] * V[..., None, :] - (fp.carrier_weight_N * to_car)[:, None]
    return a, M[..., None, :]


def edge_reactions_N(fp: Footprint, V_N, M_S_Nm, psi_rad) -> np.ndarray:
    """Equivalent reaction M_e / a_e about every edge at one slew angle, (..., 4, nt)."""
    edges = support_edges(fp.jacks_xy_m)
    a, M = edge_margin_terms(fp, edges, V_N, M_S_Nm)
    c = np.cos(psi_rad - edges.normal_angle_rad)[:, None]
    return (a + c * M) / edges.lever_m[:, None]


def sector_reaction_N(fp: Footprint, V_N, M_S_Nm, sector: Sector) -> np.ndarray:
    """Lowest equivalent reaction over the sector's slew angles and all edges, (..., nt): the
    crane tips somewhere in the sector exactly when it is ≤ 0."""
    edges = support_edges(fp.jacks_xy_m)
    a, M = edge_margin_terms(fp, edges, V_N, M_S_Nm)
    c_lo, c_hi = cos_range(sector, edges.normal_angle_rad)
    lowest = a + np.minimum(c_lo[:, None] * M, c_hi[:, None] * M)
    return (lowest / edges.lever_m[:, None]).min(-2)


def sector_lines(fp: Footprint, V_N, M_S_Nm, sector: Sector) -> np.ndarray:
    """The affine pieces of :func:`sector_reaction_N`: every edge at both extreme c, (..., 8, nt).
    Their minimum is the sector reaction; each is affine in the hook load for a rigid boom."""
    edges = support_edges(fp.jacks_xy_m)
    a, M = edge_margin_terms(fp, edges, V_N, M_S_Nm)
    c_lo, c_hi = cos_range(sector, edges.normal_angle_rad)
    lev = edges.lever_m[:, None]
    return np.concatenate([(a + c_lo[:, None] * M) / lev, (a + c_hi[:, None] * M) / lev], -2)


def first_tipping_affine_kN(theta, base, slope, theta_R) -> np.ndarray:
    """Smallest load W (kN) with base + W·slope ≤ 0 at some step with θ ≥ θ_R (and at θ_R by
    interpolation), per line: base, slope (nl, nt) -> (nl, nr). ∞ where no load tips."""
    theta = np.asarray(theta)
    with np.errstate(divide="ignore", invalid="ignore"):
        w0 = np.where(slope < 0, -base / slope, np.where(base <= 0, 0.0, np.inf))
    w0 = np.maximum(w0, 0.0)
    order = np.argsort(theta)
    ths = theta[order]
    out = np.full((base.shape[0], len(theta_R)), np.inf)
    for i, thr in enumerate(np.atleast_1d(theta_R)):
        mask = theta >= thr
        if mask.any():
            out[:, i] = w0[:, mask].min(1)
        if ths[0] <= thr <= ths[-1]:
            a = np.array([np.interp(thr, ths, f[order]) for f in base])
            b = np.array([np.interp(thr, ths, f[order]) for f in slope])
            with np.errstate(divide="ignore", invalid="ignore"):
                at = np.where(b < 0, -a / b, np.where(a <= 0, 0.0, np.inf))
            out[:, i] = np.minimum(out[:, i], np.maximum(at, 0.0))
    return out


def static_loads(model, theta):
    """V and M_S (about the slew axis at ground height) of the moving bodies at rest, rigid,
    without the hook load; and the tip's x. The weights of the mass points of :mod:`forces`."""
    from ..dynamics.forces import moving_masses

    th = np.atleast_1d(np.asarray(theta, float))
    nt = len(th)
    z = np.zeros(nt)
    e = np.zeros((nt, 0))
    rigid = model if model.rigid else model.as_rigid()
    upper, cyl, _, _ = moving_masses(rigid, th, z, z, e, e, e, np.zeros((nt, 2)),
                                     np.zeros((nt, 2)), np.zeros((nt, 2)), 0.0)
    g = model.gravity
    xS = model.geometry.slew_axis_x
    V = -g * (upper.m.sum(-1) + cyl.m.sum(-1))
    M = -g * ((upper.m * (upper.r[..., 0] - xS)).sum(-1) + (cyl.m * (cyl.r[..., 0] - xS)).sum(-1))
    x_tip = model.geometry.A0[0] + model.geometry.tip_station * np.cos(th)
    return V, M, x_tip


def static_sector_tipping_kN(model, fp: Footprint, sector: Sector, theta) -> np.ndarray:
    """Static tipping load (rigid crane at rest, rope vertical) per boom angle over a sector:
    the lowest over its angles and edges of the load that zeroes an edge moment."""
    V, M, x_tip = static_loads(model, theta)
    xS = model.geometry.slew_axis_x
    base = sector_lines(fp, V[None], M[None], sector)[0]  # (8, nt), no load
    per_N = sector_lines(fp, V[None] - 1.0, M[None] - (x_tip - xS)[None], sector)[0] - base
    per_kN = 1000.0 * per_N  # the lines are affine in (V, M): the difference is the load's part
    with np.errstate(divide="ignore", invalid="ignore"):
        w = np.where(per_kN < 0, -base / per_kN, np.where(base <= 0, 0.0, np.inf))
    return np.maximum(w, 0.0).min(0)
