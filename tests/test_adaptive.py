"""Tests of the adaptive layer: reference model (12), P of (15), the law (13)-(14), Theorem 2.

Gains: the paper's K of eq. (32) (package convention u = -K x~), so these tests do not depend
on the Theorem 1 solve. Independent routes: the Lyapunov equation (scipy) for a single-point
eq. (15), the block structure of the closed-form certificate, and closed-loop integrations
(solve_ivp) against equilibria derived by hand from the law.
"""

import numpy as np
import pytest
import scipy.linalg
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

from jibcrane_core import adaptive as ad
from jibcrane_core.lmi import PAPER_K, LMICertificationError
from jibcrane_core.model import augmented_state_space, plant_state_space

K_X, K_I = PAPER_K[:4], PAPER_K[4]
L_BOUNDS = (0.1, 0.7)
L_GRID = np.linspace(*L_BOUNDS, 61)


@pytest.fixture(scope="module")
def P_result():
    from jibcrane_core.model import CraneParameters

    return ad.lyapunov_P(CraneParameters(), K_X, K_I, L_BOUNDS)


# ---------------------------------------------------------------- reference model
def test_reference_model_is_nominal_closed_loop_with_integrator(params):
    l = 0.37
    ref = ad.reference_model(params, K_X, K_I, l)
    A, B, B_r, C = augmented_state_space(params, (l, 0.0, 0.0))
    A_s, B_s = plant_state_space(params, (l, 0.0, 0.0))
    assert_allclose(ref.A_m, A - B @ PAPER_K[None, :], rtol=0, atol=1e-14)
    # paper's 4-state A_m = A_s - B_s K_x (eq. 33 prints +: a typo) and B_m = -B_s K_I here
    assert_allclose(ref.A_m_plant, A_s - B_s @ K_X[None, :], atol=1e-14)
    assert_allclose(ref.A_m[:4, 4:], ref.B_m_plant, atol=1e-14)
    assert_allclose(ref.B_m_plant[:, 0], -B_s[:, 0] * K_I, atol=1e-14)
    assert_allclose(ref.A_m[4], [-1.0, l, 0, 0, 0])  # z_m' = r - y_m
    assert_allclose(ref.B_r[:, 0], [0, 0, 0, 0, 1])
    assert_allclose(ref.B_ad[:4], B_s)
    assert ref.B_ad[4, 0] == 0.0
    # the printed sign A_s + B_s K_x is not Hurwitz with the paper's K: the fix matters
    assert np.max(np.linalg.eigvals(A_s + B_s @ K_X[None, :]).real) > 0


def test_reference_model_rhs_vectorised(params, rng):
    ref = ad.reference_model(params, K_X, K_I, 0.5)
    xm = rng.normal(size=(5, 7))
    r = rng.normal(size=7)
    batch = ad.reference_model_rhs(ref, xm, r)
    for k in range(7):
        assert_allclose(batch[:, k], ref.A_m @ xm[:, k] + ref.B_r[:, 0] * r[k], atol=1e-13)
    assert ad.reference_model_rhs(ref, xm[:, 0], 0.3).shape == (5,)


def test_affine_l_p_matrices_match_model_on_the_curve(params):
    for l in (0.1, 0.23, 0.7, 1.9):
        A_m, B_ad = ad.closed_loop_matrices(params, K_X, K_I, l)
        ref = ad.reference_model(params, K_X, K_I, l)
        assert_allclose(A_m, ref.A_m, rtol=1e-12, atol=1e-12)
        assert_allclose(B_ad, ref.B_ad, rtol=1e-12, atol=1e-12)


def test_A_m_hurwitz_at_both_ends_and_across(params):
    worst = max(np.max(ad.reference_model(params, K_X, K_I, l).eigenvalues.real) for l in L_GRID)
    ends = [np.max(ad.reference_model(params, K_X, K_I, l).eigenvalues.real) for l in L_BOUNDS]
    assert max(ends) < -0.2  # slowest pole ~ -0.264 (integrator mode) at both ends
    assert worst < -0.2
    # the extra corner of the triangle cover is Hurwitz too (needed for eq. 15 there)
    l_c, p_c = ad.l_cover_points(L_BOUNDS, "triangle")[2]
    assert np.max(np.linalg.eigvals(ad.closed_loop_matrices(params, K_X, K_I, l_c, p_c)[0]).real) < 0


def test_triangle_cover_contains_the_curve():
    pts = ad.l_cover_points(L_BOUNDS, "triangle")
    T = np.vstack([pts.T, np.ones(3)])
    for l in L_GRID:
        bary = np.linalg.solve(T, [l, 1.0 / l, 1.0])
        assert np.all(bary >= -1e-12), (l, bary)
    assert_allclose(pts[2], [2 * 0.1 * 0.7 / 0.8, 2 / 0.8])


# ---------------------------------------------------------------- P of eq. (15)
def test_P_certified_at_both_ends_with_margin(P_result, params):
    P = P_result.P
    assert_allclose(P, P.T, atol=0)
    assert np.linalg.eigvalsh(P)[0] > 0.5
    # normalisation A_m^T P + P A_m <= -I: margin 1 up to solver tolerance
    assert_allclose(P_result.margins, [1.0, 1.0], atol=1e-6)
    assert_allclose(ad.lyapunov_margins(params, K_X, K_I, P, L_BOUNDS), P_result.margins,
                    rtol=1e-12)
    assert P_result.info["status"] == "optimal"
    assert P_result.info["lmi_margin"] < 0  # lmi.py convention: largest eigenvalue of "< 0"


def test_P_inequality_holds_on_interior_grid(P_result, params):
    # ends do not imply the interior (A_m not affine in l): check a grid explicitly
    assert ad.lyapunov_margins(params, K_X, K_I, P_result.P, L_GRID).min() > 0.99


def test_P_single_point_equals_lyapunov_equation(params):
    # with one A_m, min trace(P) s.t. A^T P + P A <= -I is the Lyapunov solution (= -I)
    l = 0.45
    res = ad.lyapunov_P(params, K_X, K_I, (l, l))
    A_m = ad.reference_model(params, K_X, K_I, l).A_m
    P_lyap = scipy.linalg.solve_continuous_lyapunov(A_m.T, -np.eye(5))
    assert_allclose(res.P, P_lyap, rtol=1e-5, atol=1e-5 * np.abs(P_lyap).max())


def test_P_scales_with_Q(params, P_result):
    res = ad.lyapunov_P(params, K_X, K_I, L_BOUNDS, Q=3.0 * np.eye(5))
    assert_allclose(res.P, 3.0 * P_result.P, rtol=1e-5, atol=1e-5 * np.abs(P_result.P).max())


def test_P_triangle_cover_certifies_interior(params):
    res = ad.lyapunov_P(params, K_X, K_I, L_BOUNDS, cover="triangle")
    assert len(res.margins) == 3 and res.margins.min() > 0.99
    assert ad.lyapunov_margins(params, K_X, K_I, res.P, L_GRID).min() > 0.99


def test_P_refuses_unstable_gain(params):
    with pytest.raises(ValueError, match="Hurwitz"):
        ad.lyapunov_P(params, -K_X, K_I, L_BOUNDS)


# ---------------------------------------------------------------- Theorem 2
def test_closed_form_certificate_cancels_cross_terms_at_every_vertex(P_result, params):
    P, g, s = P_result.P, ad.DEFAULT_GAMMA_S, ad.DEFAULT_SIGMA
    verts = ad.theorem2_vertices()
    assert verts.shape == (8, 4)
    X = ad.closed_form_certificate(P, g)
    assert_allclose(np.diag(X)[5:], 1.0 / g)
    for phi1, phi3, l, p in verts:
        A_m, B_ad = ad.closed_loop_matrices(params, K_X, K_I, l, p)
        Abar = ad.error_system_matrix(A_m, B_ad, P, [phi1, 0, phi3, 0], g, s)
        lhs = Abar.T @ X + X @ Abar
        expected = scipy.linalg.block_diag(A_m.T @ P + P @ A_m, -2 * s / g * np.eye(4))
        assert_allclose(lhs, expected, rtol=0, atol=1e-9 * np.abs(expected).max())
        assert np.linalg.eigvalsh(lhs)[-1] < 0
        # planted bug: a law using B_s at another rope length breaks the cancellation
        _, B_wrong = ad.closed_loop_matrices(params, K_X, K_I, 0.4)
        top = np.block([[A_m, B_ad @ np.array([[phi1, 0, phi3, 0]])],
                        [-g * np.array([[phi1], [0], [phi3], [0]]) @ B_wrong.T @ P, -s * np.eye(4)]])
        if l != 0.4:
            assert np.abs((top.T @ X + X @ top)[:5, 5:]).max() > 1e-3


def test_theorem2_lmi_certified_and_not_worse_than_closed_form(P_result, params):
    res = ad.theorem2_vertex_lmi(params, K_X, K_I, P_result.P)
    assert res.info["n_vertices"] == 8 and res.info["status"] == "optimal"
    assert res.vertex_margins.min() > 0 and res.vertex_margins_original.min() > 0
    assert np.linalg.eigvalsh(res.X)[0] > 0
    assert_allclose(np.trace(res.X_scaled), 9.0, rtol=1e-7)
    # the closed-form point (trace 9) is feasible, so the optimum is at least as good
    assert res.margin >= res.closed_form_margin * (1 - 1e-6)
    # closed-form margin: 9/(trace P + 4) * 2 sigma (the W~ block limits it)
    cf = 9.0 / (np.trace(P_result.P) + 4.0) * 2 * ad.DEFAULT_SIGMA
    assert_allclose(res.closed_form_margin, cf, rtol=1e-6)
    # the decay of W~ orthogonal to phi is exactly sigma: no certificate beats ~2 sigma scale
    assert res.margin < 2 * ad.DEFAULT_SIGMA


def test_theorem2_fails_without_sigma(P_result, params):
    # sigma = 0: W~ directions orthogonal to phi are undamped -> no strict certificate
    with pytest.raises(LMICertificationError):
        ad.theorem2_vertex_lmi(params, K_X, K_I, P_result.P, sigma=0.0)


@pytest.mark.parametrize("kwargs, name", [
    ({"gamma_s": 0.0}, "gamma_s"), ({"gamma_s": -1e-5}, "gamma_s"), ({"sigma": -1e-6}, "sigma"),
    ({"phi1_bounds": (1.1, -1.1)}, "phi1_bounds"), ({"phi3_bounds": (0.3, -0.3)}, "phi3_bounds"),
    ({"l_bounds": (0.7, 0.1)}, "l_bounds"),
])
def test_theorem2_bad_input(kwargs, name, params):
    with pytest.raises(ValueError, match=name):
        ad.theorem2_vertex_lmi(params, K_X, K_I, np.eye(5), **kwargs)


def test_law_bad_input():
    z = np.zeros(4)
    with pytest.raises(ValueError, match="gamma_s"):
        ad.adaptive_law_rate(z, z, np.zeros(5), np.ones(5), gamma_s=0.0)
    with pytest.raises(ValueError, match="sigma"):
        ad.adaptive_law_rate(z, z, np.zeros(5), np.ones(5), sigma=-1.0)
    with pytest.raises(ValueError, match="l_bounds"):
        ad.lyapunov_P(None, K_X, K_I, (0.7, 0.1))


# ---------------------------------------------------------------- the law
def test_basis_and_law_vectorised(rng):
    x = rng.normal(size=(4, 6))
    phi = ad.basis_phi(x)
    assert_allclose(phi[[1, 3]], 0.0)
    assert_allclose(phi[[0, 2]], x[[0, 2]])
    W = rng.normal(size=(4, 6))
    e = rng.normal(size=(5, 6))
    PB = rng.normal(size=5)
    rate = ad.adaptive_law_rate(W, phi, e, PB, 0.3, 0.2)
    for k in range(6):
        expect = -0.3 * phi[:, k] * (e[:, k] @ PB) - 0.2 * W[:, k]
        assert_allclose(rate[:, k], expect, atol=1e-14)
    assert_allclose(ad.adaptive_input(W, phi), np.einsum("ik,ik->k", W, phi))


def _closed_loop(params, P, gamma_s, sigma, W, r_of_t, t_final, l=0.4):
    """Plant with matched uncertainty W^T phi, reference model, law (14); frozen l."""
    A, B, B_r, _ = augmented_state_space(params, (l, 0.0, 0.0))
    ref = ad.reference_model(params, K_X, K_I, l)
    PB = P @ ref.B_ad[:, 0]

    def rhs(t, s):
        x, xm, W_hat = s[:5], s[5:10], s[10:]
        r = r_of_t(t)
        phi = ad.basis_phi(x[:4])
        u = -PAPER_K @ x - ad.adaptive_input(W_hat, phi)
        dx = A @ x + B[:, 0] * (u + W @ phi) + B_r[:, 0] * r
        return np.r_[dx, ad.reference_model_rhs(ref, xm, r),
                     ad.adaptive_law_rate(W_hat, phi, xm - x, PB, gamma_s, sigma)]

    sol = solve_ivp(rhs, (0.0, t_final), np.zeros(14), rtol=1e-9, atol=1e-11)
    assert sol.success
    return sol.y[:, -1], PB


W_TRUE = np.array([0.04, 0.5, -0.2, -0.3])  # W_2, W_4 multiply phi_2 = phi_4 = 0


def test_law_converges_to_true_W_with_persistent_excitation(P_result, params):
    # sigma = 0, r = two sinusoids: phi = [xi, 0, xi', 0] is persistently exciting in (1, 3)
    final, _ = _closed_loop(params, P_result.P, 1e-2, 0.0, W_TRUE,
                            lambda t: 0.4 * np.sin(0.3 * t) + 0.3 * np.sin(0.9 * t), 60.0)
    W_hat = final[10:]
    assert_allclose(W_hat[[0, 2]], W_TRUE[[0, 2]], atol=2e-3)
    assert_allclose(W_hat[[1, 3]], 0.0, atol=1e-12)  # no excitation, no sigma: never moves
    assert np.abs(final[5:10] - final[:5]).max() < 1e-3  # tracking error e -> 0


def test_law_sigma_biased_equilibrium(P_result, params):
    # Constant r: at rest xi = r, gamma = xi' = gamma' = 0, so e = [0,0,0,0, z_m - z],
    # phi = [r,0,0,0]. From z-balance K_I (z_m - z) = (W_hat1 - W1) r and the law at rest,
    # W_hat1 = -gamma r e_z (PB)_z / sigma  =>  W_hat1 = c/(1+c) W1,
    # c = gamma r^2 (PB)_z / (sigma K_I);  W_hat_{2,3,4} = 0 (sigma leakage).
    r0, gamma_s, sigma = 0.5, 1e-3, 1.0
    final, PB = _closed_loop(params, P_result.P, gamma_s, sigma, W_TRUE, lambda t: r0, 120.0)
    c = gamma_s * r0**2 * PB[4] / (sigma * K_I)
    assert c > 0.5  # a genuinely biased case (not W_hat ~ W nor ~ 0)
    assert_allclose(final[10:], [c / (1 + c) * W_TRUE[0], 0, 0, 0], rtol=1e-4, atol=1e-7)
    assert_allclose(final[:4], [r0, 0, 0, 0], atol=1e-7)
    assert_allclose(final[5:9], [r0, 0, 0, 0], atol=1e-7)
