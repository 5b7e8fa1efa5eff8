"""The first fixed-interface mode of each boom mode family, with numpy alone (docs/model.md §3.3).

The preflight (:mod:`~flexcrane_cli.charts.preflight`) needs one modal quantity: the lowest natural frequency of the
reduced boom, which the output grid of every run must resolve (:func:`~flexcrane_cli.dynamics.simulate.output_step_s`).
The reduced set holds the first ``counts[family]`` modes of each family
(:func:`beam.fixed_interface_modes`), so its lowest frequency is the lowest first mode of the
families used. The tip-force correction (:func:`beam.with_tip_force_correction`) does not
lower it: its Ritz subspace lies in the tip span's DOFs and holds the span's first mode, so its
smallest Ritz value is that mode's (Rayleigh–Ritz minimum principle).

Each family's problem K_f χ = ω² M_f χ (its free DOFs, :func:`beam._family_dofs`) is solved
for its lowest mode by inverse iteration: with A = K_f⁻¹ M_f (self-adjoint in the M_f inner
product, eigenvalues 1/ω²), v ← A v converges to the first mode at the rate (ω₁/ω₂)² per step
(≤ 0.11 for the rod and beam families) and the Rayleigh quotient μ = ⟨v, A v⟩_M / ⟨v, v⟩_M to
1/ω₁² at its square. Only smooth vectors pass through K_f⁻¹, so ω₁ stays accurate on fine
meshes, where a dense eigensolver loses digits to the highest modes (eps·ω²_max/ω²₁). It is the
eigenproblem :func:`beam.family_modes` solves with scipy's generalised solver, by a second
method that needs no scipy (whose import alone takes longer than ``crane-chart validate``
may; docs/speed.md, Start-up).
"""
from __future__ import annotations

import numpy as np

from .beam import BoomFE, ModeSet, _family_dofs

#: Mode families in the order of the reduced set (:func:`beam.fixed_interface_modes`).
FAMILIES = ("axial", "bending_foot_span", "bending_tip_span")


#: Inverse iteration stops when the Rayleigh quotient changes by less than RTOL (relative)
#: and the unit vector by less than VTOL (it converges at the rate, μ at its square).
RTOL = 1e-14
VTOL = 1e-12
MAX_ITERATIONS = 500


def first_family_mode(stiffness: np.ndarray, mass: np.ndarray) -> tuple[float, np.ndarray]:
    """(ω², χ) of the lowest mode of K χ = ω² M (K, M symmetric positive definite) by inverse
    iteration (module docstring); χ mass-normalised with its largest entry positive (the sign
    rule of beam.family_modes). LinAlgError if the iteration does not settle (a double lowest
    eigenvalue, which no boom family has)."""
    A = np.linalg.solve(stiffness, mass)
    v = A.sum(axis=1)  # A applied to a uniform field: no sign change, like the first mode
    v /= np.linalg.norm(v)
    mu = 0.0
    for _ in range(MAX_ITERATIONS):
        w = A @ v
        mu_new = float(v @ mass @ w) / float(v @ mass @ v)
        w /= np.linalg.norm(w)
        settled = abs(mu_new - mu) <= RTOL * abs(mu_new) and np.linalg.norm(w - v) <= VTOL
        v, mu = w, mu_new
        if settled:
            break
    else:
        raise np.linalg.LinAlgError("inverse iteration for the lowest boom mode did not settle")
    chi = v / np.sqrt(float(v @ mass @ v))
    j = np.argmax(np.abs(chi))
    return 1.0 / mu, (chi if chi[j] >= 0 else -chi)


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
