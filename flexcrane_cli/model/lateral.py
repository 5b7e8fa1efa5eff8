"""Out-of-plane (lateral) bending of the boom for the slewing motion (docs/slewing_motion.md §3).

The same tapered boom as :mod:`.beam` (the same mesh, quadrature mass cloud and consistent
mass), bending about the section's axis along its height h: the lateral second moment
I_lat(s) of :func:`~flexcrane_cli.model.sections.lateral_section_properties` (h and b
exchanged). Supports: a cantilever clamped at the boom foot A0 (the foot pin's two lugs hold
the boom laterally and against turning); the luffing cylinder's lateral stiffness is neglected
(a softer boom: more sway). Torsion is not modelled (the rope hangs on the boom's axis).

The modes are mass-normalised against the FE mass matrix; their lateral displacement at the
mass-cloud points and at the tip C is what the slewing equations use.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .beam import BoomFE, BoomSpec, assemble, rayleigh_coefficients


def lateral_spec(spec: BoomSpec) -> BoomSpec:
    """The boom turned by 90° about its axis: heights and widths exchanged, so that the FE
    bending stiffness is E·I_lat(s) (the area, hence the mass, is unchanged)."""
    return replace(spec, station_height_m=spec.station_width_m,
                   station_width_m=spec.station_height_m)


def cantilever_dofs(fe: BoomFE) -> np.ndarray:
    """Bending DOFs (v, ψ) of every node but A0: the boom clamped at its foot."""
    return np.array([3 * j + k for j in range(1, len(fe.s_nodes)) for k in (1, 2)], int)


@dataclass(frozen=True)
class LateralBoom:
    """Lateral modes ζ of the boom: shapes on the FE DOFs, frequencies, the lateral displacement
    at the mass-cloud points and at the tip, and the modal matrices (mass-normalised, Rayleigh
    damping with the boom's damping ratio at the two lowest lateral frequencies)."""

    fe: BoomFE
    shapes: np.ndarray  # (n_dof, n)
    omega_rad_s: np.ndarray  # (n,)
    phi_cloud: np.ndarray  # (n_g, n)
    phi_tip: np.ndarray  # (n,)
    mass_modal: np.ndarray
    stiffness_modal: np.ndarray
    damping_modal: np.ndarray

    @property
    def n_modes(self) -> int:
        return len(self.omega_rad_s)

    @property
    def frequency_Hz(self) -> np.ndarray:
        return self.omega_rad_s / (2 * np.pi)


def lateral_boom(spec: BoomSpec, count: int, damping_ratio: float) -> LateralBoom:
    """The first ``count`` lateral cantilever modes of the boom described by ``spec``."""
    from scipy.linalg import eigh

    fe = assemble(lateral_spec(spec))
    dofs = cantilever_dofs(fe)
    n = min(int(count), len(dofs))
    shapes = np.zeros((fe.n_dof, n))
    omega = np.zeros(n)
    if n:
        lam, vec = eigh(fe.stiffness[np.ix_(dofs, dofs)], fe.mass[np.ix_(dofs, dofs)],
                        subset_by_index=(0, n - 1))
        shapes[dofs] = vec
        for k in range(n):  # sign: the tip moves to +v
            if shapes[fe.n_dof - 2, k] < 0:
                shapes[:, k] *= -1
        omega = np.sqrt(np.maximum(lam, 0.0))
    phi = np.einsum("gd,dk->gk", fe.cloud_S[:, 1, :], shapes)
    mass = np.einsum("g,gi,gj->ij", fe.cloud_m, phi, phi)
    stiff = shapes.T @ fe.stiffness @ shapes
    alpha, beta = rayleigh_coefficients(omega, damping_ratio)
    return LateralBoom(fe, shapes, omega, phi, shapes[fe.n_dof - 2].copy(), mass, stiff,
                       alpha * mass + beta * stiff)
