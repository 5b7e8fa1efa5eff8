"""Natural frequencies: the boom alone (full FE and reduced) and the loaded crane at rest.

The loaded crane at a fixed boom angle θ, linearised about static equilibrium (rope vertical):
M_lin q̈ + K_lin q = 0 with q = (η, φ),
M_lin = [[M + m_L Φ_CᵀΦ_C, m_L ℓ Φ_Cᵀ Rᵀ e_t], [·, m_L ℓ²]],  K_lin = diag(K_modal, m_L g ℓ)
(the same terms as the equations of :mod:`dynamics` with θ̇ = θ̈ = 0).
"""
from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.linalg import eigh

from .beam import family_modes
from .model import CraneModel


def boom_frequency_table(model: CraneModel, count: int = 6) -> pd.DataFrame:
    """Per family: the first ``count`` full-FE frequencies and which are in the reduced set."""
    rows = []
    red = model.boom.modes
    for fam in ("axial", "bending_foot_span", "bending_tip_span"):
        full = family_modes(model.boom.fe, fam, count)
        in_set = [f for f, fa in zip(red.frequency_Hz, red.family) if fa == fam]
        for k, f in enumerate(full.frequency_Hz):
            rows.append(dict(family=fam, mode=k + 1, fe_frequency_Hz=f,
                             reduced_frequency_Hz=in_set[k] if k < len(in_set) else np.nan))
    return pd.DataFrame(rows)


def loaded_frequencies_Hz(model: CraneModel, theta_rad: float, load_mass_kg: float) -> np.ndarray:
    """Frequencies of the crane with its hook load at rest at θ (load swing + boom modes)."""
    b = model.boom
    n = b.n_modes
    geo = model.geometry
    ell = geo.A0[1] + geo.tip_station * np.sin(theta_rad) - model.rope_anchor_height_m
    et1 = np.array([np.cos(-theta_rad), np.sin(-theta_rad)])
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = b.mass_modal + load_mass_kg * b.phi_tip.T @ b.phi_tip
    M[:n, n] = M[n, :n] = load_mass_kg * ell * (et1 @ b.phi_tip)
    M[n, n] = load_mass_kg * ell**2
    K = np.zeros_like(M)
    K[:n, :n] = b.stiffness_modal
    K[n, n] = load_mass_kg * model.gravity * ell
    lam = eigh(K, M, eigvals_only=True)
    return np.sqrt(np.maximum(lam, 0)) / (2 * np.pi)


def loaded_frequency_table(model: CraneModel, load_kN: float, angles_deg) -> pd.DataFrame:
    m = load_kN * 1000.0 / model.gravity
    rows = []
    for a in angles_deg:
        f = loaded_frequencies_Hz(model, np.radians(a), m)
        row = {"theta_deg": float(a), "radius_m": float(model.geometry.radius_m(np.radians(a)))}
        row.update({f"f{k + 1}_Hz": v for k, v in enumerate(f)})
        rows.append(row)
    return pd.DataFrame(rows)
