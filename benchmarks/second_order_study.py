"""The study behind the second-order boom (docs/second_order.md): the first loaded boom
frequency at rest and the static tip sag, term by term.

  linear       the paper's model: 4 fixed-interface modes, no second-order terms
  + correction the tip-force static correction mode (mode truncation)
  + P-δ        the geometric stiffness of the axial force at rest, K − g sin θ (G_w + m_L G_C)
  + sag        the mass matrix at the P-δ-amplified sag (the tip's direction of motion turned)
               = the second-order model (crane-chart modes)

Run: python benchmarks/second_order_study.py   (prints tables; not a test)
"""
from __future__ import annotations

import math

import numpy as np
from scipy.linalg import eigh

from flexcrane_cli.config.reading import load_config
from flexcrane_cli.dynamics.equations import static_equilibrium
from flexcrane_cli.dynamics.modal import buckling_load_factor, loaded_frequencies_Hz
from flexcrane_cli.model.crane import build_model


def _cfg(theory, correction=True):
    cfg = load_config(None)
    modes = cfg.boom.modes.model_copy(update={"tip_force_correction": correction})
    return cfg.model_copy(update={"boom": cfg.boom.model_copy(update={"theory": theory, "modes": modes})})


def first_boom_Hz(model, theta, m_load, p_delta: bool, sag: bool) -> float:
    """The loaded crane at rest (modal.py's matrices), with the two second-order parts on/off."""
    b = model.boom
    n = b.n_modes
    g = model.gravity
    geo = model.geometry
    ell = geo.A0[1] + geo.tip_station * math.sin(theta) - model.rope_anchor_height_m
    eta = static_equilibrium(model, theta, m_load)[0] if sag else np.zeros(n)
    Bx = b.phi_cloud[:, 0, :] - b.fs_cloud @ eta
    By = b.phi_cloud[:, 1, :]
    m = b.fe.cloud_m
    BC = b.phi_tip.copy()
    BC[0] -= b.fs_tip @ eta
    et1 = np.array([math.cos(theta), -math.sin(theta)])
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = (m[:, None] * Bx).T @ Bx + (m[:, None] * By).T @ By + m_load * BC.T @ BC
    M[:n, n] = M[n, :n] = m_load * ell * (et1 @ BC)
    M[n, n] = m_load * ell**2
    K = np.zeros_like(M)
    K[:n, :n] = b.stiffness_modal
    if p_delta:
        K[:n, :n] -= g * math.sin(theta) * (b.fs_weight + m_load * b.fs_tip)
    K[n, n] = m_load * g * ell
    return float(np.sqrt(eigh(K, M, eigvals_only=True)[1]) / (2 * np.pi))


def main() -> None:
    lin = build_model(_cfg("linear"))
    so4 = build_model(_cfg("second_order", correction=False))
    so = build_model(_cfg("second_order"))
    angles = (0.0, 30.0, 45.0, 60.0, 75.0)
    print("first loaded boom frequency [Hz] and the change of each step")
    for W in (32.4, 100.0, 190.0):
        mL = W * 1e3 / lin.gravity
        print(f"\n{W:g} kN  " + "".join(f"{a:>10.0f}°" for a in angles))
        rows = {"linear (paper)": [], "+ correction": [], "+ P-δ": [], "+ sag": []}
        for a in angles:
            th = math.radians(a)
            rows["linear (paper)"].append(loaded_frequencies_Hz(lin, th, mL)[1])
            rows["+ correction"].append(first_boom_Hz(so, th, mL, False, False))
            rows["+ P-δ"].append(first_boom_Hz(so, th, mL, True, False))
            rows["+ sag"].append(first_boom_Hz(so, th, mL, True, True))
        prev = None
        for k, v in rows.items():
            v = np.array(v)
            txt = "".join(f"{x:11.4f}" for x in v)
            if prev is not None:
                txt += "   Δ " + " ".join(f"{d:+.1%}" for d in v / prev - 1)
            print(f"  {k:15s}{txt}")
            prev = v
        full = np.array([loaded_frequencies_Hz(so, math.radians(a), mL)[1] for a in angles])
        print("  modes (second order) = + sag:", np.allclose(full, prev, rtol=1e-12),
              "  linear above second order: " + " ".join(
                  f"{d:+.1%}" for d in np.array(rows["linear (paper)"]) / full - 1))
    print("\nstatic tip sag [m] at 190 kN (linear 4 modes / second order 4 modes / + correction)"
          " and λ_cr")
    for a in angles[1:]:
        th = math.radians(a)
        mL = 190e3 / lin.gravity
        d = [mm.boom.phi_tip[1] @ static_equilibrium(mm, th, mL)[0] for mm in (lin, so4, so)]
        print(f"  {a:4.0f}°  " + "  ".join(f"{x:8.4f}" for x in d)
              + f"   λ_cr {buckling_load_factor(so, th, mL):6.2f}")


if __name__ == "__main__":
    main()
