"""The crane as data: geometry, the reduced flexible boom and the rigid bodies (docs/model.md §2, §3).

Built once per configuration; every time-invariant quantity (FE matrices, modes, the
floating-frame mass integrals of paper eq. 8, 9) is computed here, never in the time loop.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .beam import (BoomFE, BoomSpec, ModeSet, assemble, fixed_interface_modes,
                   foreshortening_matrices, rayleigh_coefficients,
                   with_tip_force_correction)
from ..geometry.linkage import CraneGeometry
from .load_cases import LoadCase, load_case_from_config
from .sections import tube_area


@dataclass(frozen=True)
class RigidRod:
    """A uniform rigid rod/tube along a body axis: mass, centroid distance along the axis from
    the axis origin, and moment of inertia about the centroid (in-plane rotation)."""

    mass_kg: float
    centroid_m: float
    inertia_kg_m2: float

    @classmethod
    def tube(cls, length, outer_d, inner_d, density, start=0.0) -> "RigidRod":
        m = density * tube_area(outer_d, inner_d) * length
        r2 = (outer_d**2 + inner_d**2) / 4.0
        return cls(m, start + length / 2, m * (3 * r2 + length**2) / 12.0)


@dataclass(frozen=True)
class ReducedBoom:
    """The boom's modal model and its time-invariant mass integrals over the mass cloud.

    With Φ_g the (2 × n) mode shapes at the quadrature point g (axial x, transverse y in n¹),
    q0_g = (s_g, 0):  M = Σ m ΦᵀΦ,  G = Σ m ΦᵀJΦ (J = 90° rotation),  b = Σ m s Φ_y,
    c = Σ m s Φ_x,  P_x = Σ m Φ_x,  P_y = Σ m Φ_y.

    Second order (docs/second_order.md): G_g = ∫₀^{s_g} Φ_w′ᵀΦ_w′ ds (foreshortening
    u_g = −½ ηᵀG_gη of each mass point), G_C at the tip, and the invariant K_G parts
    G_w = Σ m G_g (weight, ∝ g sin θ) and G_ws = Σ m s G_g (centrifugal, ∝ θ̇²). All zero
    for ``theory = linear``.
    """

    fe: BoomFE
    modes: ModeSet
    phi_cloud: np.ndarray  # (n_g, 2, n)
    phi_tip: np.ndarray  # (2, n)
    phi_nodes_y: np.ndarray  # (n_nodes, n): transverse displacement of each node
    mass_modal: np.ndarray
    stiffness_modal: np.ndarray
    damping_modal: np.ndarray
    gyro: np.ndarray
    b: np.ndarray
    c: np.ndarray
    p_x: np.ndarray
    p_y: np.ndarray
    rayleigh: tuple[float, float]
    second_order: bool = False
    fs_cloud: np.ndarray | None = None  # (n_g, n, n)
    fs_tip: np.ndarray | None = None  # (n, n)
    fs_weight: np.ndarray | None = None  # (n, n) Σ m G_g
    fs_weight_s: np.ndarray | None = None  # (n, n) Σ m s G_g

    @property
    def n_modes(self) -> int:
        return self.phi_tip.shape[1]

    @property
    def mass_kg(self) -> float:
        return self.fe.total_mass_kg

    @property
    def first_moment_kg_m(self) -> float:
        return float((self.fe.cloud_m * self.fe.cloud_s).sum())

    @property
    def inertia_A0_kg_m2(self) -> float:
        return float((self.fe.cloud_m * self.fe.cloud_s**2).sum())


def reduce_boom(fe: BoomFE, modes: ModeSet, damping_ratio: float,
                second_order: bool = False) -> ReducedBoom:
    phi = np.einsum("gcd,dk->gck", fe.cloud_S, modes.shapes)
    m, s = fe.cloud_m, fe.cloud_s
    px, py = phi[:, 0, :], phi[:, 1, :]
    mass_modal = np.einsum("g,gci,gcj->ij", m, phi, phi)
    stiffness_modal = modes.shapes.T @ fe.stiffness @ modes.shapes
    alpha, beta = rayleigh_coefficients(modes.omega_rad_s, damping_ratio)
    gyro = np.einsum("g,gi,gj->ij", m, py, px) - np.einsum("g,gi,gj->ij", m, px, py)
    n_dof = fe.n_dof
    n = modes.shapes.shape[1]
    if second_order and n:
        G_cloud, G_tip = foreshortening_matrices(fe, modes.shapes)
    else:
        G_cloud, G_tip = np.zeros((len(m), n, n)), np.zeros((n, n))
    return ReducedBoom(
        fe=fe, modes=modes, phi_cloud=phi,
        phi_tip=modes.shapes[[n_dof - 3, n_dof - 2], :],
        phi_nodes_y=modes.shapes[1::3, :],
        mass_modal=mass_modal, stiffness_modal=stiffness_modal,
        damping_modal=alpha * mass_modal + beta * stiffness_modal,
        gyro=gyro, b=(m * s) @ py, c=(m * s) @ px, p_x=m @ px, p_y=m @ py,
        rayleigh=(alpha, beta), second_order=bool(second_order and n), fs_cloud=G_cloud,
        fs_tip=G_tip, fs_weight=np.einsum("g,gij->ij", m, G_cloud),
        fs_weight_s=np.einsum("g,gij->ij", m * s, G_cloud))


@dataclass(frozen=True)
class CraneModel:
    """Everything the solver needs, derived from one validated config."""

    name: str
    gravity: float
    geometry: CraneGeometry
    boom: ReducedBoom
    bracket: RigidRod  # body 2, along A0→D, turns with the boom
    bracket_angle_rad: float  # direction of A0→D in n¹
    piston: RigidRod  # body 3, along the cylinder axis, from the piston head
    cylinder: RigidRod  # body 4, along the cylinder axis from B0
    oil_density: float
    oil_area_m2: float
    oil_radius_m: float
    chassis_weight_N: float
    rope_initial_length_m: float
    theta_range_rad: tuple[float, float]
    rigid: bool
    load_case: LoadCase = LoadCase()  # wind and slope (docs/load_cases.md): still air, level

    @property
    def rope_anchor_height_m(self) -> float:
        """y_L: the load height, fixed as the tip height at the lowest angle minus ℓ0.

        On a tilted stand (docs/load_cases.md §2) the height is measured along gravity,
        h = y cos α − x sin α, in the crane frame: h_L = h_A0 + L sin(θ_lo − α) − ℓ0."""
        g = self.geometry
        a = self.load_case.tilt_rad
        if a == 0.0:
            return g.A0[1] + g.tip_station * math.sin(self.theta_range_rad[0]) - self.rope_initial_length_m
        return (self.foot_height_m + g.tip_station * math.sin(self.theta_range_rad[0] - a)
                - self.rope_initial_length_m)

    @property
    def foot_height_m(self) -> float:
        """h_A0: the height of the boom foot along gravity (y of A0 on a level stand)."""
        g, a = self.geometry, self.load_case.tilt_rad
        if a == 0.0:
            return g.A0[1]
        return g.A0[1] * math.cos(a) - g.A0[0] * math.sin(a)

    @property
    def gravity_term(self):
        """γ of d'Alembert's a + γ: the scalar g on a level stand (ŷ implied), else the vector
        (−g sin α, g cos α) in the crane frame (docs/load_cases.md)."""
        return self.load_case.gravity_term(self.gravity)

    @property
    def chassis_moment_Nm(self) -> float:
        """Moment about the tipping edge B of the chassis weight F_C that holds the crane down:
        F_C·C on a level stand (eq. 21), F_C [(x_B − x_CG) cos α − (y_CG − y_B) sin α] on a
        stand tilted toward the load."""
        g, a = self.geometry, self.load_case.tilt_rad
        if a == 0.0:
            return self.chassis_weight_N * g.arm_chassis_m
        h = self.load_case.chassis_cg_y_m - g.jack_front[1]
        return self.chassis_weight_N * (g.arm_chassis_m * math.cos(a) - h * math.sin(a))

    def as_rigid(self) -> "CraneModel":
        """The same crane with a rigid boom (no modal coordinates)."""
        no_modes = ModeSet(np.zeros((self.boom.fe.n_dof, 0)), np.zeros(0), [])
        return replace(self, boom=reduce_boom(self.boom.fe, no_modes, 0.0), rigid=True)


def build_model(cfg, rigid: bool | None = None) -> CraneModel:
    """Crane model from a validated :class:`~flexcrane_cli.config.CraneConfig`."""
    rigid = cfg.boom.rigid if rigid is None else rigid
    geom = CraneGeometry.from_config(cfg)
    ch = cfg.chassis
    if ch.counterweight_N > 0:  # the counterweight adds to F_C of eq. (21), at its own x
        geom = replace(geom, chassis_cg_x=(ch.weight_N * geom.chassis_cg_x + ch.counterweight_N
                                           * ch.counterweight_x_m) / (ch.weight_N + ch.counterweight_N))
    cg_y = cfg.points.chassis_cg_y_m or 0.0  # used only on a tilted stand (then required)
    if ch.counterweight_N > 0 and ch.counterweight_y_m is not None:
        cg_y = (ch.weight_N * cg_y + ch.counterweight_N * ch.counterweight_y_m) / (
            ch.weight_N + ch.counterweight_N)
    fe = assemble(BoomSpec.from_config(cfg))
    m = cfg.boom.modes
    counts = {} if rigid else {"axial": m.axial, "bending_foot_span": m.bending_foot_span,
                               "bending_tip_span": m.bending_tip_span}
    modes = fixed_interface_modes(fe, counts)
    second_order = cfg.boom.theory == "second_order"
    if second_order and not rigid and m.tip_force_correction and m.bending_tip_span > 0:
        modes = with_tip_force_correction(fe, modes)
    boom = reduce_boom(fe, modes, cfg.boom.damping_ratio,
                       second_order=second_order)
    dx, dy = geom.eye_local
    br = cfg.bracket
    bracket_len = math.hypot(dx, dy)
    bracket = RigidRod.tube(bracket_len, br.diameter_m, 0.0, br.density_kg_m3)
    pi = cfg.piston
    piston = RigidRod.tube(pi.length_m, pi.outer_diameter_m,
                           pi.outer_diameter_m - 2 * pi.wall_thickness_m, pi.density_kg_m3)
    cy = cfg.cylinder
    cylinder = RigidRod.tube(cy.length_m, cy.outer_diameter_m, cy.inner_diameter_m, cy.density_kg_m3)
    lo, hi = cfg.motion.working_range_deg
    return CraneModel(
        name=cfg.name, gravity=cfg.gravity_m_s2, geometry=geom, boom=boom,
        bracket=bracket, bracket_angle_rad=math.atan2(dy, dx), piston=piston, cylinder=cylinder,
        oil_density=cy.oil_density_kg_m3, oil_area_m2=math.pi / 4 * cy.inner_diameter_m**2,
        oil_radius_m=cy.inner_diameter_m / 2, chassis_weight_N=ch.weight_N + ch.counterweight_N,
        rope_initial_length_m=cfg.rope.initial_length_m,
        theta_range_rad=(math.radians(lo), math.radians(hi)), rigid=rigid,
        load_case=load_case_from_config(cfg, fe, cg_y))
