"""The vectorised model pieces of issue 22 (docs/speed.md, "Issue 22, round 2: in process")
against independent formulations written here: closed-form sections, textbook element
matrices, exact polynomial integration, a brute-force midpoint rule, and the full (unsplit)
generalised eigenproblem of the buckling ratio. All fast (a rigid-free default model, no run).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.polynomial import Polynomial as P

from flexcrane_cli.config.reading import load_config
from flexcrane_cli.dynamics import modal
from flexcrane_cli.model.beam import BoomSpec, assemble, bending_dofs, geometric_stiffness
from flexcrane_cli.model.crane import build_model
from flexcrane_cli.model.sections import section_properties


def _octagon(h, b, c):
    """Closed form of a solid h × b rectangle less four 45° corner triangles of leg c:
    A = bh − 2c², I = bh³/12 − 4 (c⁴/36 + c²/2 (h/2 − c/3)²) (parallel axes)."""
    return b * h - 2 * c**2, b * h**3 / 12 - 4 * (c**4 / 36 + c**2 / 2 * (h / 2 - c / 3) ** 2)


def test_batched_sections_against_closed_form():
    """section_properties over 40 sections at once = the hollow octagon (box) by hand."""
    rng = np.random.default_rng(7)
    h, b = rng.uniform(0.3, 1.4, 40), rng.uniform(0.25, 1.1, 40)
    t, c = 0.009, 0.07
    c_in = c - (2 - math.sqrt(2)) * t
    A, I = section_properties("octagonal_box", h, b, t, c)
    a_o, i_o = _octagon(h, b, c)
    a_i, i_i = _octagon(h - 2 * t, b - 2 * t, c_in)
    np.testing.assert_allclose(A, a_o - a_i, rtol=1e-12)
    np.testing.assert_allclose(I, i_o - i_i, rtol=1e-12)
    A, I = section_properties("box", h, b, t, c)
    np.testing.assert_allclose(A, b * h - (b - 2 * t) * (h - 2 * t), rtol=1e-12)
    np.testing.assert_allclose(I, (b * h**3 - (b - 2 * t) * (h - 2 * t) ** 3) / 12, rtol=1e-12)


def _spec(nodes, height=0.8, width=0.6, **kw):
    return BoomSpec(length_m=nodes[-1], interface_station_m=nodes[-1], youngs_modulus_Pa=2.1e11,
                    density_kg_m3=7850.0, station_s_m=(0.0, nodes[-1]),
                    station_height_m=(height, kw.pop("tip_height", height)),
                    station_width_m=(width, width), wall_thickness_m=0.01, chamfer_m=0.05,
                    shape="octagonal_box", elements_per_segment=(), node_stations_m=tuple(nodes),
                    **kw)


def test_assemble_uniform_boom_equals_textbook_element_matrices():
    """A uniform boom of 3 unequal elements: M, K = the textbook Euler–Bernoulli frame element
    matrices (axial EA/L, ρAL/6; bending EI/L³ [12 6L …], ρAL/420 [156 22L …]) assembled by
    hand."""
    nodes = (0.0, 1.7, 4.0, 4.9)
    spec = _spec(nodes)
    fe = assemble(spec)
    (A,), (I,) = section_properties(spec.shape, [0.8], [0.6], 0.01, 0.05)
    E, rho = spec.youngs_modulus_Pa, spec.density_kg_m3
    M, K = np.zeros((12, 12)), np.zeros((12, 12))
    for e in range(3):
        L = nodes[e + 1] - nodes[e]
        ax, bend = [3 * e, 3 * e + 3], [3 * e + 1, 3 * e + 2, 3 * e + 4, 3 * e + 5]
        K[np.ix_(ax, ax)] += E * A / L * np.array([[1, -1], [-1, 1]])
        M[np.ix_(ax, ax)] += rho * A * L / 6 * np.array([[2, 1], [1, 2]])
        K[np.ix_(bend, bend)] += E * I / L**3 * np.array(
            [[12, 6 * L, -12, 6 * L], [6 * L, 4 * L**2, -6 * L, 2 * L**2],
             [-12, -6 * L, 12, -6 * L], [6 * L, 2 * L**2, -6 * L, 4 * L**2]])
        M[np.ix_(bend, bend)] += rho * A * L / 420 * np.array(
            [[156, 22 * L, 54, -13 * L], [22 * L, 4 * L**2, 13 * L, -3 * L**2],
             [54, 13 * L, 156, -22 * L], [-13 * L, -3 * L**2, -22 * L, 4 * L**2]])
    np.testing.assert_allclose(fe.stiffness, K, rtol=1e-12, atol=1e-12 * np.abs(K).max())
    np.testing.assert_allclose(fe.mass, M, rtol=1e-12, atol=1e-12 * np.abs(M).max())
    # the mass cloud: ρA w L at each element's Gauss points, the cloud matrix S its N_u, N_v
    assert fe.total_mass_kg == pytest.approx(rho * A * nodes[-1], rel=1e-13)
    np.testing.assert_allclose(np.einsum("g,gci,gcj->ij", fe.cloud_m, fe.cloud_S, fe.cloud_S),
                               M, rtol=1e-12, atol=1e-12 * np.abs(M).max())
    # S at each cloud point interpolates exactly: u linear (u_j = 1 + 2 s_j) and v cubic
    # (Hermite: v_j = s_j³, ψ_j = 3 s_j²) are reproduced at the points s_g
    sn = fe.s_nodes
    dofs = np.ravel(np.column_stack([1 + 2 * sn, sn**3, 3 * sn**2]))
    np.testing.assert_allclose(fe.cloud_S @ dofs, np.column_stack([1 + 2 * fe.cloud_s, fe.cloud_s**3]),
                               rtol=1e-13, atol=1e-13)


def _hermite_slopes(L):
    """dN_v/dx of the Hermite cubic on [0, L] as polynomials in x, DOFs (v1, ψ1, v2, ψ2)."""
    x = P([0, 1 / L])  # ξ = x / L
    shapes = [1 - 3 * x**2 + 2 * x**3, L * (x - 2 * x**2 + x**3), 3 * x**2 - 2 * x**3,
              L * (-x**2 + x**3)]
    return [s.deriv() for s in shapes]


def test_geometric_stiffness_of_one_element_textbook_and_linear_force():
    """One element of length L: constant N gives the textbook K_G = N/(30L) [36 3L −36 3L; …];
    a linear N(x) the exact integral ∫ N φᵢ′ φⱼ′ dx (polynomial algebra, no quadrature)."""
    L = 2.3
    fe = assemble(_spec((0.0, L)))
    bend = [1, 2, 4, 5]
    N0 = -4.2e5
    KG = geometric_stiffness(fe, lambda s: np.full(np.shape(s), N0))
    ref = N0 / (30 * L) * np.array([[36, 3 * L, -36, 3 * L], [3 * L, 4 * L**2, -3 * L, -L**2],
                                    [-36, -3 * L, 36, -3 * L], [3 * L, -L**2, -3 * L, 4 * L**2]])
    np.testing.assert_allclose(KG[np.ix_(bend, bend)], ref, rtol=1e-12, atol=1e-12 * abs(N0))
    assert np.all(KG[[0, 3], :] == 0) and np.all(KG[:, [0, 3]] == 0)  # no axial DOF
    N1, N2 = -3e5, 1.1e5
    KG = geometric_stiffness(fe, lambda s: N1 + (N2 - N1) * np.asarray(s) / L)
    d = _hermite_slopes(L)
    N = P([N1, (N2 - N1) / L])
    ref = np.array([[(N * di * dj).integ()(L) for dj in d] for di in d])
    np.testing.assert_allclose(KG[np.ix_(bend, bend)], ref, rtol=1e-12, atol=1e-12 * abs(N1))


def test_weight_beyond_s_stiffness_against_midpoint_rule():
    """K_G of N(s) = m(s), the cloud's mass beyond s (a step function that jumps at every cloud
    point), on the tapered default boom: against a midpoint rule with 3000 points per element
    and the step function evaluated directly (error O(1/3000²) between jumps, O(1/3000) at
    them)."""
    fe = build_model(load_config(None)).boom.fe
    G_m, _, G_1 = modal.axial_force_parts(fe)
    ref_m, ref_1 = np.zeros_like(G_m), np.zeros_like(G_1)
    n_mid = 3000
    for e in range(len(fe.s_nodes) - 1):
        s0, L = fe.s_nodes[e], fe.s_nodes[e + 1] - fe.s_nodes[e]
        x = (np.arange(n_mid) + 0.5) / n_mid * L
        slopes = np.array([p(x) for p in _hermite_slopes(L)])  # (4, n_mid)
        m_beyond = np.array([fe.cloud_m[fe.cloud_s > s0 + xx].sum() for xx in x])
        idx = [3 * e + 1, 3 * e + 2, 3 * e + 4, 3 * e + 5]
        ref_m[np.ix_(idx, idx)] += (slopes * m_beyond) @ slopes.T * (L / n_mid)
        ref_1[np.ix_(idx, idx)] += slopes @ slopes.T * (L / n_mid)
    np.testing.assert_allclose(G_m, ref_m, atol=1e-5 * np.abs(ref_m).max())  # measured 7.7e-7
    np.testing.assert_allclose(G_1, ref_1, atol=1e-6 * np.abs(ref_1).max())


def test_uncoupled_blocks_of_a_permuted_block_matrix():
    rng = np.random.default_rng(3)
    perm = rng.permutation(9)
    A = np.zeros((9, 9))
    for blk in ([0, 1, 2, 3], [4, 5], [6, 7, 8]):
        A[np.ix_(blk, blk)] = rng.uniform(1, 2, (len(blk), len(blk)))
    A[6, 8] = A[8, 6] = 0.0  # 6 and 8 stay coupled through 7
    A[6, 6] = 0.0
    B = A[np.ix_(perm, perm)]
    found = sorted(tuple(perm[b]) for b in modal.uncoupled_blocks(B))
    assert sorted(tuple(sorted(x)) for x in found) == [(0, 1, 2, 3), (4, 5), (6, 7, 8)]
    assert [list(b) for b in modal.uncoupled_blocks(np.eye(3))] == [[0], [1], [2]]
    assert [list(b) for b in modal.uncoupled_blocks(np.ones((3, 3)))] == [[0, 1, 2]]


@pytest.mark.parametrize("config", [None, "configs/demo_rear_pull.yaml"])
def test_buckling_ratio_history_equals_full_generalised_problem(config):
    """buckling_ratio_history (per block, Cholesky-transformed) = the largest μ of
    (−K_G) x = μ K x on all bending DOFs at once (scipy's generalised eigh), for states with
    either sign of every coefficient; 0 where nothing is compressed."""
    from scipy.linalg import eigh

    model = build_model(load_config(config))
    fe = model.boom.fe
    free = bending_dofs(fe)
    G_m, G_S, G_1 = (G[np.ix_(free, free)] for G in modal.axial_force_parts(fe))
    Kf = fe.stiffness[np.ix_(free, free)]
    rng = np.random.default_rng(11)
    th = np.concatenate([rng.uniform(-0.3, 1.4, 40), [-0.2]])
    thd = np.concatenate([rng.uniform(-0.4, 0.4, 40), [0.0]])
    Fx = np.concatenate([rng.uniform(-9e5, 3e5, 40), [1e5]])  # last: all in tension
    got = modal.buckling_ratio_history(model, th, thd, Fx)
    ref = np.array([max(eigh(-(thd[k] ** 2 * G_S - model.gravity * math.sin(th[k]) * G_m
                                + Fx[k] * G_1), Kf, eigvals_only=True)[-1], 0.0)
                    for k in range(len(th))])
    np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-13 * ref.max())
    assert got[-1] == 0.0 and ref.max() > 0
    blocks, _ = modal._buckling_parts(model)  # the spans A0–A and A–C (docs/second_order.md)
    assert [b[0].shape[0] for b in blocks] == ([7, 16] if config is None else [7, 22])


def test_buckling_ratio_uses_the_warm_up_signature():
    """A run's buckling ratio calls the compiled kernel with the argument type the warm-up
    loads (dynamics/warm_up.py): no second signature is loaded from the cache in a process
    (≈ 24 ms each; before round 3 the per-step coefficients gave a read-only view)."""
    from flexcrane_cli.dynamics.compiled_eigen import largest_eigenvalues

    model = build_model(load_config(None))
    largest_eigenvalues(np.eye(2)[None])  # what warm_up._tiny_run calls
    loaded = set(largest_eigenvalues.signatures)
    nt = 50
    mu = modal.buckling_ratio_history(model, np.linspace(0.0, 1.3, nt), np.full(nt, 0.05),
                                      np.full(nt, -2e5))
    assert mu.shape == (nt,) and mu.max() > 0
    assert set(largest_eigenvalues.signatures) == loaded


def test_compiled_largest_eigenvalue_against_lapack():
    """compiled_eigen.largest_eigenvalues = LAPACK's (numpy.linalg.eigvalsh) largest eigenvalue
    to round-off of ‖A‖, on random symmetric matrices of every size up to 23 and the hard
    cases: zero, multiples of I, already diagonal, a (nearly) double largest eigenvalue,
    indefinite and negative definite, tiny and huge scales."""
    from flexcrane_cli.dynamics.compiled_eigen import largest_eigenvalues

    rng = np.random.default_rng(5)
    for k in (1, 2, 3, 5, 7, 16, 23):
        A = rng.standard_normal((60, k, k))
        A = A + A.transpose(0, 2, 1)
        A[0] = 0.0
        A[1] = 3.0 * np.eye(k)
        A[2] = np.diag(rng.standard_normal(k))
        Q = np.linalg.qr(rng.standard_normal((k, k)))[0]
        lam = np.sort(rng.standard_normal(k))
        lam[-2:] = 2.0
        A[3] = Q @ np.diag(lam) @ Q.T  # double largest
        lam[-1] = 2.0 + 1e-9
        A[4] = Q @ np.diag(lam) @ Q.T  # nearly double
        A[5] = -(A[5] @ A[5].T) - np.eye(k)  # negative definite
        A[6:10] *= 1e-12
        A[10:14] *= 1e9
        ref = np.linalg.eigvalsh(A)
        got = largest_eigenvalues(np.ascontiguousarray(A))
        scale = np.maximum(np.abs(ref).max(1), 1e-300)
        assert np.all(np.abs(got - ref[:, -1]) <= 1e-13 * scale), k
        assert got[0] == 0.0 and got[1] == pytest.approx(3.0, rel=1e-15)
