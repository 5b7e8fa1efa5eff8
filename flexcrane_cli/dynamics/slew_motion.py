"""The slewing motion with the load swinging: the crane's parts at a fixed luffing angle, turning
about the vertical slew axis (docs/slewing_motion.md §1–§4).

The superstructure (with the counterweight, the boom at the angle θ_R of the chart radius R,
the bracket, piston, cylinder and oil) turns by the prescribed slew angle ψ(t) about the
vertical slew axis S; the carrier and its jacks stay put. Everything is written in the
**turning frame** (basis u = (cos ψ, sin ψ, 0), v = (−sin ψ, cos ψ, 0), Ẑ; origin on the slew
axis at the height of the frame of ``points``): a point fixed in it at r = (ρ, w, z) has the
inertial acceleration (rotating-frame derivatives, J3 x = Ẑ × x, J3² x = −(x_u, x_v, 0))

    a = r̈ + 2ψ̇ J3 ṙ + ψ̈ J3 r + ψ̇² J3² r        (relative, Coriolis, tangential, centripetal).

Boom (linear, small deflections about the boom frame at θ_R): the mass point g of the mass
cloud sits at r_g = r0_g + N_g q, q = (η, ζ): η the in-plane fixed-interface modes of
:mod:`~flexcrane_cli.model.crane`, ζ the lateral (out-of-plane) modes of
:mod:`~flexcrane_cli.model.lateral`; N_g = [R(θ)Φ_g in the (u, Ẑ) plane | Ψ_g along v]. Kane's
equations with the partial velocities N_g give, with the time-invariant sums over the cloud
M = Σ m NᵀN, G = Σ m NᵀJ3N, h = Σ m NᵀJ3 r0, Q = Σ m NᵀJ3²N, c = Σ m NᵀJ3² r0, p = Σ m NᵀẐ,

    M q̈ + (2ψ̇ G + D) q̇ + (K + K_G + ψ̈ G + ψ̇² Q) q = −ψ̈ h − ψ̇² c − g p + N_Cᵀ T e

(K_G: the geometric stiffness of the static axial force at θ_R, boom.theory second_order only).
Load: a point mass on a rigid rope of constant length ℓ (the load-height rule at R, docs/model.md
§4) from the tip C, p = r_C + ℓ e with the rope direction e a unit vector (no angles: nothing is
singular at the hanging position):

    m_L (a_C + ℓ (ë + 2ψ̇ J3 ė + ψ̈ J3 e + ψ̇² J3² e)) = −T e − m_L g Ẑ,   e·ë + |ė|² = 0.

The tension T and ë follow from the constraint; eliminating them leaves the boom's mass matrix
plus the rank-one term m_L (N_Cᵀe)(N_Cᵀe)ᵀ (solved by Sherman–Morrison). The rigid boom is the
case without modes: the load alone, a spherical pendulum on the prescribed tip.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..geometry.footprint import Footprint
from ..model.beam import BoomSpec
from ..model.crane import CraneModel
from ..model.lateral import LateralBoom, lateral_boom
from .motion import OperatorMotion

Z_HAT = np.array([0.0, 0.0, 1.0])
#: The constraint |e| = 1 is stabilised (Baumgarte) at this multiple of the pendulum's rate
#: √(g/ℓ): it damps numerical drift only; the exact solution satisfies it anyway.
CONSTRAINT_RATE_PER_PENDULUM_RATE = 1.0


def j3(x):
    """Ẑ × x for 3-vectors on the last axis."""
    return np.stack([-x[..., 1], x[..., 0], np.zeros_like(x[..., 0])], -1)


def j3sq(x):
    """Ẑ × (Ẑ × x) = −(x_u, x_v, 0)."""
    return np.stack([-x[..., 0], -x[..., 1], np.zeros_like(x[..., 0])], -1)


@dataclass(frozen=True)
class SlewSettings:
    """One slew: from ``slew_from_rad`` to ``slew_to_rad`` in ``slew_time_s`` (ramps of
    ``ramp_s`` at both ends, ``profile`` as eq. 20 in angle), then ``dwell_s`` at rest; the boom
    at the chart radius ``radius_m``; hook load ``load_kN``.

    ``swing_damping_per_s`` (verification only, default 0): a viscous force −c m_L ℓ ė on the
    load's motion relative to the turning frame (it vanishes at rest and in a steady slew)."""

    radius_m: float
    slew_from_rad: float
    slew_to_rad: float
    slew_time_s: float
    load_kN: float
    ramp_s: float
    dwell_s: float = 0.0
    profile: str = "cycloidal"
    rtol: float = 1e-5
    atol: float = 1e-7
    output_step_s: float = 0.01
    max_swing_deg: float = 10.0
    max_tip_deflection_fraction: float = 0.02
    swing_damping_per_s: float = 0.0

    def label(self) -> str:
        return (f"load {self.load_kN:g} kN, R = {self.radius_m:g} m, slew "
                f"{math.degrees(self.slew_from_rad):g} to {math.degrees(self.slew_to_rad):g} deg "
                f"in {self.slew_time_s:g} s")


def slew_settings_from_config(cfg, radius_m: float, slew_time_s: float, load_kN: float | None = None,
                              **overrides) -> SlewSettings:
    """Settings of one slew with the config's defaults: ``slewing.from_to_deg`` and
    ``slewing.ramp_s`` (without a slewing section the slew angles must be given as overrides
    and the ramps follow the luffing ramp rule), ``operator_motions.dwell_s`` at rest after the
    slew, ``motion.profile``, the solver tolerances and the validity limits."""
    sl = getattr(cfg, "slewing", None)
    base = dict(radius_m=float(radius_m), slew_time_s=float(slew_time_s),
                load_kN=float(cfg.motion.hook_load_kN if load_kN is None else load_kN),
                ramp_s=float(sl.ramp_s) if sl is not None else float(cfg.ramp_s(slew_time_s)),
                dwell_s=float(cfg.operator_motions.dwell_s), profile=cfg.motion.profile,
                rtol=cfg.solver.rtol, atol=cfg.solver.atol,
                output_step_s=cfg.solver.output_step_s, max_swing_deg=cfg.validity.max_swing_deg,
                max_tip_deflection_fraction=cfg.validity.max_tip_deflection_fraction)
    if sl is not None:
        base.update(slew_from_rad=math.radians(sl.from_to_deg[0]),
                    slew_to_rad=math.radians(sl.from_to_deg[1]))
    base.update({k: v for k, v in overrides.items() if v is not None})
    if "slew_from_rad" not in base or "slew_to_rad" not in base:
        raise ValueError("the slew angles: the config has no slewing section; give slew_from_rad "
                         "and slew_to_rad")
    return SlewSettings(**base)


def slew_profile(settings: SlewSettings) -> OperatorMotion:
    """ψ(t), ψ̇, ψ̈: eq. (20) in angle (the stroke of :class:`~.motion.PistonMotion` read as
    the slew angle), then at rest for the dwell."""
    return OperatorMotion(settings.profile, settings.slew_from_rad, settings.slew_to_rad,
                          settings.slew_time_s, settings.ramp_s, settings.ramp_s,
                          settings.dwell_s)


@dataclass(frozen=True)
class RigidPoints:
    """The rigid parts that turn with the superstructure, fixed in the turning frame: mass,
    position, and for the rods (bracket, piston, cylinder, oil) their moment of inertia J about
    an axis across the rod through its centre, with the rod's axis (slender rods: no inertia
    about their own axis)."""

    m_kg: np.ndarray  # (k,)
    r_m: np.ndarray  # (k, 3)
    J_kg_m2: np.ndarray  # (k,)
    axis: np.ndarray  # (k, 3) unit vectors (zero for point masses)
    names: tuple


@dataclass(frozen=True)
class SlewCrane:
    """The crane of one chart radius as the slewing equations need it (built once per radius):
    the boom's time-invariant sums of the module docstring, the tip, the rigid turning parts,
    the footprint and its edges. ``n_in``, ``n_lat``: in-plane and lateral modes."""

    model: CraneModel
    footprint: Footprint
    theta_rad: float
    radius_m: float
    rope_length_m: float
    n_in: int
    n_lat: int
    lateral: LateralBoom | None
    cloud_m: np.ndarray  # (n_g,)
    cloud_r0: np.ndarray  # (n_g, 3)
    cloud_N: np.ndarray  # (n_g, 3, n_b)
    tip_r0: np.ndarray  # (3,)
    tip_N: np.ndarray  # (3, n_b)
    M: np.ndarray
    G: np.ndarray
    h: np.ndarray
    Q: np.ndarray
    c: np.ndarray
    p: np.ndarray
    K: np.ndarray
    D: np.ndarray
    KG_weight: np.ndarray  # geometric stiffness per unit g sin θ of the boom's weight, (n_b, n_b)
    KG_tip: np.ndarray  # ... and of a unit axial tip force (the hook load's weight × g sin θ)
    rigid: RigidPoints
    ground_z_m: float

    @property
    def n_b(self) -> int:
        return self.n_in + self.n_lat

    @property
    def gravity(self) -> float:
        return self.model.gravity

    def stiffness(self, load_mass_kg) -> np.ndarray:
        """K + K_G per hook load (B, n_b, n_b): K_G = −g sin θ (K_G,weight + m_L K_G,tip), the
        static axial force of the boom at θ_R (compression: it softens both planes)."""
        mL = np.atleast_1d(np.asarray(load_mass_kg, float))
        gs = self.gravity * math.sin(self.theta_rad)
        return self.K[None] - gs * (self.KG_weight[None] + mL[:, None, None] * self.KG_tip[None])

    def static_state(self, load_mass_kg) -> np.ndarray:
        """q of the boom at rest under gravity and the hanging load (rope vertical), (B, n_b):
        (K + K_G) q = −g (p + m_L N_Cᵀ Ẑ) (docs/model.md §4, both planes; ζ = 0)."""
        mL = np.atleast_1d(np.asarray(load_mass_kg, float))
        if self.n_b == 0:
            return np.zeros((len(mL), 0))
        f = -self.gravity * (self.p[None] + mL[:, None] * (self.tip_N.T @ Z_HAT)[None])
        return np.linalg.solve(self.stiffness(mL), f[..., None])[..., 0]


def _rod_axis(angle):
    return np.array([math.cos(angle), 0.0, math.sin(angle)])


def build_slew_crane(model: CraneModel, footprint: Footprint, radius_m: float, cfg=None,
                     lateral_modes: int = 0) -> SlewCrane:
    """The :class:`SlewCrane` at the chart radius R (θ_R from the undeformed tip, docs/model.md
    §1). ``cfg`` supplies the boom description for the lateral modes (``lateral_modes`` of them;
    none for a rigid ``model``) and the damping ratio; the in-plane modes are ``model``'s."""
    from .forces import moving_masses
    from .modal import axial_force_parts

    if footprint.turning_z_m is None:
        raise ValueError("the footprint has no superstructure_cg_z_m (needed by the slewing motion)")
    geo, g = model.geometry, model.gravity
    theta = float(geo.theta_at_radius(radius_m))
    xS = geo.slew_axis_x
    b = model.boom
    n_in = b.n_modes
    lat = None
    if not model.rigid and lateral_modes > 0 and cfg is not None:
        lat = lateral_boom(BoomSpec.from_config(cfg), lateral_modes, cfg.boom.damping_ratio)
        if not np.allclose(lat.fe.cloud_m, b.fe.cloud_m, rtol=1e-12):
            raise ValueError("the lateral boom's mass cloud differs from the in-plane boom's")
    n_lat = lat.n_modes if lat is not None else 0
    n_b = n_in + n_lat
    c_th, s_th = math.cos(theta), math.sin(theta)
    m = b.fe.cloud_m
    s = b.fe.cloud_s
    ng = len(m)
    A0 = np.asarray(geo.A0)
    r0 = np.stack([A0[0] - xS + c_th * s, np.zeros(ng), A0[1] + s_th * s], -1)
    N = np.zeros((ng, 3, n_b))
    if n_in:
        px, py = b.phi_cloud[:, 0, :], b.phi_cloud[:, 1, :]
        N[:, 0, :n_in] = c_th * px - s_th * py
        N[:, 2, :n_in] = s_th * px + c_th * py
    if n_lat:
        N[:, 1, n_in:] = lat.phi_cloud
    L = geo.tip_station
    tip_r0 = np.array([A0[0] - xS + c_th * L, 0.0, A0[1] + s_th * L])
    tip_N = np.zeros((3, n_b))
    if n_in:
        tip_N[0, :n_in] = c_th * b.phi_tip[0] - s_th * b.phi_tip[1]
        tip_N[2, :n_in] = s_th * b.phi_tip[0] + c_th * b.phi_tip[1]
    if n_lat:
        tip_N[1, n_in:] = lat.phi_tip
    J3N, J3sqN = j3(np.swapaxes(N, 1, 2)), j3sq(np.swapaxes(N, 1, 2))  # (ng, n_b, 3)
    Nt = np.swapaxes(N, 1, 2)  # (ng, n_b, 3)
    M = np.einsum("g,gia,gja->ij", m, Nt, Nt)
    G = np.einsum("g,gia,gja->ij", m, Nt, J3N)
    Q = np.einsum("g,gia,gja->ij", m, Nt, J3sqN)
    h = np.einsum("g,gia,ga->i", m, Nt, j3(r0))
    c = np.einsum("g,gia,ga->i", m, Nt, j3sq(r0))
    p = np.einsum("g,gia,a->i", m, Nt, Z_HAT)
    K = np.zeros((n_b, n_b))
    D = np.zeros((n_b, n_b))
    KGw = np.zeros((n_b, n_b))
    KGt = np.zeros((n_b, n_b))
    if n_in:
        K[:n_in, :n_in] = b.stiffness_modal
        D[:n_in, :n_in] = b.damping_modal
    if n_lat:
        K[n_in:, n_in:] = lat.stiffness_modal
        D[n_in:, n_in:] = lat.damping_modal
    if b.second_order and n_b:
        Gm, _, G1 = axial_force_parts(b.fe)  # K_G of N = m(s) and of N = 1 (tension positive)
        for sl, shapes in ((slice(0, n_in), b.modes.shapes), (slice(n_in, n_b),
                                                                 lat.shapes if n_lat else None)):
            if shapes is not None and shapes.shape[1]:
                KGw[sl, sl] = shapes.T @ Gm @ shapes
                KGt[sl, sl] = shapes.T @ G1 @ shapes
    # the rigid parts (positions at θ, no rates), with the superstructure and counterweight
    z = np.zeros(1)
    e0 = np.zeros((1, 0))
    rig = model if model.rigid else model.as_rigid()
    upper, cyl, _, lk = moving_masses(rig, np.array([theta]), z, z, e0, e0, e0, np.zeros((1, 2)),
                                      np.zeros((1, 2)), np.zeros((1, 2)), 0.0)
    ncl = len(rig.boom.fe.cloud_m)
    pl_r = np.concatenate([upper.r[0, ncl:], cyl.r[0]])  # bracket, piston, cylinder, oil (planar)
    pl_m = np.concatenate([upper.m[0, ncl:], cyl.m[0]])
    pl_J = np.concatenate([upper.J[0, ncl:], cyl.J[0]])
    e_cyl = lk["e"][0]
    axes = [_rod_axis(theta + model.bracket_angle_rad)] + [np.array([e_cyl[0], 0.0, e_cyl[1]])] * 3
    fp = footprint
    W = fp.turning_weights_N
    rr = [np.array([x - xS, 0.0, y]) for x, y in pl_r]
    rr += [np.array([x - fp.slew_axis_x_plane_m, 0.0, zz]) for x, zz in zip(fp.turning_x_m, fp.turning_z_m)]
    names = ("bracket", "piston", "cylinder", "oil") + (("superstructure", "counterweight")[:len(W)])
    rigid = RigidPoints(np.concatenate([pl_m, W / g]), np.array(rr),
                        np.concatenate([pl_J, np.zeros(len(W))]),
                        np.array(axes + [np.zeros(3)] * len(W)), names)
    ell = A0[1] + L * s_th - model.rope_anchor_height_m
    return SlewCrane(model, fp, theta, float(radius_m), float(ell), n_in, n_lat, lat, m, r0, N,
                     tip_r0, tip_N, M, G, h, Q, c, p, K, D, KGw, KGt, rigid, fp.ground_z_m)
