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
from scipy.linalg import eigh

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


def _shape_functions(xi: np.ndarray, L: float):
    """Element shape functions at local ξ ∈ [0, 1] over DOFs (u1, v1, ψ1, u2, v2, ψ2).

    Returns N_u, N_v (values), dN_u/ds and d²N_v/ds², each (len(xi), 6).
    """
    z = np.zeros_like(xi)
    nu = np.stack([1 - xi, z, z, xi, z, z], axis=1)
    nv = np.stack([z, 1 - 3 * xi**2 + 2 * xi**3, L * (xi - 2 * xi**2 + xi**3), z,
                   3 * xi**2 - 2 * xi**3, L * (-xi**2 + xi**3)], axis=1)
    dnu = np.stack([-np.ones_like(xi), z, z, np.ones_like(xi), z, z], axis=1) / L
    d2nv = np.stack([z, (-6 + 12 * xi) / L**2, (-4 + 6 * xi) / L, z, (6 - 12 * xi) / L**2,
                     (-2 + 6 * xi) / L], axis=1)
    return nu, nv, dnu, d2nv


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
    """Assemble M and K of the tapered boom (Gauss quadrature of A(s), I(s) per element)."""
    s_nodes = node_stations(spec)
    n_el = len(s_nodes) - 1
    n_dof = DOF_PER_NODE * len(s_nodes)
    xi_g, w_g = np.polynomial.legendre.leggauss(spec.gauss_points)
    xi_g, w_g = 0.5 * (xi_g + 1.0), 0.5 * w_g
    E, rho = spec.youngs_modulus_Pa, spec.density_kg_m3
    M = np.zeros((n_dof, n_dof))
    K = np.zeros((n_dof, n_dof))
    cloud_s, cloud_m, cloud_S = [], [], []
    for e in range(n_el):
        s0, L = s_nodes[e], s_nodes[e + 1] - s_nodes[e]
        s_g = s0 + xi_g * L
        A, I = spec.section_at(s_g)
        nu, nv, dnu, d2nv = _shape_functions(xi_g, L)
        wl = w_g * L
        me = (np.einsum("g,gi,gj->ij", rho * A * wl, nu, nu)
              + np.einsum("g,gi,gj->ij", rho * A * wl, nv, nv))
        ke = (np.einsum("g,gi,gj->ij", E * A * wl, dnu, dnu)
              + np.einsum("g,gi,gj->ij", E * I * wl, d2nv, d2nv))
        idx = np.arange(DOF_PER_NODE * e, DOF_PER_NODE * e + 6)
        M[np.ix_(idx, idx)] += me
        K[np.ix_(idx, idx)] += ke
        for g in range(len(xi_g)):
            S = np.zeros((2, n_dof))
            S[0, idx] = nu[g]
            S[1, idx] = nv[g]
            cloud_S.append(S)
        cloud_s.extend(s_g)
        cloud_m.extend(rho * A * wl)
    iface = int(np.argmin(np.abs(s_nodes - spec.interface_station_m)))
    return BoomFE(spec, s_nodes, M, K, np.array(cloud_s), np.array(cloud_m),
                  np.array(cloud_S), iface)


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
