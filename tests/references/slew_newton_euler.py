"""An independent rigid 3-D model of the slewing crane (verification only, not product code).

Written separately from :mod:`flexcrane_cli.dynamics.slew_motion`, with other coordinates and
another route to the edge moments:

* the load is a point in **fixed Cartesian coordinates** p(t); the rope is a constraint
  |p − C(t)| = ℓ with its tension as the Lagrange multiplier,
  T/m = (|ṗ − Ċ|² − (p − C)·(C̈ + g Ẑ)) / ℓ, and the constraint drift is projected out at every
  output step (position onto the sphere, velocity onto its tangent);
* the tip C(t) is the rigid tip turning about the slew axis (closed form in the fixed frame);
* the turning superstructure with the boom, bracket, piston, cylinder, oil and counterweight is
  **one rigid body**: its mass, centre and inertia tensor are summed once; Newton–Euler gives
  its inertia force −m a_c and couple −(I α + ω × I ω) (ω = ψ̇ Ẑ, α = ψ̈ Ẑ);
* the moment about each edge is that of the body's weight and inertia, of the **rope force on
  the tip** T (p − C)/ℓ and of the carrier's weight (the load itself is outside the system).

The slew angle ψ(t) is eq. (20) in angle (cycloidal ramps), written here again.
Only the parts' masses, centres and inertias are taken from the product's crane model (data).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp


def cycloidal_angle(t, psi0, psi1, T, ramp):
    """ψ, ψ̇, ψ̈ of a cycloidal ramp-cruise-ramp motion from psi0 to psi1 in T (then at rest)."""
    w0 = (psi1 - psi0) / (T - ramp)
    t = min(max(t, 0.0), T)
    k = 2 * math.pi / ramp
    if t <= ramp:
        return (psi0 + w0 * (t * t / 2 + (math.cos(k * t) - 1) / k**2) / ramp,
                w0 * (t - math.sin(k * t) / k) / ramp, w0 * (1 - math.cos(k * t)) / ramp)
    if t < T - ramp:
        return psi0 + w0 * (t - ramp / 2), w0, 0.0
    tau = t - (T - ramp)
    return (psi0 + w0 * (T - ramp - ramp / 2 + tau - (tau * tau / 2 + (math.cos(k * tau) - 1) / k**2) / ramp),
            w0 * (1 - (tau - math.sin(k * tau) / k) / ramp), -w0 * (1 - math.cos(k * tau)) / ramp)


def upper_body(cfg, model, theta):
    """Mass (kg), centre and inertia tensor about the centre of the turning rigid body, in the
    turning frame at ψ = 0 (x forward, y left, z up; origin on the slew axis at z = 0)."""
    p, f = cfg.points, cfg.footprint
    xS = p.slew_axis_x_m
    A0 = np.array([p.boom_foot_A0_m[0] - xS, 0.0, p.boom_foot_A0_m[1]])
    B0 = np.array([p.cylinder_base_B0_m[0] - xS, 0.0, p.cylinder_base_B0_m[1]])
    along = np.array([math.cos(theta), 0.0, math.sin(theta)])
    normal = np.array([-math.sin(theta), 0.0, math.cos(theta)])  # up-side normal of the boom
    sign = -1.0 if cfg.bracket.eye_side == "below" else 1.0
    D = A0 + (cfg.boom.bracket_station_m + cfg.bracket.eye_along_m) * along + sign * cfg.bracket.eye_offset_m * normal
    cyl_axis = (D - B0) / np.linalg.norm(D - B0)
    head = np.linalg.norm(D - B0) - cfg.piston.length_m
    parts = []  # (mass, centre, J across, axis)
    b = model.boom.fe
    for m, s in zip(b.cloud_m, b.cloud_s):
        parts.append((m, A0 + s * along, 0.0, along))
    br_axis = (D - A0) / np.linalg.norm(D - A0)
    parts.append((model.bracket.mass_kg, A0 + model.bracket.centroid_m * br_axis,
                  model.bracket.inertia_kg_m2, br_axis))
    parts.append((model.piston.mass_kg, B0 + (head + model.piston.centroid_m) * cyl_axis,
                  model.piston.inertia_kg_m2, cyl_axis))
    parts.append((model.cylinder.mass_kg, B0 + model.cylinder.centroid_m * cyl_axis,
                  model.cylinder.inertia_kg_m2, cyl_axis))
    m_oil = model.oil_density * model.oil_area_m2 * head
    parts.append((m_oil, B0 + head / 2 * cyl_axis, m_oil * (3 * model.oil_radius_m**2 + head**2) / 12,
                  cyl_axis))
    g = cfg.gravity_m_s2
    parts.append((f.superstructure_weight_N / g,
                  np.array([f.superstructure_cg_x_m - xS, 0.0, f.superstructure_cg_z_m]), 0.0, along))
    if cfg.chassis.counterweight_N > 0:
        parts.append((cfg.chassis.counterweight_N / g,
                      np.array([cfg.chassis.counterweight_x_m - xS, 0.0, f.superstructure_cg_z_m]),
                      0.0, along))
    mass = sum(pt[0] for pt in parts)
    centre = sum(pt[0] * pt[1] for pt in parts) / mass
    inertia = np.zeros((3, 3))
    for m, r, J, a in parts:
        d = r - centre
        inertia += m * ((d @ d) * np.eye(3) - np.outer(d, d)) + J * (np.eye(3) - np.outer(a, a))
    tip = A0 + cfg.boom.length_m * along
    return mass, centre, inertia, tip


def rot_z(psi):
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def simulate_reference(cfg, model, radius_m, psi0, psi1, T, ramp, dwell, load_kN, t_out,
                       rtol=1e-10, atol=1e-12):
    """Fixed-frame history of the load and the margin about every edge (front, left, rear,
    right): dict of arrays at ``t_out``."""
    from flexcrane_cli.geometry.footprint import footprint_from_config, support_edges

    p = cfg.points
    g = cfg.gravity_m_s2
    xS, yS = p.slew_axis_x_m, cfg.footprint.slew_axis_y_m
    S = np.array([xS, yS, 0.0])
    L, x_A0 = cfg.boom.length_m, p.boom_foot_A0_m[0]
    theta = math.acos((radius_m + xS - x_A0) / L)
    mass, centre, inertia, tip = upper_body(cfg, model, theta)
    y_C0 = p.boom_foot_A0_m[1] + L * math.sin(math.radians(cfg.motion.working_range_deg[0]))
    y_load = y_C0 - cfg.rope.initial_length_m
    ell = tip[2] - y_load
    mL = load_kN * 1e3 / g

    def psi_of(t):
        return cycloidal_angle(t, psi0, psi1, T, ramp)

    def tip_motion(t):
        psi, w, a = psi_of(t)
        Rz = rot_z(psi)
        r = Rz @ tip
        Om = np.array([0.0, 0.0, w])
        Al = np.array([0.0, 0.0, a])
        v = np.cross(Om, r)
        acc = np.cross(Al, r) + np.cross(Om, v)
        return S + r, v, acc

    def tension_per_mass(t, y):
        C, Cd, Cdd = tip_motion(t)
        d, dd = y[:3] - C, y[3:] - Cd
        return (dd @ dd - d @ (Cdd + np.array([0, 0, g]))) / ell, d

    def rhs(t, y):
        Tm, d = tension_per_mass(t, y)
        return np.concatenate([y[3:], -Tm * d / ell - np.array([0.0, 0.0, g])])

    C0 = tip_motion(0.0)[0]
    y = np.concatenate([C0 - np.array([0, 0, ell]), np.zeros(3)])
    breaks = sorted({0.0, ramp, T - ramp, T, float(t_out[-1])})
    Y = np.empty((len(t_out), 6))
    Y[0] = y
    for a, b in zip(breaks[:-1], breaks[1:]):
        sel = (t_out > a) & (t_out <= b)
        if b <= a:
            continue
        ts = np.union1d(t_out[sel], [b])
        sol = solve_ivp(rhs, (a, b), y, method="DOP853", t_eval=ts, rtol=rtol, atol=atol)
        assert sol.success, sol.message
        for k, tk in enumerate(sol.t):  # project the drift out (sphere, tangent)
            C, Cd, _ = tip_motion(tk)
            d = sol.y[:3, k] - C
            d *= ell / np.linalg.norm(d)
            v = sol.y[3:, k] - Cd
            v -= (v @ d) / (d @ d) * d
            sol.y[:3, k], sol.y[3:, k] = C + d, Cd + v
        Y[sel] = sol.y.T[np.isin(ts, t_out[sel])]
        y = sol.y[:, -1]
    fp = footprint_from_config(cfg)
    edges = support_edges(fp.jacks_xy_m)
    zg = fp.ground_z_m
    margins = np.empty((len(t_out), 4))
    radial = np.empty(len(t_out))
    tangential = np.empty(len(t_out))
    tension = np.empty(len(t_out))
    for k, t in enumerate(t_out):
        psi, w, a = psi_of(t)
        Rz = rot_z(psi)
        c = S + Rz @ centre
        Om, Al = np.array([0, 0, w]), np.array([0, 0, a])
        rc = Rz @ centre
        acc = np.cross(Al, rc) + np.cross(Om, np.cross(Om, rc))
        I = Rz @ inertia @ Rz.T
        F_body = -mass * (acc + np.array([0, 0, g]))
        couple = -(I @ Al + np.cross(Om, I @ Om))
        Tm, d = tension_per_mass(t, Y[k])
        C = tip_motion(t)[0]
        F_rope = mL * Tm * d / ell  # on the tip, towards the load
        tension[k] = mL * Tm
        for i in range(4):
            P = np.array([*edges.point_m[i], zg])
            n = np.array([*edges.normal[i], 0.0])
            axis = np.cross(n, [0.0, 0.0, 1.0])
            mom = np.cross(c - P, F_body) + couple + np.cross(C - P, F_rope)
            car = np.array([*fp.carrier_cg_xy_m, zg])
            mom += np.cross(car - P, [0.0, 0.0, -fp.carrier_weight_N])
            margins[k, i] = mom @ axis
        u = np.array([math.cos(psi), math.sin(psi), 0.0])
        v = np.array([-math.sin(psi), math.cos(psi), 0.0])
        radial[k] = math.atan2(d @ u, -d[2])
        tangential[k] = math.atan2(d @ v, -d[2])
    return dict(t=t_out, margins_Nm=margins, swing_radial_rad=radial,
                swing_tangential_rad=tangential, tension_N=tension, load_r=Y[:, :3],
                rope_length_m=ell, theta_rad=theta)
