"""The plain arrays the compiled engine (:mod:`.compiled`) reads: the drive and load-case
parameters, the sparse polynomial operator, the scratch size and the rigid bodies. Plain Python
(nothing here is compiled, so numba's per-file cache of :mod:`.compiled` stays valid).

Drive parameters (one float64 vector, :func:`drive_parameters`):
  [profile (0 cycloidal, 1 trapezoidal), s_start, v0, t1, t2, t3, K0, P, Q, branch sign,
   foot height h_A0 (y of A0 on a level stand), tip station L, rope anchor height,
   tilt α, q (Pa, 0: still air), gust rise time (s, 0: steady), load c·A per kg, load c·A,
   boom c_B, then Σλ_gΦ_x,g (n), Σλ_gΦ_y,g (n), Σλ_gG_g (n², row-major), λ_g (n_g)]
(load cases: docs/load_cases.md; the last blocks are the boom's drag vectors of
:func:`~flexcrane_cli.model.load_cases.boom_drag_vectors` and the side area of each quadrature
point).
"""
from __future__ import annotations

import math

import numpy as np

from ..model.load_cases import boom_drag_vectors

PROFILE_CODE = {"cycloidal": 0, "trapezoidal": 1}
#: indices in the drive parameters: tilt α, the wind's q, the load's drag, the boom's drag
DP_TILT, DP_WIND, DP_LOAD, DP_BOOM = 13, 14, 16, 18


def drive_parameters(drive) -> np.ndarray:
    """The float vector of a :class:`~flexcrane_cli.dynamics.equations.Drive` (see the module docstring)."""
    mot = drive.motion
    model = drive.model
    geo = model.geometry
    K0, P, Q = geo._stroke_coefficients()
    phase = math.atan2(Q, P)
    sign = math.copysign(1.0, math.sin(drive.theta_start - phase) or 1.0)
    lc = model.load_case
    b = model.boom
    lx, ly, lg = boom_drag_vectors(b, lc)
    q = lc.dynamic_pressure_Pa if lc.has_wind else 0.0
    lam = lc.boom_width_area_m2 if lc.boom_width_area_m2 is not None else np.zeros(
        len(b.fe.cloud_m))
    head = [PROFILE_CODE[mot.profile], mot.s_start, mot.v0, mot.t1, mot.t2,
            mot.motion_time_s, K0, P, Q, sign, model.foot_height_m, geo.tip_station,
            model.rope_anchor_height_m, lc.tilt_rad, q, drive.gust_rise_s,
            lc.load_drag_area_m2_per_kg, lc.load_drag_area_m2, lc.boom_drag_coefficient]
    return np.concatenate([np.array(head, float), lx, ly, lg.ravel(), lam]).astype(float)


#: Rows of the operator evaluated together by the compiled right-hand side (independent sums).
LANES = 4


def work_size(op, n: int) -> int:
    """Length of the scratch vector of :func:`~.compiled.rhs`."""
    return 2 * n + 1 + len(op.a) + op.W.shape[0] + 1 + n * n + 3 * n + 8


def sparse_operator(op):
    """The operator's W in the layout of the compiled right-hand side, with its monomials:
    rows in groups of :data:`LANES` (sorted by length, padded with zeros), each group's
    entries interleaved so that the compiled loop carries LANES independent sums (each row's
    own terms in its own order: the same sums as row by row). Returns (group pointers in
    slots of LANES entries, columns, values, target row of each lane (the row count for a
    padding lane), monomial factors a, b, c); columns, values and targets as (·, LANES)
    arrays; the index arrays unsigned (the compiled
    gathers then need no negative-index wrap-around)."""
    W = np.asarray(op.W, float)
    nrow = W.shape[0]
    rows = [np.flatnonzero(W[r]) for r in range(nrow)]
    order = sorted(range(nrow), key=lambda r: -len(rows[r]))
    order += [nrow] * (-len(order) % LANES)  # padding lanes
    ptr, cols, vals, targets = [0], [], [], []
    for g in range(0, len(order), LANES):
        lane_rows = order[g:g + LANES]
        length = max((len(rows[r]) for r in lane_rows if r < nrow), default=0)
        c = np.zeros((length, LANES), np.int64)
        v = np.zeros((length, LANES))
        for k, r in enumerate(lane_rows):
            if r < nrow and len(rows[r]):
                c[:len(rows[r]), k] = rows[r]
                c[len(rows[r]):, k] = rows[r][-1]  # padding: 0 × a monomial of the row
                v[:len(rows[r]), k] = W[r, rows[r]]
        cols.append(c)
        vals.append(v)
        targets += lane_rows
        ptr.append(ptr[-1] + length)
    col = np.concatenate(cols) if cols else np.zeros((0, LANES), np.int64)
    val = np.concatenate(vals) if vals else np.zeros((0, LANES))
    return (np.asarray(ptr, np.uint32), np.ascontiguousarray(col, np.uint32), val,
            np.asarray(targets, np.uint32).reshape(-1, LANES)) + tuple(
        np.asarray(a, np.uint32) for a in (op.a, op.b, op.c))


def geometry_parameters(model) -> np.ndarray:
    """The float vector of the rigid bodies and supports used by :func:`~.compiled_resultants.load_resultants`:
    [A0 (2), B0 (2), rod eye d in n¹ (2), piston length, piston (centroid, mass, J),
    cylinder (centroid, mass, J), bracket (centroid, mass, J, angle), oil density × bore area,
    oil column radius, 0, 0]."""
    geo = model.geometry
    return np.array([*geo.A0, *geo.B0, *geo.eye_local, geo.piston_length,
                     model.piston.centroid_m, model.piston.mass_kg, model.piston.inertia_kg_m2,
                     model.cylinder.centroid_m, model.cylinder.mass_kg,
                     model.cylinder.inertia_kg_m2, model.bracket.centroid_m,
                     model.bracket.mass_kg, model.bracket.inertia_kg_m2,
                     model.bracket_angle_rad, model.oil_density * model.oil_area_m2,
                     model.oil_radius_m, 0.0, 0.0], float)


def cloud_invariants(boom, side_area_m2=None) -> np.ndarray:
    """The boom's mass-cloud sums that :func:`~.compiled_resultants.load_resultants` needs, contracted once
    per model (as the right-hand side's operator contracts them): with q_g = (s_g + Φ_x,g η
    − ½ηᵀG_gη, Φ_y,g η) every resultant of the cloud is a polynomial in η, η̇, η̈ whose
    coefficients are these sums (docs/speed.md, "The F_A resultants"). One float64 vector:

      [Σm, Σm s, Σm s², Σλ, Σλ s] (λ: the side area of each point, 0 in still air),
      Σm Φ_x, Σm Φ_y, Σm s Φ_x, Σm s Φ_y (n each),
      Σm G, Σm s G, Σm Φ_xΦ_xᵀ, Σm Φ_yΦ_yᵀ, Σm Φ_xΦ_yᵀ (n² each, row-major),
      T_x[i,j,k] = Σm Φ_x,i G_jk, T_y (n³ each),
      Q[a, b] = Σm G_ij G_kl over the pairs a = (i ≤ j), b = (k ≤ l) (G is symmetric: (n(n+1)/2)²).

    G = 0 for ``boom.theory = linear`` (the sums of G vanish); n = 0 for a rigid boom."""
    m = np.asarray(boom.fe.cloud_m, float)
    s = np.asarray(boom.fe.cloud_s, float)
    n = boom.n_modes
    ng = len(m)
    px = np.asarray(boom.phi_cloud[:, 0, :], float).reshape(ng, n)
    py = np.asarray(boom.phi_cloud[:, 1, :], float).reshape(ng, n)
    G = (np.asarray(boom.fs_cloud, float) if boom.fs_cloud is not None and n
         else np.zeros((ng, n, n)))
    lam = np.zeros(ng) if side_area_m2 is None else np.asarray(side_area_m2, float)
    parts = [np.array([m.sum(), m @ s, m @ (s * s), lam.sum(), lam @ s]),
             m @ px, m @ py, (m * s) @ px, (m * s) @ py,
             np.einsum("g,gij->ij", m, G), np.einsum("g,gij->ij", m * s, G),
             np.einsum("g,gi,gj->ij", m, px, px), np.einsum("g,gi,gj->ij", m, py, py),
             np.einsum("g,gi,gj->ij", m, px, py),
             np.einsum("g,gi,gjk->ijk", m, px, G), np.einsum("g,gi,gjk->ijk", m, py, G),
             _packed(np.einsum("g,gij,gkl->ijkl", m, G, G), n)]
    return np.concatenate([np.ravel(p) for p in parts]).astype(float)


def symmetric_pairs(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The index pairs (i ≤ j) of a symmetric n × n matrix, row by row."""
    i, j = np.triu_indices(n)
    return i, j


def _packed(Q, n: int) -> np.ndarray:
    """Q[i,j,k,l] (symmetric in i↔j and k↔l) on the pairs of :func:`symmetric_pairs`."""
    i, j = symmetric_pairs(n)
    return Q[i[:, None], j[:, None], i[None, :], j[None, :]]
