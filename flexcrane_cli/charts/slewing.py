"""Slewing sectors: tipping about every edge of the outrigger footprint (docs/slewing.md).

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

A stand out of level (docs/load_cases.md §2): the ground (carrier plane) falls by α toward the
direction δ in plan (ground.tilt_direction_deg). In the carrier's frame gravity has the normal
part g cos α and the in-plane part g sin α toward d̂ = (cos δ, sin δ); the first scales the
weights' moments above by cos α, the second pushes every mass at its height h = z − z_g outward:

    M_e(ψ) = M_e^level(ψ) − (1 − cos α) M_e^weights(ψ) − sin α (n·d̂) Z,   Z = g Σ m h

(every weight; the load at the tip, where the rope's force acts), the slope's terms affine in
c = n·u(ψ) or free of ψ, so the sector minimum stays exact. The wind is taken horizontal in the
carrier's plane (its tilt with the slope, α × the wind's moment, is left out: 3e-4 of the
static tipping load at 2 % and 13.9 m/s). The static sector curves use this; the dynamic sector
search is refused on a slope (the motion itself changes with the slew angle there: first-order
corrections of the level stand's motion were 3.5 % off the planar tilted chart, docs §2).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..geometry.footprint import (EDGE_NAMES, JACK_KEYS, Edges, Footprint,  # noqa: F401
                                  footprint_from_config, support_edges)

TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class Sector:
    """Slew angles ψ in [lo, hi] (rad, hi ≥ lo; hi − lo ≥ 2π is the full circle)."""

    name: str
    lo_rad: float
    hi_rad: float

    @property
    def range_deg(self) -> tuple[float, float]:
        return math.degrees(self.lo_rad), math.degrees(self.hi_rad)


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
                     fp.carrier_weight_N, car, fp.turning_weights_N, fp.turning_x_m, fp.turning_z_m)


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


@dataclass(frozen=True)
class Slope:
    """The stand's slope in plan: α, and the direction δ (from the carrier's x) in which the
    ground falls (module docstring)."""

    tilt_rad: float
    direction_rad: float

    @classmethod
    def of(cls, model) -> "Slope | None":
        lc = model.load_case
        return cls(lc.tilt_rad, lc.tilt_direction_rad) if lc.tilt_rad else None


def edge_margin_terms(fp: Footprint, edges: Edges, V_N, M_S_Nm, slope: Slope | None = None,
                      Z_Nm=None):
    """M_e = a + c M_S with c = n·u(ψ): returns a (..., 4, nt) and M_S (..., 1, nt), both with
    the turning weights included, for the module docstring's edge moment. With a ``slope``:
    ``Z_Nm`` = (Z, V_w, M_w), the lever g Σ m h and the weights' own V and M_S ((..., nt)
    each); −(1 − cos α) times the weights' terms and −sin α (n·d̂) Z are added."""
    def level(V_, M_):
        V, M = turning_loads(fp, V_, M_)
        to_S = ((fp.slew_axis_xy_m - edges.point_m) * edges.normal).sum(-1)  # n·(S − P), (4,)
        to_car = ((fp.carrier_cg_xy_m - edges.point_m) * edges.normal).sum(-1)
        return to_S[:, None] * V[..., None, :] - (fp.carrier_weight_N * to_car)[:, None], M

    a, M = level(V_N, M_S_Nm)
    if slope is None or slope.tilt_rad == 0.0:
        return a, M[..., None, :]
    Z, Vw, Mw = Z_Nm
    ca, sa = math.cos(slope.tilt_rad), math.sin(slope.tilt_rad)
    nd = edges.normal @ np.array([math.cos(slope.direction_rad), math.sin(slope.direction_rad)])
    aw, Mw_ = level(Vw, Mw)
    a = a - (1 - ca) * aw - sa * nd[:, None] * np.asarray(Z, float)[..., None, :]
    return a, (M - (1 - ca) * Mw_)[..., None, :]


def edge_reactions_N(fp: Footprint, V_N, M_S_Nm, psi_rad, slope=None, Z_Nm=None) -> np.ndarray:
    """Equivalent reaction M_e / a_e about every edge at one slew angle, (..., 4, nt)."""
    edges = support_edges(fp.jacks_xy_m)
    a, M = edge_margin_terms(fp, edges, V_N, M_S_Nm, slope, Z_Nm)
    c = np.cos(psi_rad - edges.normal_angle_rad)[:, None]
    return (a + c * M) / edges.lever_m[:, None]


def sector_reaction_N(fp: Footprint, V_N, M_S_Nm, sector: Sector, slope=None,
                      Z_Nm=None) -> np.ndarray:
    """Lowest equivalent reaction over the sector's slew angles and all edges, (..., nt): the
    crane tips somewhere in the sector exactly when it is ≤ 0."""
    edges = support_edges(fp.jacks_xy_m)
    a, M = edge_margin_terms(fp, edges, V_N, M_S_Nm, slope, Z_Nm)
    c_lo, c_hi = cos_range(sector, edges.normal_angle_rad)
    lowest = a + np.minimum(c_lo[:, None] * M, c_hi[:, None] * M)
    return (lowest / edges.lever_m[:, None]).min(-2)


def sector_lines(fp: Footprint, V_N, M_S_Nm, sector: Sector, slope=None, Z_Nm=None) -> np.ndarray:
    """The affine pieces of :func:`sector_reaction_N`: every edge at both extreme c, (..., 8, nt).
    Their minimum is the sector reaction; each is affine in the hook load for a rigid boom."""
    edges = support_edges(fp.jacks_xy_m)
    a, M = edge_margin_terms(fp, edges, V_N, M_S_Nm, slope, Z_Nm)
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


def slope_lever_Nm(model, theta, load_N):
    """(Z, V_w, M_w) of the slope's terms (module docstring, :func:`edge_margin_terms`): the
    lever Z = g Σ m h of the moving bodies at their rigid positions at θ, the chassis weight at
    its height and the load at the tip, and the weights' V and M_S (the moving bodies' and the
    load's); (nt,) each for one ``load_N``."""
    from .tipping import dead_mass_points

    th = np.atleast_1d(np.asarray(theta, float))
    geo = model.geometry
    z_g, xS = geo.jack_front[1], geo.slew_axis_x
    m, x, y = dead_mass_points(model, th)
    W = float(load_N)
    x_tip = geo.A0[0] + geo.tip_station * np.cos(th)
    y_tip = geo.A0[1] + geo.tip_station * np.sin(th)
    g = model.gravity
    fixed = model.chassis_weight_N * (model.load_case.chassis_cg_y_m - z_g)
    Z = g * (m * (y - z_g)).sum(-1) + fixed + W * (y_tip - z_g)
    return Z, -g * m.sum(-1) - W, -g * (m * (x - xS)).sum(-1) - W * (x_tip - xS)


def static_sector_tipping_kN(model, fp: Footprint, sector: Sector, theta) -> np.ndarray:
    """Static tipping load (rigid crane at rest, rope vertical) per boom angle over a sector:
    the lowest over its angles and edges of the load that zeroes an edge moment; with the
    config's steady wind (in the boom plane, outward at every slew angle) and slope
    (docs/load_cases.md)."""
    lc = model.load_case
    if lc.tilt_rad == 0.0 and not lc.has_wind:
        return _static_sector_level_kN(model, fp, sector, theta)
    slope = Slope.of(model)
    th = np.atleast_1d(np.asarray(theta, float))
    V, M, x_tip = static_loads(model, th)
    xS, z_g = model.geometry.slew_axis_x, model.geometry.jack_front[1]
    y_tip = model.geometry.A0[1] + model.geometry.tip_station * np.sin(th)
    beta = F0 = 0.0
    if lc.has_wind:  # horizontal drag at its height: −F h about S at ground height
        q = lc.dynamic_pressure_Pa
        beta, F0 = q * lc.load_drag_area_m2_per_kg / model.gravity, q * lc.load_drag_area_m2
        if lc.boom_width_area_m2 is not None:
            yg = model.geometry.A0[1] + np.sin(th)[:, None] * model.boom.fe.cloud_s[None]
            M = M - lc.boom_wind_N(th) * (lc.boom_width_area_m2 * (yg - z_g)).sum(-1)
        M = M - F0 * (y_tip - z_g)
    Z0, Z1 = ([z[None] for z in slope_lever_Nm(model, th, w)] for w in (0.0, 1.0))
    base = sector_lines(fp, V[None], M[None], sector, slope, Z0)[0]  # (8, nt), no load
    per_N = sector_lines(fp, V[None] - 1.0, M[None] - (x_tip - xS + beta * (y_tip - z_g))[None],
                         sector, slope, Z1)[0] - base
    per_kN = 1000.0 * per_N  # the lines are affine in (V, M, Z): the difference is the load's part
    with np.errstate(divide="ignore", invalid="ignore"):
        w = np.where(per_kN < 0, -base / per_kN, np.where(base <= 0, 0.0, np.inf))
    return np.maximum(w, 0.0).min(0)


def _static_sector_level_kN(model, fp: Footprint, sector: Sector, theta) -> np.ndarray:
    """:func:`static_sector_tipping_kN` in still air on a level stand."""
    V, M, x_tip = static_loads(model, theta)
    xS = model.geometry.slew_axis_x
    base = sector_lines(fp, V[None], M[None], sector)[0]  # (8, nt), no load
    per_N = sector_lines(fp, V[None] - 1.0, M[None] - (x_tip - xS)[None], sector)[0] - base
    per_kN = 1000.0 * per_N  # the lines are affine in (V, M): the difference is the load's part
    with np.errstate(divide="ignore", invalid="ignore"):
        w = np.where(per_kN < 0, -base / per_kN, np.where(base <= 0, 0.0, np.inf))
    return np.maximum(w, 0.0).min(0)
