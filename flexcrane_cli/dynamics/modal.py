"""Natural frequencies: the boom alone (full FE and reduced) and the loaded crane at rest.

The loaded crane at a fixed boom angle θ, linearised about static equilibrium (rope vertical):
M_lin q̈ + K_lin q = 0 with q = (η, φ),
M_lin = [[M + m_L Φ_CᵀΦ_C, m_L ℓ Φ_Cᵀ Rᵀ e_t], [·, m_L ℓ²]],  K_lin = diag(K_modal, m_L g ℓ)
(the same terms as the equations of :mod:`~flexcrane_cli.dynamics.equations` with θ̇ = θ̈ = 0).

Second order (docs/second_order.md): linearised about the P-δ-amplified static sag η*
(:func:`~flexcrane_cli.dynamics.static_equilibrium`): the mass matrix is taken at η*,
Σ m B_gᵀB_g + m_L B_CᵀB_C with B = Φ − e_x (Gη*)ᵀ (the tip's direction of motion turned by the
sag), and the stiffness is the Hessian of the potential, K − g sin θ (G_w + m_L G_C).
The buckling margin λ_cr is that of the full FE (all bending DOFs) under the axial force of
the loaded boom at rest.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..model.beam import bending_dofs, critical_load_factor, family_modes, geometric_stiffness
from .equations import static_equilibrium
from ..model.crane import CraneModel

if TYPE_CHECKING:  # pandas is imported where a table is made (start-up time)
    import pandas as pd


def boom_frequency_table(model: CraneModel, count: int = 6) -> pd.DataFrame:
    """Per family: the first ``count`` full-FE frequencies and which are in the reduced set."""
    import pandas as pd

    rows = []
    red = model.boom.modes
    for fam in ("axial", "bending_foot_span", "bending_tip_span"):
        full = family_modes(model.boom.fe, fam, count)
        in_set = [f for f, fa in zip(red.frequency_Hz, red.family) if fa == fam]
        for k, f in enumerate(full.frequency_Hz):
            rows.append(dict(family=fam, mode=k + 1, fe_frequency_Hz=f,
                             reduced_frequency_Hz=in_set[k] if k < len(in_set) else np.nan))
    for f, fa in zip(red.frequency_Hz, red.family):
        if fa == "tip_force_correction":  # a Ritz vector, not an FE mode
            rows.append(dict(family=fa, mode=1, fe_frequency_Hz=np.nan, reduced_frequency_Hz=f))
    return pd.DataFrame(rows)


def loaded_frequencies_Hz(model: CraneModel, theta_rad: float, load_mass_kg: float) -> np.ndarray:
    """Frequencies of the crane with its hook load at rest at θ (load swing + boom modes)."""
    b = model.boom
    n = b.n_modes
    geo = model.geometry
    ell = geo.A0[1] + geo.tip_station * np.sin(theta_rad) - model.rope_anchor_height_m
    et1 = np.array([np.cos(-theta_rad), np.sin(-theta_rad)])
    M = np.zeros((n + 1, n + 1))
    K = np.zeros_like(M)
    if b.second_order:
        eta = static_equilibrium(model, theta_rad, load_mass_kg)[0]
        Bx = b.phi_cloud[:, 0, :] - b.fs_cloud @ eta  # (n_g, n)
        By = b.phi_cloud[:, 1, :]
        m = b.fe.cloud_m
        BC = b.phi_tip.copy()
        BC[0] -= b.fs_tip @ eta
        M[:n, :n] = (m[:, None] * Bx).T @ Bx + (m[:, None] * By).T @ By + load_mass_kg * BC.T @ BC
        M[:n, n] = M[n, :n] = load_mass_kg * ell * (et1 @ BC)
        K[:n, :n] = b.stiffness_modal - model.gravity * np.sin(theta_rad) * (
            b.fs_weight + load_mass_kg * b.fs_tip)
    else:
        M[:n, :n] = b.mass_modal + load_mass_kg * b.phi_tip.T @ b.phi_tip
        M[:n, n] = M[n, :n] = load_mass_kg * ell * (et1 @ b.phi_tip)
        K[:n, :n] = b.stiffness_modal
    M[n, n] = load_mass_kg * ell**2
    K[n, n] = load_mass_kg * model.gravity * ell
    from scipy.linalg import eigh

    lam = eigh(K, M, eigvals_only=True)
    return np.sqrt(np.maximum(lam, 0)) / (2 * np.pi)


def axial_force_parts(fe):
    """FE geometric stiffness of the three parts of the boom's axial force at time t (tension
    positive): N(s) = (θ̇² S(s) − g sin θ m(s)) + F_x, with m(s), S(s) the mass and first
    moment of the mass cloud beyond s and F_x the rope force's axial component at C.
    Returns (K_G of N = m(s), of N = S(s), of N = 1) — the K_G(t) = Σ c_k(t) G_k split."""
    cs, cm = fe.cloud_s, fe.cloud_m

    def beyond(w):  # Σ w_g over the cloud points beyond each station s
        return lambda s: np.where(cs[None, :] > np.atleast_1d(s)[:, None], w[None, :], 0.0).sum(1)

    return (geometric_stiffness(fe, beyond(cm)), geometric_stiffness(fe, beyond(cm * cs)),
            geometric_stiffness(fe, lambda s: np.ones_like(s)))


def buckling_load_factor(model: CraneModel, theta_rad: float, load_mass_kg: float) -> float:
    """λ_cr of the axial force of the loaded boom at rest at θ (full FE, fixed-interface
    supports): the boom's weight beyond s and the hook load's weight, N(s) = −g sin θ
    (m(s) + m_L); inf when nothing is compressed (θ ≤ 0)."""
    fe = model.boom.fe
    Gw, _, G1 = _axial_parts_cached(fe)
    KG = -model.gravity * np.sin(theta_rad) * (Gw + load_mass_kg * G1)
    return critical_load_factor(fe.stiffness, KG, bending_dofs(fe))


def buckling_load_factors(model: CraneModel, theta_rad, load_mass_kg) -> np.ndarray:
    """λ_cr of :func:`buckling_load_factor` for many (θ, m_L) pairs at once, with numpy only
    (``crane-chart validate`` loads no scipy): with K = LLᵀ on the bending DOFs,
    λ_cr = 1/μ_max of L⁻¹(−K_G)L⁻ᵀ, −K_G = g sin θ (G_m + m_L G_1) (the boom's weight beyond
    s and the hook load's, at rest); inf where nothing is compressed (θ ≤ 0)."""
    fe = model.boom.fe
    free = bending_dofs(fe)
    Gm, _, G1 = (G[np.ix_(free, free)] for G in _axial_parts_cached(fe))
    Linv = np.linalg.inv(np.linalg.cholesky(fe.stiffness[np.ix_(free, free)]))
    Gm, G1 = Linv @ Gm @ Linv.T, Linv @ G1 @ Linv.T
    th, m = np.broadcast_arrays(np.atleast_1d(np.asarray(theta_rad, float)),
                                np.atleast_1d(np.asarray(load_mass_kg, float)))
    s = model.gravity * np.sin(th)
    mu = np.linalg.eigvalsh(s[:, None, None] * (Gm[None] + m[:, None, None] * G1[None]))[:, -1]
    with np.errstate(divide="ignore"):
        return np.where(mu > 0, 1.0 / np.where(mu > 0, mu, 1.0), np.inf)


def buckling_load_kN(model: CraneModel, theta_rad: float, rel_tol: float = 1e-6) -> float:
    """The hook load (kN) at which the boom at rest at θ buckles (λ_cr = 1, bisection on the
    load: μ_max grows with m_L); 0 when it buckles under its own weight, inf for θ ≤ 0."""
    if buckling_load_factors(model, theta_rad, 0.0)[0] <= 1.0:
        return 0.0
    lo, hi = 0.0, 1e3
    while buckling_load_factors(model, theta_rad, hi)[0] > 1.0:
        lo, hi = hi, 10 * hi
        if hi > 1e15:
            return float("inf")
    while hi - lo > rel_tol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if buckling_load_factors(model, theta_rad, mid)[0] > 1.0 else (lo, mid)
    return lo * model.gravity / 1e3


_AXIAL_CACHE: dict = {}


def _axial_parts_cached(fe):
    key = id(fe)
    if key not in _AXIAL_CACHE or _AXIAL_CACHE[key][0] is not fe:
        _AXIAL_CACHE[key] = (fe, axial_force_parts(fe))
    return _AXIAL_CACHE[key][1]


def uncoupled_blocks(*matrices: np.ndarray) -> list[np.ndarray]:
    """The index sets of the diagonal blocks that no matrix of ``matrices`` couples: the
    connected components of the graph of their common nonzero pattern, each sorted. A
    symmetric matrix whose off-block entries are exactly zero has as eigenvalues the union of
    its blocks' eigenvalues (a permutation similarity makes it block-diagonal)."""
    coupled = np.zeros(matrices[0].shape, bool)
    for A in matrices:
        coupled |= A != 0.0
    coupled |= coupled.T
    label = np.arange(len(coupled))
    while True:  # each index takes the smallest label of its neighbours until nothing changes
        new = np.where(coupled, label[None, :], len(label)).min(1)
        new = np.minimum(new, label)
        if np.array_equal(new, label):
            break
        label = new
    return [np.flatnonzero(label == k) for k in np.unique(label)]


def _buckling_parts(model: CraneModel):
    """Per uncoupled block of the bending DOFs (:func:`uncoupled_blocks` of K and the K_G
    parts: with A clamped, the spans A0–A and A–C): (L⁻¹ G_S L⁻ᵀ, L⁻¹ G_m L⁻ᵀ, L⁻¹ G_1 L⁻ᵀ),
    K = LLᵀ on the block; and the largest and smallest eigenvalue of each part over all
    blocks (for :func:`buckling_exceeds`); cached per FE model."""
    fe = model.boom.fe
    key = ("transformed", id(fe))
    if key not in _AXIAL_CACHE or _AXIAL_CACHE[key][0] is not fe:
        free = bending_dofs(fe)
        Gm, GS, G1 = (G[np.ix_(free, free)] for G in _axial_parts_cached(fe))
        Kf = fe.stiffness[np.ix_(free, free)]
        blocks = []
        for blk in uncoupled_blocks(Kf, Gm, GS, G1):
            sub = np.ix_(blk, blk)
            Linv = np.linalg.inv(np.linalg.cholesky(Kf[sub]))
            blocks.append(tuple(Linv @ G[sub] @ Linv.T for G in (GS, Gm, G1)))
        eig = [[np.linalg.eigvalsh(parts[k]) for parts in blocks] for k in range(3)]
        extremes = tuple((max(float(e[-1]) for e in ek), min(float(e[0]) for e in ek))
                         for ek in eig)
        _AXIAL_CACHE[key] = (fe, blocks, extremes)
    return _AXIAL_CACHE[key][1:]


def _minus_KG(model: CraneModel, theta, theta_dot, rope_axial_N):
    """The coefficients c_k(t) of −K_G(t) = Σ c_k G_k: (−θ̇², g sin θ, −F_x)."""
    th, thd, Fx = (np.atleast_1d(np.asarray(v, float)) for v in (theta, theta_dot, rope_axial_N))
    return -thd**2, model.gravity * np.sin(th), -Fx


def buckling_ratio_history(model: CraneModel, theta, theta_dot, rope_axial_N) -> np.ndarray:
    """1/λ_cr of the current axial force state at each time step (full FE, batched): with
    K = LLᵀ on the bending DOFs, the largest eigenvalue of L⁻¹(−K_G(t))L⁻ᵀ,
    K_G(t) = (θ̇² G_S − g sin θ G_m) + F_x G_1 (:func:`axial_force_parts`), clipped at 0. The
    clamp at A uncouples the spans A0–A and A–C: the eigenvalues are solved per block
    (:func:`_buckling_parts`, exact: the same eigenvalues), the largest only, compiled
    (:mod:`.compiled_eigen`; docs/speed.md, round 2)."""
    blocks, _ = _buckling_parts(model)
    c = _minus_KG(model, theta, theta_dot, rope_axial_N)
    nt = max(len(ck) for ck in c)
    mu = np.zeros(nt)  # the ratio is clipped at 0 (no compression: no buckling)
    for GS, Gm, G1 in blocks:  # the largest eigenvalue over the uncoupled blocks
        minus_KG = sum(ck[:, None, None] * G for ck, G in zip(c, (GS, Gm, G1)))
        if minus_KG.shape[0] != nt:  # constant coefficients: one matrix for every step
            minus_KG = np.broadcast_to(minus_KG, (nt,) + GS.shape)
        mu = np.maximum(mu, _largest_eigenvalues(minus_KG))
    return mu


def _largest_eigenvalues(A: np.ndarray) -> np.ndarray:
    """λ_max of each A[t]: compiled (:mod:`.compiled_eigen`), else numpy's eigvalsh (numba
    missing, or a non-finite result). ``A`` is passed as a writable C-ordered array: the one
    signature the warm-up loads (a read-only view would load a second one from the cache)."""
    A = np.require(A, float, ["C", "W"])
    try:
        from .compiled_eigen import largest_eigenvalues
    except ImportError:
        return np.linalg.eigvalsh(A)[:, -1]
    out = largest_eigenvalues(A)
    bad = ~np.isfinite(out)
    if bad.any():
        out[bad] = np.linalg.eigvalsh(A[bad])[:, -1]
    return out


def buckling_bound(model: CraneModel, theta, theta_dot, rope_axial_N, limit: float) -> np.ndarray:
    """Per time step: can the buckling ratio exceed ``limit``? False where Weyl's bound of
    :func:`buckling_exceeds` proves it does not (no eigenvalue problem)."""
    _, extremes = _buckling_parts(model)
    c = _minus_KG(model, theta, theta_dot, rope_axial_N)
    bound = sum(np.where(ck >= 0, ck * hi, ck * lo) for ck, (hi, lo) in zip(c, extremes))
    return bound * (1 + 1e-9) + 1e-12 > limit


def buckling_exceeds(model: CraneModel, theta, theta_dot, rope_axial_N, limit: float) -> np.ndarray:
    """Per time step: is the buckling ratio of :func:`buckling_ratio_history` above ``limit``?

    The same answer with few eigenvalue problems: by Weyl's inequality λ_max(Σ c_k G_k) ≤
    Σ λ_max(c_k G_k), and λ_max(c G) = c λ_max(G) for c ≥ 0, c λ_min(G) for c < 0; only the
    steps whose bound exceeds the limit are solved exactly."""
    out = np.zeros(len(np.atleast_1d(theta)), bool)
    maybe = np.flatnonzero(buckling_bound(model, theta, theta_dot, rope_axial_N, limit))
    if len(maybe):
        ratio = buckling_ratio_history(model, *(np.atleast_1d(np.asarray(v, float))[maybe]
                                               for v in (theta, theta_dot, rope_axial_N)))
        out[maybe] = ratio > limit
    return out


def loaded_frequency_table(model: CraneModel, load_kN: float, angles_deg) -> pd.DataFrame:
    import pandas as pd

    m = load_kN * 1000.0 / model.gravity
    rows = []
    for a in angles_deg:
        f = loaded_frequencies_Hz(model, np.radians(a), m)
        row = {"theta_deg": float(a), "radius_m": float(model.geometry.radius_m(np.radians(a)))}
        row.update({f"f{k + 1}_Hz": v for k, v in enumerate(f)})
        lam = buckling_load_factor(model, np.radians(a), m)
        row["buckling_load_factor"] = lam
        row["buckling_ratio"] = 1.0 / lam
        rows.append(row)
    return pd.DataFrame(rows)
