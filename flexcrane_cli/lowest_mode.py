"""The first fixed-interface mode of each boom mode family, with numpy alone (docs/model.md §3.3).

The preflight (:mod:`checks`) needs one modal quantity: the lowest natural frequency of the
reduced boom, which the output grid of every run must resolve (:func:`simulate.output_step_s`).
The reduced set holds the first ``counts[family]`` modes of each family
(:func:`beam.fixed_interface_modes`), so its lowest frequency is the lowest first mode of the
families used. The tip-force correction (:func:`beam.with_tip_force_correction`) does not
lower it: its Ritz subspace lies in the tip span's DOFs and holds the span's first mode, so its
smallest Ritz value is that mode's (Rayleigh–Ritz minimum principle).

Each family's problem K_f χ = ω² M_f χ (its free DOFs, :func:`beam._family_dofs`) is reduced
with the Cholesky factor M_f = L Lᵀ to the standard symmetric problem

    (L⁻¹ K_f L⁻ᵀ) y = ω² y,    χ = L⁻ᵀ y   (so χᵀ M_f χ = yᵀ y = 1),

solved by ``numpy.linalg.eigh``: the eigenproblem :func:`beam.family_modes` solves with scipy's
generalised solver, in a second formulation that needs no scipy (whose import alone takes
longer than ``crane-chart validate`` may; README, Speed / Start-up).
"""
from __future__ import annotations

import numpy as np

from .beam import BoomFE, ModeSet, _family_dofs

#: Mode families in the order of the reduced set (:func:`beam.fixed_interface_modes`).
FAMILIES = ("axial", "bending_foot_span", "bending_tip_span")


def first_family_mode(stiffness: np.ndarray, mass: np.ndarray) -> tuple[float, np.ndarray]:
    """(ω² , χ) of the lowest mode of K χ = ω² M (K symmetric, M symmetric positive definite),
    χ mass-normalised with its largest entry positive (the sign rule of beam.family_modes)."""
    L = np.linalg.cholesky(mass)
    Linv = np.linalg.inv(L)
    A = Linv @ stiffness @ Linv.T
    lam, y = np.linalg.eigh(0.5 * (A + A.T))
    chi = Linv.T @ y[:, 0]
    j = np.argmax(np.abs(chi))
    return float(lam[0]), (chi if chi[j] >= 0 else -chi)


def first_modes(fe: BoomFE, counts: dict[str, int]) -> ModeSet:
    """The first mode of every family with ``counts[family] > 0``: a mode set with the same
    lowest frequency as the boom's reduced set (module docstring)."""
    shapes, omegas, families = [], [], []
    for fam in FAMILIES:
        dofs = _family_dofs(fe)[fam]
        if counts.get(fam, 0) <= 0 or len(dofs) == 0:
            continue
        lam, chi = first_family_mode(fe.stiffness[np.ix_(dofs, dofs)], fe.mass[np.ix_(dofs, dofs)])
        shape = np.zeros(fe.n_dof)
        shape[dofs] = chi
        shapes.append(shape)
        omegas.append(np.sqrt(max(lam, 0.0)))
        families.append(fam)
    if not shapes:
        return ModeSet(np.zeros((fe.n_dof, 0)), np.zeros(0), [])
    return ModeSet(np.column_stack(shapes), np.array(omegas), families)
