"""Outrigger pad forces and ground bearing pressure over the slew angle (docs/lift_planning.md).

The chain, for any load state of the moving bodies (at rest, or one instant of a run):

1. their vertical force V and moment M_S about the slew axis at ground height, with the
   turning weights, give every edge's stabilising moment M_e(ψ) = a_e + (n_e·u(ψ)) M
   (:func:`~flexcrane_cli.charts.slewing.edge_margin_terms`: eq. (21) generalised, with the
   slope's terms on a tilted stand);
2. the four edge moments give the carrier's vertical load exactly: its resultant P and plan
   first moment Q (:func:`~flexcrane_cli.model.pads.edge_load_map`), affine in
   (cos ψ, sin ψ): X(ψ) = X0 + X1 cos ψ + X2 sin ψ;
3. a rigid carrier on four elastic pads shares it (:mod:`~flexcrane_cli.model.pads`).

In each active set of pads the forces are linear in X, so each pad's force is
A + B cos ψ + C sin ψ there: over a sector of slew angles its extremes lie at the sector's
ends, at a stationary angle atan2(C, B) (or + π) of some active set, or where a pad lifts off
(a zero of a four-pad force). Evaluating the true forces at these candidate angles gives the
exact largest and smallest pad force over the sector (closed form, no angle grid). The crane
tips somewhere in the sector exactly when an edge moment reaches zero
(:func:`~flexcrane_cli.charts.slewing.cos_range`); its pad forces are then not defined.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..geometry.footprint import support_edges
from ..model.pads import (PAD_NAMES, PadSupport, edge_load_map, pad_forces_N, regime_maps)
from .slewing import (TWO_PI, Sector, Slope, cos_range, edge_margin_terms, slope_lever_Nm,
                      static_loads)


@dataclass(frozen=True)
class CarrierLoad:
    """The carrier's vertical load X = (P, Q_x, Q_y) as X0 + X1 cos ψ + X2 sin ψ (..., 3), with
    the edge-moment terms (a: (..., 4), M: (...)) it came from."""

    X0: np.ndarray
    X1: np.ndarray
    X2: np.ndarray
    a: np.ndarray
    M: np.ndarray

    def at(self, psi_rad):
        """(P (...), Q (..., 2)) at slew angles ``psi_rad`` broadcast against the load's shape
        with one more trailing axis (the angles)."""
        c, s = np.cos(psi_rad), np.sin(psi_rad)
        X = self.X0[..., None, :] + self.X1[..., None, :] * c[..., None] + self.X2[..., None, :] * s[..., None]
        return X[..., 0], X[..., 1:]


def carrier_load(fp, V_N, M_S_Nm, slope: Slope | None = None, Z_Nm=None) -> CarrierLoad:
    """The carrier's load of the moving bodies' V and M_S (..., nt) (turning weights and the
    carrier's weight added): X0 etc. of shape (..., nt, 3)."""
    edges = support_edges(fp.jacks_xy_m)
    a, M = edge_margin_terms(fp, edges, V_N, M_S_Nm, slope, Z_Nm)  # (..., 4, nt), (..., 1, nt)
    a = np.moveaxis(a, -2, -1)
    M = M[..., 0, :]
    L = edge_load_map(fp.jacks_xy_m)  # (3, 4)
    n = edges.normal
    return CarrierLoad(a @ L.T, M[..., None] * (L @ n[:, 0]), M[..., None] * (L @ n[:, 1]), a, M)


def _in_sector(psi, sector: Sector):
    """ψ mapped into [lo, lo + 2π) and whether it lies in the sector."""
    width = sector.hi_rad - sector.lo_rad
    rel = np.mod(psi - sector.lo_rad, TWO_PI)
    inside = (rel <= width + 1e-12) | (width >= TWO_PI - 1e-12)
    return sector.lo_rad + rel, inside


def candidate_angles(sup: PadSupport, load: CarrierLoad, sector: Sector) -> np.ndarray:
    """Slew angles (..., nc) where the pad forces' extremes over the sector can lie (module
    docstring); NaN for a candidate outside the sector."""
    centre = sup.jacks_xy_m.mean(0)
    T = np.array([[1.0, 0.0, 0.0], [-centre[0], 1.0, 0.0], [-centre[1], 0.0, 1.0]])
    maps = (regime_maps(sup) @ T).reshape(20, 3)  # every active set's pad forces from X
    A, B, C = (load.X0 @ maps.T, load.X1 @ maps.T, load.X2 @ maps.T)  # (..., 20)
    phase = np.arctan2(C, B)
    amp = np.hypot(B, C)
    stationary = [phase, phase + math.pi]
    with np.errstate(invalid="ignore", divide="ignore"):
        half = np.arccos(np.clip(-A[..., :4] / amp[..., :4], -1.0, 1.0))  # four-pad zeros
    ok = np.abs(A[..., :4]) <= amp[..., :4]
    zeros = [np.where(ok, phase[..., :4] + half, np.nan), np.where(ok, phase[..., :4] - half, np.nan)]
    ends = np.broadcast_to(np.array([sector.lo_rad, sector.hi_rad]), A.shape[:-1] + (2,))
    psi = np.concatenate([ends, *stationary, *zeros], -1)
    mapped, inside = _in_sector(psi, sector)
    mapped = np.where(np.isfinite(psi), mapped, np.nan)
    mapped[..., :2] = ends  # the ends as given (a full circle's 2π stays 2π)
    return np.where(inside | (np.arange(psi.shape[-1]) < 2), mapped, np.nan)


def sector_tips(load: CarrierLoad, fp, sector: Sector) -> np.ndarray:
    """Whether the crane tips somewhere in the sector (an edge moment ≤ 0), (...)."""
    edges = support_edges(fp.jacks_xy_m)
    c_lo, c_hi = cos_range(sector, edges.normal_angle_rad)
    M = load.M[..., None]
    return (load.a + np.minimum(c_lo * M, c_hi * M) <= 0).any(-1)


@dataclass(frozen=True)
class PadExtremes:
    """Largest and smallest pad force over a sector (and over time when the load has a time
    axis), where they occur, and the largest bearing pressure."""

    max_N: np.ndarray
    max_pad: np.ndarray  # index into PAD_NAMES
    max_psi_rad: np.ndarray
    max_step: np.ndarray  # time step of the maximum (0 at rest)
    min_N: np.ndarray
    min_pad: np.ndarray
    min_psi_rad: np.ndarray
    lifts: np.ndarray  # a pad carries nothing somewhere (the crane stands on three)
    tips: np.ndarray
    max_kPa: np.ndarray | None = None  # with bearing areas
    max_kPa_pad: np.ndarray | None = None


def pad_extremes(sup: PadSupport, fp, load: CarrierLoad, sector: Sector, areas_m2=None,
                 steps=None) -> PadExtremes:
    """The extremes of the pad forces over the sector's slew angles and over the time steps
    (the load's last axis before (P, Q); ``steps``: a boolean mask of the steps that count,
    e.g. θ ≥ θ_R for a full-range motion). Leading axes are kept."""
    psi = candidate_angles(sup, load, sector)  # (..., nt, nc)
    P, Q = load.at(np.nan_to_num(psi))
    R, _ = pad_forces_N(sup, P, Q)  # (..., nt, nc, 4)
    valid = np.isfinite(psi)[..., None] & np.isfinite(R)
    if steps is not None:
        valid &= np.asarray(steps, bool)[..., :, None, None]
    tips = sector_tips(load, fp, sector)  # (..., nt)
    if steps is not None:
        tips = tips & np.asarray(steps, bool)
    tips = tips.any(-1)
    shape = R.shape[:-3]
    flat = R.reshape(shape + (-1,))
    vflat = valid.reshape(shape + (-1,))
    hi = np.where(vflat, flat, -np.inf)
    lo = np.where(vflat, flat, np.inf)
    i_hi, i_lo = hi.argmax(-1), lo.argmin(-1)
    nt, nc = R.shape[-3], R.shape[-2]

    def split(i):
        step, rest = np.divmod(i, nc * 4)
        cand, pad = np.divmod(rest, 4)
        return step, cand, pad

    s_hi, c_hi, p_hi = split(i_hi)
    s_lo, c_lo, p_lo = split(i_lo)
    psi_flat = psi.reshape(shape + (nt * nc,))
    take = lambda a, i: np.take_along_axis(a, i[..., None], -1)[..., 0]  # noqa: E731
    any_valid = vflat.any(-1) & ~tips
    nan = lambda x: np.where(any_valid, x, np.nan)  # noqa: E731
    out = dict(max_N=nan(take(hi, i_hi)), max_pad=p_hi, max_psi_rad=nan(take(psi_flat, s_hi * nc + c_hi)),
               max_step=s_hi, min_N=nan(take(lo, i_lo)), min_pad=p_lo,
               min_psi_rad=nan(take(psi_flat, s_lo * nc + c_lo)),
               lifts=any_valid & (take(lo, i_lo) <= 1e-9 * np.abs(take(hi, i_hi))), tips=tips)
    if areas_m2 is not None:
        pk = np.where(valid, R / np.asarray(areas_m2, float), -np.inf).reshape(shape + (-1,))
        i_p = pk.argmax(-1)
        out.update(max_kPa=nan(take(pk, i_p) / 1e3), max_kPa_pad=split(i_p)[2])
    return PadExtremes(**out)


# --- at rest ----------------------------------------------------------------------------------
def static_carrier_load(model, fp, theta, load_kN) -> CarrierLoad:
    """The carrier's load of the rigid crane at rest at boom angles θ (n,) with hook loads
    ``load_kN`` (n,) hanging vertically from the tip (a steady wind outward in the boom plane
    and the stand's slope as :func:`~flexcrane_cli.charts.slewing.static_sector_tipping_kN`
    takes them); shapes (n, 1, 3): one 'step' per angle."""
    th = np.atleast_1d(np.asarray(theta, float))
    W = np.broadcast_to(np.asarray(load_kN, float) * 1e3, th.shape)
    V, M, x_tip = static_loads(model, th)
    geo, lc = model.geometry, model.load_case
    xS, z_g = geo.slew_axis_x, geo.jack_front[1]
    y_tip = geo.A0[1] + geo.tip_station * np.sin(th)
    V, M = V - W, M - W * (x_tip - xS)
    if lc.has_wind:  # horizontal drag at its height: −F h about S at ground height
        q = lc.dynamic_pressure_Pa
        beta, F0 = q * lc.load_drag_area_m2_per_kg / model.gravity, q * lc.load_drag_area_m2
        if lc.boom_width_area_m2 is not None:
            yg = geo.A0[1] + np.sin(th)[:, None] * model.boom.fe.cloud_s[None]
            M = M - lc.boom_wind_N(th) * (lc.boom_width_area_m2 * (yg - z_g)).sum(-1)
        M = M - (F0 + beta * W) * (y_tip - z_g)
    slope, Z = Slope.of(model), None
    if slope is not None:
        Z = [np.array([slope_lever_Nm(model, t[None], w)[k][0] for t, w in zip(th, W)])[:, None]
             for k in range(3)]
    return carrier_load(fp, V[:, None], M[:, None], slope, Z)


def static_pad_forces_N(model, fp, sup: PadSupport, theta_rad: float, load_kN: float, psi_rad):
    """The four pad forces (npsi, 4) of the crane at rest at one boom angle and hook load, at
    slew angles ``psi_rad`` (NaN where it tips)."""
    load = static_carrier_load(model, fp, [theta_rad], [load_kN])
    P, Q = load.at(np.asarray(psi_rad, float)[None, None])
    return pad_forces_N(sup, P, Q)[0][0, 0]


def pad_name(i) -> str:
    return PAD_NAMES[int(i)]


def pad_history_N(cfg, psi_rad, V_N=None, M_S_Nm=None, edge_moments_Nm=None) -> np.ndarray | None:
    """The four pad forces over a run, (nt, 4) in N (NaN where it tips): from the moving
    bodies' V and M_S (nt,) at the slew angle(s) ``psi_rad`` (a luffing run), or from the
    edge moments (nt, 4) of a slew (:func:`~flexcrane_cli.dynamics.slew_simulate.edge_margins`).
    None without a footprint, or for a luffing run on a slope (its plane is the boom's at
    ψ = 0 only; docs/lift_planning.md)."""
    from ..model.pads import carrier_load_from_edges, pad_support_from_config
    from .slewing import footprint_from_config

    if cfg.footprint is None:
        return None
    fp, sup = footprint_from_config(cfg), pad_support_from_config(cfg)
    if edge_moments_Nm is not None:
        P, Q = carrier_load_from_edges(fp.jacks_xy_m, edge_moments_Nm)
    else:
        gr = getattr(cfg, "ground", None)
        if gr is not None and gr.tilt_percent > 0:
            return None
        load = carrier_load(fp, np.asarray(V_N, float)[None], np.asarray(M_S_Nm, float)[None])
        psi = np.broadcast_to(np.asarray(psi_rad, float), load.X0.shape[1:2])
        X = load.X0[0] + load.X1[0] * np.cos(psi)[:, None] + load.X2[0] * np.sin(psi)[:, None]
        P, Q = X[:, 0], X[:, 1:]
    return pad_forces_N(sup, P, Q)[0]


def pad_history_columns(cfg, forces_N) -> dict[str, np.ndarray]:
    """``pad_<name>_N`` per pad and, with the pads' bearing size, ``pad_<name>_kPa``."""
    from ..model.pads import bearing_areas_m2

    if forces_N is None:
        return {}
    cols = {f"pad_{n}_N": forces_N[:, i] for i, n in enumerate(PAD_NAMES)}
    areas = bearing_areas_m2(cfg)
    if areas is not None:
        cols.update({f"pad_{n}_kPa": forces_N[:, i] / areas[i] / 1e3 for i, n in enumerate(PAD_NAMES)})
    return cols


def planar_slew_axis_loads(model, F_A0_N, F_B0_N):
    """V and M_S (about the slew axis at ground height) of the moving bodies' forces on the
    chassis at A0 and B0 (a luffing run's joint forces, eq. (21)'s), (nt,) each."""
    geo = model.geometry
    S = np.array([geo.slew_axis_x, geo.jack_front[1]])
    cross = lambda r, F: (r[0] - S[0]) * F[:, 1] - (r[1] - S[1]) * F[:, 0]  # noqa: E731
    return F_A0_N[:, 1] + F_B0_N[:, 1], cross(geo.A0, F_A0_N) + cross(geo.B0, F_B0_N)


def slew_pad_forces_N(crane, fp, sup, radius_m: float, slew_time_s: float, lo_rad: float,
                      hi_rad: float, load_kN: float):
    """One slew at a load (docs/slewing_motion.md; at rest after it for at least one swing
    period, as :func:`~flexcrane_cli.charts.slew_chart.slew_point`): (t, ψ(t), the pad forces
    (nt, 4) from its edge moments, its validity flags that fired)."""
    from dataclasses import replace

    from ..dynamics.slew_motion import build_slew_crane, slew_settings_from_config
    from ..dynamics.slew_simulate import simulate_slew
    from ..model.pads import carrier_load_from_edges

    cfg, model = crane.cfg, crane.run_model
    sl = getattr(cfg, "slewing", None)
    lateral = sl.lateral_modes if sl is not None and not model.rigid else 0
    cr = build_slew_crane(model, fp, radius_m, cfg, lateral)
    st = slew_settings_from_config(cfg, radius_m, slew_time_s, load_kN=load_kN,
                                   slew_from_rad=lo_rad, slew_to_rad=hi_rad)
    st = replace(st, dwell_s=max(st.dwell_s, 2 * math.pi * math.sqrt(cr.rope_length_m / cr.gravity)))
    res = simulate_slew(cr, st)
    P, Q = carrier_load_from_edges(fp.jacks_xy_m, res.margins_Nm)
    return res.t, res.psi, pad_forces_N(sup, P, Q)[0], [k for k, v in res.flags.items() if np.asarray(v).any()]


def run_extremes(F_N, psi_rad, areas_m2=None) -> PadExtremes:
    """:class:`PadExtremes` (one entry) of pad forces over a run (nt, 4) at its own slew angles
    (a slew); it tips where a force is not defined."""
    F = np.asarray(F_N, float)
    tips = not bool(np.isfinite(F).all())
    if tips:
        nan = np.array([np.nan])
        z = np.array([0])
        return PadExtremes(nan, z, nan, z, nan, z, nan, np.array([False]), np.array([True]),
                           None if areas_m2 is None else nan, None if areas_m2 is None else z)
    i, k = np.unravel_index(int(np.argmax(F)), F.shape)
    j, m = np.unravel_index(int(np.argmin(F)), F.shape)
    out = dict(max_N=np.array([F[i, k]]), max_pad=np.array([k]), max_psi_rad=np.array([psi_rad[i]]),
               max_step=np.array([i]), min_N=np.array([F[j, m]]), min_pad=np.array([m]),
               min_psi_rad=np.array([psi_rad[j]]),
               lifts=np.array([F[j, m] <= 1e-9 * F[i, k]]), tips=np.array([False]))
    if areas_m2 is not None:
        p = F / np.asarray(areas_m2, float)
        a, b = np.unravel_index(int(np.argmax(p)), p.shape)
        out.update(max_kPa=np.array([p[a, b] / 1e3]), max_kPa_pad=np.array([b]))
    return PadExtremes(**out)
