"""Tapered planar frame elements of the boom, assembly and fixed-interface modes (docs/model.md §3).

Each node carries (u, v, ψ): axial and transverse displacement in the boom frame n¹ and the
section rotation. Elements are Euler–Bernoulli (Hermite cubic bending, linear axial) with the
consistent mass ρA·(NᵀN) (no rotary inertia). A(s) and I(s) vary along the element and are
integrated by Gauss quadrature; the quadrature points with their masses are kept as a "mass
cloud", so that every mass integral of the floating-frame equations (paper eq. 8, 9) is
Σ_g m_g f(s_g), exactly the same integral as the FE mass matrix.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .sections import section_properties

DOF_PER_NODE = 3


@dataclass(frozen=True)
class BoomSpec:
    """Plain description of a tapered boom: everything the FE model needs, nothing crane-specific."""

    length_m: float
    interface_station_m: float  # A: clamped interface of the bending modes
    youngs_modulus_Pa: float
    density_kg_m3: float
    station_s_m: tuple[float, ...]
    station_height_m: tuple[float, ...]
    station_width_m: tuple[float, ...]
    wall_thickness_m: float
    chamfer_m: float
    shape: str
    elements_per_segment: tuple[int, ...]
    gauss_points: int = 4
    breakpoints_m: tuple[float, ...] = ()
    node_stations_m: tuple[float, ...] = ()  # explicit node list (overrides the segment counts)

    @classmethod
    def from_config(cls, cfg) -> "BoomSpec":
        b = cfg.boom
        return cls(
            length_m=b.length_m, interface_station_m=b.bracket_station_m,
            youngs_modulus_Pa=b.youngs_modulus_Pa, density_kg_m3=b.density_kg_m3,
            station_s_m=tuple(s.s_m for s in b.stations),
            station_height_m=tuple(s.height_m for s in b.stations),
            station_width_m=tuple(s.width_m for s in b.stations),
            wall_thickness_m=b.section.wall_thickness_m, chamfer_m=b.section.chamfer_m,
            shape=b.section.shape, elements_per_segment=tuple(b.elements_per_segment or ()),
            gauss_points=b.gauss_points, breakpoints_m=tuple(cfg.breakpoints_m()),
            node_stations_m=tuple(b.node_stations_m or ()))

    def section_at(self, s):
        """A(s), I(s): h and b linear between stations."""
        h = np.interp(s, self.station_s_m, self.station_height_m)
        w = np.interp(s, self.station_s_m, self.station_width_m)
        return section_properties(self.shape, h, w, self.wall_thickness_m, self.chamfer_m)


def node_stations(spec: BoomSpec) -> np.ndarray:
    """Node positions s_j: the explicit node list when given, else equal elements within each
    segment between breakpoints."""
    if spec.node_stations_m:
        return np.array(spec.node_stations_m, dtype=float)
    bp = spec.breakpoints_m
    s = [bp[0]]
    for a, b, n in zip(bp[:-1], bp[1:], spec.elements_per_segment):
        s.extend(np.linspace(a, b, n + 1)[1:])
    return np.array(s)


def _shape_functions(xi: np.ndarray, L: np.ndarray):
    """Element shape functions at local ξ ∈ [0, 1] over DOFs (u1, v1, ψ1, u2, v2, ψ2), for
    elements of lengths L (n_el,) at points ξ (n_el, n_g).

    Returns N_u, N_v (values), dN_u/ds and d²N_v/ds², each (n_el, n_g, 6).
    """
    L = np.asarray(L, float)[:, None]
    z = np.zeros_like(xi)
    one = np.ones_like(xi)
    nu = np.stack([1 - xi, z, z, xi, z, z], axis=-1)
    nv = np.stack([z, 1 - 3 * xi**2 + 2 * xi**3, L * (xi - 2 * xi**2 + xi**3), z,
                   3 * xi**2 - 2 * xi**3, L * (-xi**2 + xi**3)], axis=-1)
    dnu = np.stack([-one, z, z, one, z, z], axis=-1) / L[..., None]
    d2nv = np.stack([z, (-6 + 12 * xi) / L**2, (-4 + 6 * xi) / L, z, (6 - 12 * xi) / L**2,
                     (-2 + 6 * xi) / L], axis=-1)
    return nu, nv, dnu, d2nv


def _element_dofs(n_el: int) -> np.ndarray:
    """Global DOF indices of each element's (u1, v1, ψ1, u2, v2, ψ2): (n_el, 6)."""
    return DOF_PER_NODE * np.arange(n_el)[:, None] + np.arange(2 * DOF_PER_NODE)


def _scatter_add(target: np.ndarray, idx: np.ndarray, blocks: np.ndarray) -> None:
    """target[idx_e, idx_e] += blocks[e] for every e, in the order of e (unbuffered)."""
    np.add.at(target, (idx[:, :, None], idx[:, None, :]), blocks)


@dataclass
class BoomFE:
    """Assembled FE model: nodes, M, K and the quadrature mass cloud."""

    spec: BoomSpec
    s_nodes: np.ndarray
    mass: np.ndarray  # (n_dof, n_dof)
    stiffness: np.ndarray
    cloud_s: np.ndarray  # (n_g,) stations of the quadrature points
    cloud_m: np.ndarray  # (n_g,) masses
    cloud_S: np.ndarray  # (n_g, 2, n_dof): (u_x, u_y) at the point = S @ nodal dofs
    interface_node: int = field(default=0)

    @property
    def n_dof(self) -> int:
        return self.mass.shape[0]

    @property
    def total_mass_kg(self) -> float:
        return float(self.cloud_m.sum())

    @property
    def centre_of_mass_m(self) -> float:
        return float((self.cloud_m * self.cloud_s).sum() / self.cloud_m.sum())


def assemble(spec: BoomSpec) -> BoomFE:
    """Assemble M and K of the tapered boom (Gauss quadrature of A(s), I(s) per element):
    m_e = Σ_g ρA_g w_g L (N_uᵀN_u + N_vᵀN_v), k_e = Σ_g w_g L (EA_g N_u′ᵀN_u′ + EI_g N_v″ᵀN_v″),
    all elements at once."""
    s_nodes = node_stations(spec)
    n_el = len(s_nodes) - 1
    n_dof = DOF_PER_NODE * len(s_nodes)
    xi_g, w_g = np.polynomial.legendre.leggauss(spec.gauss_points)
    xi_g, w_g = 0.5 * (xi_g + 1.0), 0.5 * w_g
    E, rho = spec.youngs_modulus_Pa, spec.density_kg_m3
    s0, L = s_nodes[:-1], s_nodes[1:] - s_nodes[:-1]
    s_g = s0[:, None] + xi_g[None, :] * L[:, None]  # (n_el, n_g)
    A, I = (x.reshape(s_g.shape) for x in spec.section_at(s_g.ravel()))
    nu, nv, dnu, d2nv = _shape_functions(np.broadcast_to(xi_g, s_g.shape), L)
    wl = w_g[None, :] * L[:, None]
    me = (np.einsum("eg,egi,egj->eij", rho * A * wl, nu, nu)
          + np.einsum("eg,egi,egj->eij", rho * A * wl, nv, nv))
    ke = (np.einsum("eg,egi,egj->eij", E * A * wl, dnu, dnu)
          + np.einsum("eg,egi,egj->eij", E * I * wl, d2nv, d2nv))
    idx = _element_dofs(n_el)
    M = np.zeros((n_dof, n_dof))
    K = np.zeros((n_dof, n_dof))
    _scatter_add(M, idx, me)
    _scatter_add(K, idx, ke)
    n_g = len(xi_g)
    cloud_S = np.zeros((n_el, n_g, 2, n_dof))
    el = np.arange(n_el)[:, None, None]
    cloud_S[el, np.arange(n_g)[None, :, None], 0, idx[:, None, :]] = nu
    cloud_S[el, np.arange(n_g)[None, :, None], 1, idx[:, None, :]] = nv
    iface = int(np.argmin(np.abs(s_nodes - spec.interface_station_m)))
    return BoomFE(spec, s_nodes, M, K, s_g.ravel(), (rho * A * wl).ravel(),
                  cloud_S.reshape(n_el * n_g, 2, n_dof), iface)


@dataclass
class ModeSet:
    """Mass-normalised fixed-interface modes χ (n_dof × n_modes) and their families."""

    shapes: np.ndarray
    omega_rad_s: np.ndarray
    family: list[str]

    @property
    def frequency_Hz(self) -> np.ndarray:
        return self.omega_rad_s / (2 * np.pi)


def _family_dofs(fe: BoomFE) -> dict[str, np.ndarray]:
    """Free DOFs of each mode family (docs/model.md §3): axial — A0 fixed; bending — A0 hinged,
    A clamped, which splits the boom into the spans A0–A and A–C."""
    n = len(fe.s_nodes)
    a = fe.interface_node
    axial = np.array([3 * j for j in range(1, n)])
    foot = [3 * 0 + 2] + [3 * j + k for j in range(1, a) for k in (1, 2)]
    tip = [3 * j + k for j in range(a + 1, n) for k in (1, 2)]
    return {"axial": axial, "bending_foot_span": np.array(foot, int),
            "bending_tip_span": np.array(tip, int)}


def family_modes(fe: BoomFE, family: str, count: int | None = None) -> ModeSet:
    """Eigenmodes of one family on its own free DOFs (generalised symmetric eigenproblem)."""
    from scipy.linalg import eigh

    dofs = _family_dofs(fe)[family]
    if len(dofs) == 0:
        return ModeSet(np.zeros((fe.n_dof, 0)), np.zeros(0), [])
    Kf = fe.stiffness[np.ix_(dofs, dofs)]
    Mf = fe.mass[np.ix_(dofs, dofs)]
    n = len(dofs) if count is None else min(count, len(dofs))
    lam, vec = eigh(Kf, Mf, subset_by_index=(0, n - 1))
    shapes = np.zeros((fe.n_dof, n))
    shapes[dofs] = vec  # eigh normalises vecᵀ Mf vec = I
    for k in range(n):  # sign convention: largest displacement entry positive
        j = np.argmax(np.abs(shapes[:, k]))
        if shapes[j, k] < 0:
            shapes[:, k] *= -1
    return ModeSet(shapes, np.sqrt(np.maximum(lam, 0.0)), [family] * n)


def with_tip_force_correction(fe: BoomFE, modes: ModeSet) -> ModeSet:
    """Enrich the tip-span modes with the static correction mode of a transverse tip force
    (residual flexibility): the span A–C's static deflection under a unit tip force is added
    to the tip-span modes and the enlarged subspace re-diagonalised (Rayleigh–Ritz), so the
    set stays M- and K-orthonormal and the reduced static tip deflection under a tip force is
    exact. The tip-span modes come back unchanged (exact eigenvectors in the subspace); the
    new vector is last, family "tip_force_correction" (its ω is a Rayleigh quotient)."""
    from scipy.linalg import eigh

    dofs = _family_dofs(fe)["bending_tip_span"]
    sel = [k for k, f in enumerate(modes.family) if f == "bending_tip_span"]
    if len(dofs) == 0 or len(sel) >= len(dofs):
        return modes
    load = np.zeros(fe.n_dof)
    load[fe.n_dof - 2] = 1.0  # transverse tip force
    static = np.zeros(fe.n_dof)
    static[dofs] = np.linalg.solve(fe.stiffness[np.ix_(dofs, dofs)], load[dofs])
    basis = np.column_stack([modes.shapes[:, sel], static])
    Kr, Mr = basis.T @ fe.stiffness @ basis, basis.T @ fe.mass @ basis
    lam, vec = eigh(Kr, Mr)
    ritz = basis @ vec
    for k in range(ritz.shape[1]):
        j = np.argmax(np.abs(ritz[:, k]))
        if ritz[j, k] < 0:
            ritz[:, k] *= -1
    keep = [k for k in range(len(modes.family)) if k not in sel]
    return ModeSet(np.hstack([modes.shapes[:, keep], ritz]),
                   np.concatenate([modes.omega_rad_s[keep], np.sqrt(np.maximum(lam, 0.0))]),
                   [modes.family[k] for k in keep] + ["bending_tip_span"] * len(sel)
                   + ["tip_force_correction"])


def fixed_interface_modes(fe: BoomFE, counts: dict[str, int]) -> ModeSet:
    """The reduced mode set: the first ``counts[family]`` modes of each family, in the order
    axial, foot span, tip span (the paper's η₁..η₄ with the default counts)."""
    parts = [family_modes(fe, fam, counts.get(fam, 0))
             for fam in ("axial", "bending_foot_span", "bending_tip_span") if counts.get(fam, 0) > 0]
    if not parts:
        return ModeSet(np.zeros((fe.n_dof, 0)), np.zeros(0), [])
    return ModeSet(np.hstack([p.shapes for p in parts]),
                   np.concatenate([p.omega_rad_s for p in parts]),
                   sum((p.family for p in parts), []))


def rayleigh_coefficients(omega_rad_s: np.ndarray, zeta: float) -> tuple[float, float]:
    """α, β of D = αM + βK giving the damping ratio ζ at the two lowest frequencies."""
    w = np.sort(np.asarray(omega_rad_s))
    if len(w) == 0 or zeta == 0:
        return 0.0, 0.0
    if len(w) == 1:
        return 0.0, 2 * zeta / w[0]
    w1, w2 = w[0], w[1]
    return 2 * zeta * w1 * w2 / (w1 + w2), 2 * zeta / (w1 + w2)


def constrained_static_solution(fe: BoomFE, load: np.ndarray) -> np.ndarray:
    """Full FE static displacement under the fixed-interface supports (u, v at A0; v, ψ at A)."""
    free = np.sort(np.concatenate(list(_family_dofs(fe).values())))
    d = np.zeros(fe.n_dof)
    d[free] = np.linalg.solve(fe.stiffness[np.ix_(free, free)], load[free])
    return d


def consistent_load(fe: BoomFE, field_xy: np.ndarray) -> np.ndarray:
    """Nodal load vector of a per-unit-mass body force (2-vector, in the boom frame)."""
    return np.einsum("g,gcd,c->d", fe.cloud_m, fe.cloud_S, np.asarray(field_xy, float))


# --------------------------------------------------------------------- second order (docs/
# second_order.md): slopes of the bending interpolation and their integrals


def _slope_rows(xi: np.ndarray, L) -> np.ndarray:
    """dN_v/ds of the Hermite cubic at local ξ, over the element DOFs (…, 6); ``L`` a scalar
    or an array that broadcasts against ξ (one length per row of ξ)."""
    z = np.zeros_like(xi)
    return np.stack([z, (-6 * xi + 6 * xi**2) / L, 1 - 4 * xi + 3 * xi**2, z,
                     (6 * xi - 6 * xi**2) / L, -2 * xi + 3 * xi**2], axis=-1)


_SUB_XI, _SUB_W = np.polynomial.legendre.leggauss(3)  # exact for w'² (degree 4) and N·w'² (N linear)
_SUB_XI, _SUB_W = 0.5 * (_SUB_XI + 1.0), 0.5 * _SUB_W


@dataclass(frozen=True)
class _Pieces:
    """The sub-intervals [a, b] of local ξ of every element between its ends and the
    mass-cloud points inside it, element by element, left to right (so that step functions of
    s that jump at the cloud points are integrated exactly); per piece: its element's global
    DOFs ``idx`` (P, 6), start ``s0`` and length ``L`` (P,)."""

    idx: np.ndarray
    s0: np.ndarray
    L: np.ndarray
    a: np.ndarray
    b: np.ndarray

    def points(self):
        """The 3 Gauss points of every piece: local ξ (P, 3), stations s (P, 3) and the
        weights of ∫ ds (P, 3)."""
        xi = self.a[:, None] + (self.b - self.a)[:, None] * _SUB_XI
        return (xi, self.s0[:, None] + xi * self.L[:, None],
                ((self.b - self.a) * self.L)[:, None] * _SUB_W)

    def slopes(self, xi):
        """dN_v/ds at the points ξ of each piece (P, 3, 6)."""
        return _slope_rows(xi, self.L[:, None])


def _element_pieces(fe: BoomFE) -> _Pieces:
    """The sub-intervals of :class:`_Pieces` of the FE boom (all elements at once)."""
    s, cs = fe.s_nodes, fe.cloud_s
    n_el = len(s) - 1
    L_el = s[1:] - s[:-1]
    e_of = np.searchsorted(s, cs, side="right") - 1  # s[e] <= cs < s[e + 1]
    ok = (e_of >= 0) & (e_of < n_el)
    ok[ok] &= cs[ok] > s[e_of[ok]]  # strictly inside
    e_in = e_of[ok]
    x_in = (cs[ok] - s[e_in]) / L_el[e_in]
    ce = np.concatenate([np.arange(n_el), e_in, np.arange(n_el)])
    cx = np.concatenate([np.zeros(n_el), x_in, np.ones(n_el)])
    order = np.lexsort((np.concatenate([np.zeros(n_el), np.ones(len(e_in)), np.full(n_el, 2.0)]),
                        cx, ce))  # per element: 0, the inside cuts ascending, 1
    ce, cx = ce[order], cx[order]
    same = ce[:-1] == ce[1:]
    el = ce[:-1][same]
    return _Pieces(_element_dofs(n_el)[el], s[:-1][el], L_el[el], cx[:-1][same], cx[1:][same])


def geometric_stiffness(fe: BoomFE, axial_force_N) -> np.ndarray:
    """K_G = ∫ N(s) N_v′ᵀ N_v′ ds, the geometric (initial-stress) stiffness of the axial force
    N(s) (tension positive; a callable of an array of stations s). The second variation of the
    work of N on the foreshortening ½∫w′² ds; K + K_G is the tangent bending stiffness of the
    beam-column. 3-point Gauss on each piece of :func:`_element_pieces` (exact for N linear
    within a piece); all pieces at once, assembled element by element."""
    pieces = _element_pieces(fe)
    xi, s_pts, w_ds = pieces.points()
    N = np.asarray(axial_force_N(s_pts.ravel()), float).reshape(s_pts.shape)
    d = pieces.slopes(xi)
    KG = np.zeros((fe.n_dof, fe.n_dof))
    _scatter_add(KG, pieces.idx, np.einsum("pg,pgi,pgj->pij", w_ds * N, d, d))
    return KG


def foreshortening_matrices(fe: BoomFE, shapes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """G(s) = ∫₀ˢ Φ_w′ᵀ Φ_w′ ds′ of the modes ``shapes`` (n_dof × n) at every mass-cloud point
    and at the tip: the axial foreshortening of a point is u(s) = −½ ηᵀ G(s) η (second-order
    kinematics of the bent boom, measured from A0, which carries the whole axial force).
    Returns (G_cloud (n_g, n, n), G_tip (n, n))."""
    n = shapes.shape[1]
    pieces = _element_pieces(fe)
    if len(pieces.L) == 0:
        return np.zeros((len(fe.cloud_s), n, n)), np.zeros((n, n))
    xi, _, w_ds = pieces.points()
    ws = pieces.slopes(xi) @ shapes[pieces.idx]  # (P, 3, n) modal slopes
    acc = np.cumsum(np.einsum("pg,pgi,pgj->pij", w_ds, ws, ws), axis=0)  # ∫ up to each cut
    at_cut = {round(float(x), 12): k for k, x in enumerate(pieces.s0 + pieces.b * pieces.L)}
    G_cloud = acc[[at_cut[round(float(x), 12)] for x in fe.cloud_s]]
    return G_cloud, acc[-1]


def bending_dofs(fe: BoomFE) -> np.ndarray:
    """The free bending DOFs of the fixed-interface supports (A0 hinged, A clamped)."""
    d = _family_dofs(fe)
    return np.sort(np.concatenate([d["bending_foot_span"], d["bending_tip_span"]]))


def critical_load_factor(K: np.ndarray, KG: np.ndarray, free: np.ndarray) -> float:
    """λ_cr: the smallest λ > 0 with det(K − λ(−K_G)) = 0 on the DOFs ``free`` (K_G of the
    axial force state, compression negative as in :func:`geometric_stiffness`); inf when
    the state compresses nothing."""
    from scipy.linalg import eigh

    Kf, Gf = K[np.ix_(free, free)], -KG[np.ix_(free, free)]
    mu = eigh(Gf, Kf, eigvals_only=True, subset_by_index=(len(free) - 1, len(free) - 1))[0]
    return float(1.0 / mu) if mu > 0 else float("inf")
