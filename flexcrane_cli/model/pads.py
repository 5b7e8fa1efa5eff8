"""Outrigger pad forces: a rigid carrier on four elastic pads (docs/lift_planning.md §1).

Four pads carry the carrier: three equilibrium equations, four unknowns, so the support is
statically indeterminate. The usual assumption closes it: the carrier is rigid and each pad a
linear spring k_i that pushes only (it lifts off, it never pulls). The carrier settles as a
plane, w(x, y) = a + b x + c y in plan, and

    R_i = k_i max(0, w(p_i)),    Σ R_i = P,    Σ R_i p_i = Q = P c_P,

P the vertical load on the carrier (N, down), c_P its centre in plan. The solution is the
minimum of the convex potential ½ Σ k_i max(0, w_i)² − (P a + Q·(b, c)); it exists and is
unique while c_P lies strictly inside the pads' polygon, and its active set is one of:

* all four pads in contact: a 3×3 linear system (K = Σ k_i [1, p_i][1, p_i]ᵀ);
* one pad j lifted (w_j ≤ 0): the other three carry the load statically determinately,
  whatever their stiffness.

(Two pads alone carry a load only on the line between them: the tipping limit.) Equal
stiffness (``support: equal_stiffness``) is the default; ``given_stiffness`` takes k_i from
the config (a soft spot under one pad). The common value of k never matters, only the ratios.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

PAD_NAMES = ("front_right", "front_left", "rear_left", "rear_right")  # footprint.JACK_KEYS order
#: Relative tolerance (of the load P) of a pad force or a settlement taken as zero.
_ZERO = 1e-10


@dataclass(frozen=True)
class PadSupport:
    """The four pads in plan (``jacks_xy_m``, (4, 2), footprint order) and their stiffnesses
    (only the ratios matter)."""

    jacks_xy_m: np.ndarray
    stiffness: np.ndarray  # (4,)

    @classmethod
    def of(cls, jacks_xy_m, stiffness=None) -> "PadSupport":
        k = np.ones(4) if stiffness is None else np.asarray(stiffness, float)
        return cls(np.asarray(jacks_xy_m, float), k / k.mean())


def _rows(sup: PadSupport) -> tuple[np.ndarray, np.ndarray]:
    """[1, x, y] per pad about the pads' centre (conditioning), and that centre."""
    centre = sup.jacks_xy_m.mean(0)
    X = sup.jacks_xy_m - centre
    return np.column_stack([np.ones(4), X]), centre


def regime_maps(sup: PadSupport) -> np.ndarray:
    """The linear maps (5, 4, 3) from (P, Q_x', Q_y') (Q' about the pads' centre) to the pad
    forces: [0] all four in contact, [1 + j] pad j lifted (its force 0)."""
    A, _ = _rows(sup)
    k = sup.stiffness
    out = np.zeros((5, 4, 3))
    K = (A * k[:, None]).T @ A
    out[0] = (A * k[:, None]) @ np.linalg.inv(K)  # R = k (A θ), K θ = rhs
    for j in range(4):
        keep = [i for i in range(4) if i != j]
        out[1 + j][keep] = np.linalg.inv(A[keep].T)  # A_kᵀ R_k = rhs
    return out


def gap_maps(sup: PadSupport) -> np.ndarray:
    """(4, 3): the settlement w_j of the carrier's plane at pad j in the regime with pad j
    lifted, from (P, Q') (in N per unit of the mean stiffness): w_j ≤ 0 there means pad j
    really hangs free."""
    A, _ = _rows(sup)
    k = sup.stiffness
    out = np.zeros((4, 3))
    maps = regime_maps(sup)
    for j in range(4):
        keep = [i for i in range(4) if i != j]
        w_keep = maps[1 + j][keep] / k[keep, None]  # (3, 3): settlements at the three pads
        plane = np.linalg.solve(A[keep], w_keep)  # (3, 3): plane coefficients per rhs unit
        out[j] = A[j] @ plane
    return out


def pad_forces_N(sup: PadSupport, P_N, Q_Nm) -> tuple[np.ndarray, np.ndarray]:
    """Pad forces (..., 4) in N for the vertical load ``P_N`` (...) and its plan first moment
    ``Q_Nm`` (..., 2) about the plan origin; and the lifted pad per entry (-1: none, 4: the
    load's centre is on or outside the pads' polygon: the crane tips, forces NaN)."""
    P = np.asarray(P_N, float)
    Q = np.asarray(Q_Nm, float)
    _, centre = _rows(sup)
    rhs = np.stack([P, Q[..., 0] - P * centre[0], Q[..., 1] - P * centre[1]], -1)  # (..., 3)
    maps = regime_maps(sup)
    R_all = np.einsum("rij,...j->...ri", maps, rhs)  # (..., 5, 4)
    gaps = np.einsum("jk,...k->...j", gap_maps(sup), rhs)  # (..., 4)
    tol = _ZERO * np.abs(P)[..., None]
    ok = np.empty(R_all.shape[:-1], bool)  # (..., 5)
    ok[..., 0] = (R_all[..., 0, :] >= -tol).all(-1)
    for j in range(4):
        ok[..., 1 + j] = (R_all[..., 1 + j, :] >= -tol).all(-1) & (gaps[..., j] <= tol[..., 0])
    inside = _inside(sup.jacks_xy_m, P, Q) & (P > 0)
    ok &= inside[..., None]
    regime = np.where(ok.any(-1), np.argmax(ok, -1), 5)
    R = np.take_along_axis(R_all, np.minimum(regime, 4)[..., None, None], -2)[..., 0, :]
    R = np.where((regime < 5)[..., None], np.maximum(R, 0.0), np.nan)
    lifted = np.where(regime == 0, -1, np.where(regime == 5, 4, regime - 1))
    return R, lifted


def _inside(jacks_xy_m, P, Q) -> np.ndarray:
    """Whether the load's centre Q/P lies strictly inside the pads' polygon (anticlockwise)."""
    J = np.asarray(jacks_xy_m, float)
    nxt = np.roll(J, -1, axis=0)
    t = nxt - J
    n = np.stack([t[:, 1], -t[:, 0]], -1) / np.linalg.norm(t, axis=1)[:, None]  # outward
    # n·(c − P_e) < 0 for every edge, written with c = Q / P (P > 0): n·Q − P n·P_e < 0
    lever = (n * J).sum(-1)
    scale = np.abs(P)[..., None] * np.linalg.norm(t, axis=1).max()
    s = np.einsum("ek,...k->...e", n, Q) - P[..., None] * lever
    return (s < -_ZERO * scale).all(-1)


def pad_support_from_config(cfg) -> PadSupport:
    """The pads of a config with a footprint: equal stiffness unless ``pads.support`` is
    ``given_stiffness`` (``pads.stiffness_N_per_m``, footprint order)."""
    from ..geometry.footprint import JACK_KEYS

    f = cfg.footprint
    jacks = np.array([getattr(f, k) for k in JACK_KEYS], float)
    pads = getattr(cfg, "pads", None)
    k = None
    if pads is not None and pads.support == "given_stiffness":
        k = np.asarray(pads.stiffness_N_per_m, float)
    return PadSupport.of(jacks, k)


def bearing_areas_m2(cfg) -> np.ndarray | None:
    """Area of the pad (or mat) under each jack (4,), m², from ``pads``; None when not given."""
    pads = getattr(cfg, "pads", None)
    if pads is None:
        return None
    if pads.bearing_sizes_m is not None:
        sizes = np.asarray(pads.bearing_sizes_m, float)
    elif pads.bearing_size_m is not None:
        sizes = np.tile(np.asarray(pads.bearing_size_m, float), (4, 1))
    else:
        return None
    return sizes[:, 0] * sizes[:, 1]


def edge_load_map(jacks_xy_m) -> np.ndarray:
    """(3, 4): the carrier's vertical load (P, Q_x, Q_y) from the loads' stabilising moments
    M_e about the four edges of the pads' polygon (:mod:`~flexcrane_cli.charts.slewing`).

    The pads balance the loads about every edge line: Σ_i R_i n_e·(p_i − P_e) = −M_e (n_e the
    outward normal, P_e a point of the edge), i.e. n_e·Q − P n_e·P_e = −M_e. Four equations,
    three unknowns, consistent (the polygon's edge moments are those of one force system):
    the least-squares solution is exact."""
    from ..geometry.footprint import support_edges

    e = support_edges(jacks_xy_m)
    E = np.column_stack([-(e.normal * e.point_m).sum(-1), e.normal])  # (4, 3)
    return -np.linalg.pinv(E)


def carrier_load_from_edges(jacks_xy_m, M_e_Nm) -> tuple[np.ndarray, np.ndarray]:
    """(P (...), Q (..., 2)) of :func:`edge_load_map` for edge moments ``M_e_Nm`` (..., 4)."""
    X = np.einsum("ke,...e->...k", edge_load_map(jacks_xy_m), np.asarray(M_e_Nm, float))
    return X[..., 0], X[..., 1:]
