"""Theorem 1 (jibcrane_core.mathematics.theorem1) and the solve policy (.sdp): oracle = control.lqr on the reduced model, the literal 15x15
program (cvxpy), exact invariances (units, weights), certification, robustness beyond the
vertices, bad input, infeasible boxes and solver failures."""

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from jibcrane_core.mathematics import sdp, theorem1
from jibcrane_core.mathematics.certify import LMICertificationError, LMIInfeasibleError, LMISolverError, certify_lmis, lmi_margins
from jibcrane_core.mathematics.closed_loop import closed_loop_poles, frozen_lq_cost, ltv_closed_loop_response
from jibcrane_core.mathematics.theorem1 import robust_lq_gain, theorem1_lmi_blocks
from jibcrane_core.mathematics.printed import PAPER_K, PAPER_Q_DIAG, PAPER_R
from jibcrane_core.mathematics.model import CraneParameters, UncertaintyBox, augmented_state_space

from .literal_theorem1 import literal_program


def _lqr_oracle(params, theta, q_diag, R):
    """Independent route: control.lqr on augmented_state_space (accelerations unweighted)."""
    A, B, _, _ = augmented_state_space(params, theta)
    K, P, _ = control.lqr(A, B, np.diag(q_diag[:5]), R)
    return np.asarray(K).ravel(), P


def _random_frozen_cases(n, seed):
    """Seeded plants and weights: m_j 1-10 kg, m_p/m_j 0.05-0.9, k_t 2-200 N/A (2 decades),
    l in the box, Q entries 0.1-100 (3 decades), R 0.05-5 (2 decades)."""
    rng = np.random.default_rng(seed)
    cases = []
    for _ in range(n):
        m_j = float(np.exp(rng.uniform(np.log(1.0), np.log(10.0))))
        m_p = float(m_j * rng.uniform(0.05, 0.9))
        k_t = float(np.exp(rng.uniform(np.log(2.0), np.log(200.0))))
        l = float(rng.uniform(0.1, 0.7))
        q = tuple(float(v) for v in np.exp(rng.uniform(np.log(0.1), np.log(100.0), 5)))
        R = float(np.exp(rng.uniform(np.log(0.05), np.log(5.0))))
        cases.append(((m_j, m_p, k_t), l, q + (0.0, 0.0), R))
    return cases


@pytest.fixture(scope="module")
def robust_default():
    return robust_lq_gain(CraneParameters(), UncertaintyBox())


# ---------------------------------------------------------------- oracle (frozen point)
@pytest.mark.parametrize(
    "plant, l, q_diag, R",
    [
        ((2.5, 1.0, 25.0), 0.1, PAPER_Q_DIAG, PAPER_R),
        ((2.5, 1.0, 25.0), 0.4, PAPER_Q_DIAG, PAPER_R),
        ((2.5, 1.0, 25.0), 0.7, PAPER_Q_DIAG, PAPER_R),
        ((4.0, 0.5, 10.0), 0.5, PAPER_Q_DIAG, PAPER_R),
        ((2.5, 1.0, 25.0), 0.6, (1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0), 10.0),
        ((3.0, 1.5, 30.0), 0.3, (500.0, 2000.0, 10.0, 50.0, 300.0, 0.0, 0.0), 0.5),
        # Failed (K off 13.8 %) while the scaling was fitted to eq. (31) weights only.
        ((1.2, 1.0, 5.0), 0.4, (10.0, 10.0, 1.0, 1.0, 1.0, 0.0, 0.0), 0.1),
        ((1.2, 1.0, 5.0), 0.1, (10.0, 10.0, 1.0, 1.0, 1.0, 0.0, 0.0), 0.1),
    ]
    + _random_frozen_cases(8, seed=20260311),
)
def test_frozen_point_matches_riccati_lqr(plant, l, q_diag, R):
    params = CraneParameters(*plant)
    res = robust_lq_gain(params, UncertaintyBox.frozen(l), q_diag, R)
    K_lqr, P_lqr = _lqr_oracle(params, (l, 0.0, 0.0), q_diag, R)
    # Measured over these 16 cases: |K - K_lqr| <= 1.4e-4 max|K_lqr| (a gain near 0, e.g.
    # K_gamma' ~ 0.5 next to 50, is compared at the scale of K), per gain <= 8.9e-4
    # max(|K_lqr,i|, 1), bound 8.5e-5 relative (the margin 1e-5 and the solver tolerance
    # keep it from being exact). Tolerances: about twice the measured values.
    assert_allclose(res.K, K_lqr, rtol=0, atol=3e-4 * np.abs(K_lqr).max())
    assert_allclose(res.K, K_lqr, rtol=2e-3, atol=2e-3)
    assert_allclose(res.cost_bound, np.trace(P_lqr), rtol=2e-4)
    # A bound: never below the optimum (beyond solver tolerance).
    assert res.cost_bound >= np.trace(P_lqr) * (1 - 1e-6)
    assert res.info.status == "optimal" and res.info.worst_margin > 0


def test_frozen_point_with_acceleration_weights_matches_lqr_with_cross_term():
    """Q on xi'', gamma'' becomes cross-weighted reduced LQ (independent elimination here)."""
    params, l = CraneParameters(), 0.4
    q = (2000.0, 500.0, 100.0, 100.0, 100.0, 1.0, 1.0)
    res = robust_lq_gain(params, UncertaintyBox.frozen(l), q, 1.0)
    A, B, _, _ = augmented_state_space(params, (l, 0, 0))
    # accelerations = A[2:4] x + B[2:4] u (rows of the state-space model)
    Fx, Gu = A[2:4, :], B[2:4, :]
    Q2 = np.diag(q[5:])
    K, P, _ = control.lqr(A, B, np.diag(q[:5]) + Fx.T @ Q2 @ Fx, 1.0 + Gu.T @ Q2 @ Gu,
                          Fx.T @ Q2 @ Gu)
    # measured: K to 1.0e-5 (relative, floor 1), bound 4.9e-5 relative
    assert_allclose(res.K, np.ravel(K), rtol=3e-5, atol=3e-5)
    assert_allclose(res.cost_bound, np.trace(P), rtol=1e-4)


# ---------------------------------------------------------------- the literal program
def _literal_program(params, box, co, q, R, margin):
    """Reference: the literal 15x15 LMI (5) per vertex, (6), (7) in cvxpy, coordinates ``co``."""
    import cvxpy as cp

    prob, unpack = literal_program(co, q, R, margin)
    prob.solve(solver=cp.CLARABEL, tol_gap_abs=1e-9, tol_gap_rel=1e-9, tol_feas=1e-9)
    assert prob.status == "optimal"
    return unpack()


def test_lifted_program_matches_literal_15x15_program(robust_default):
    """One S >= C^T C shared by the vertices is LMI (5): the literal 15x15 program (cvxpy, same
    coordinates) has the same K and bound up to the O(margin) difference of the margin sets."""
    params, box = CraneParameters(), UncertaintyBox()
    co = theorem1.solver_coordinates(params, box, robust_default.P, "test")
    K_lit, bound_lit = _literal_program(params, box, co, np.asarray(PAPER_Q_DIAG), 1.0,
                                        theorem1.DEFAULT_MARGIN)
    # margin 1e-5 on O(1) data: the two optima are O(margin) apart
    assert_allclose(robust_default.cost_bound, bound_lit, rtol=1e-4)
    assert_allclose(robust_default.K, K_lit, rtol=0, atol=1e-3 * np.abs(K_lit).max())


def test_default_takes_two_passes_and_records_them(robust_default):
    att = robust_default.info.attempts
    assert [a["coordinates"] for a in att] == ["diag(riccati@centre)", "theorem1 pass 1"]
    assert all(a["status"] == "optimal" for a in att)


def test_robust_optimum_is_reproducible_without_tie_break(robust_default):
    """The min trace Z point barely depends on the margin (1e-5 vs 3e-6)."""
    assert not robust_default.info.refined and robust_default.info.refine_rel == 0
    tighter = robust_lq_gain(CraneParameters(), UncertaintyBox(), margin=3e-6)
    assert_allclose(tighter.K, robust_default.K, rtol=0,
                    atol=2e-4 * np.abs(robust_default.K).max())
    assert_allclose(tighter.cost_bound, robust_default.cost_bound, rtol=1e-4)


def test_optional_tie_break_stays_within_its_slack(robust_default):
    res = robust_lq_gain(CraneParameters(), UncertaintyBox(), refine_rel=1e-4)
    assert res.info.refined and res.info.worst_margin > 0
    assert_allclose(res.info.bound_step1, robust_default.cost_bound, rtol=1e-6)
    assert res.cost_bound <= (1 + 1e-4) * res.info.bound_step1 * (1 + 1e-7)
    # it moves K along the flat valley of the optimum at <= 1e-4 of the bound
    assert np.abs(res.K - robust_default.K).max() > 1e-3 * np.abs(res.K).max()


# ---------------------------------------------------------------- any units, any weights
def _assert_certified_and_stable(res, params, box):
    """Independent checks: solver status, numpy LMI margin, frozen poles at the vertices."""
    assert res.info.status == "optimal" and res.info.worst_margin > 0
    assert closed_loop_poles(params, box.vertices, res.K).real.max() < 0


@pytest.mark.parametrize("c", [1e-2, 1e-1, 4.0, 40.0, 1e3])
def test_input_scaling_u_to_cu_scales_K_only(robust_default, c):
    """k_t -> c k_t with R -> c^2 R is u -> u / c: K c and the bound are unchanged."""
    params, box = CraneParameters(k_t=25.0 * c), UncertaintyBox()
    res = robust_lq_gain(params, box, PAPER_Q_DIAG, c**2)
    _assert_certified_and_stable(res, params, box)
    assert_allclose(res.K * c, robust_default.K, rtol=0, atol=1e-4 * np.abs(robust_default.K).max())
    assert_allclose(res.cost_bound, robust_default.cost_bound, rtol=1e-4)


@pytest.mark.parametrize("k_t", [100.0, 200.0, 500.0, 1e3, 1e4, 1e6])
def test_other_motor_constants_certify(k_t):
    """Refused as infeasible before the coordinates were derived from the data (issue 12)."""
    params, box = CraneParameters(k_t=k_t), UncertaintyBox()
    res = robust_lq_gain(params, box)
    _assert_certified_and_stable(res, params, box)


@pytest.mark.parametrize("s", [1e-2, 1e-1, 10.0, 1e2])
def test_joint_scaling_of_masses_and_motor_constant_leaves_K_unchanged(robust_default, s):
    """Scaling the algebraic rows is a congruence of (5): the same K and bound."""
    params, box = CraneParameters(m_j=2.5 * s, m_p=1.0 * s, k_t=25.0 * s), UncertaintyBox()
    res = robust_lq_gain(params, box)
    _assert_certified_and_stable(res, params, box)
    assert_allclose(res.K, robust_default.K, rtol=0, atol=1e-4 * np.abs(robust_default.K).max())
    assert_allclose(res.cost_bound, robust_default.cost_bound, rtol=1e-4)


@pytest.mark.parametrize("Q_factor, R", [(1e-3, 1.0), (1e-1, 1.0), (10.0, 1.0), (1e3, 1.0),
                                         (1.0, 1e-4), (1.0, 1e-2), (1.0, 1e2), (1.0, 1e4),
                                         (1.0, 1e8)])
def test_weights_over_decades_certify(Q_factor, R):
    params, box = CraneParameters(), UncertaintyBox()
    res = robust_lq_gain(params, box, np.asarray(PAPER_Q_DIAG) * Q_factor, R)
    _assert_certified_and_stable(res, params, box)
    for v in box.vertices:  # the bound dominates the frozen cost at each vertex
        assert frozen_lq_cost(params, v, res.K, np.asarray(PAPER_Q_DIAG) * Q_factor, R) \
            < res.cost_bound


@pytest.mark.parametrize("box", [UncertaintyBox(), UncertaintyBox.frozen(0.55)])
@pytest.mark.parametrize("c", [1e-2, 100.0])
def test_jointly_scaled_weights_give_the_same_gain_and_a_scaled_bound(box, c):
    """(Q, R) -> c (Q, R): same K, c times the bound -- robust and frozen (the frozen case
    with this plant and these weights broke chapter 2's assert at 2.9e-4)."""
    params = CraneParameters(3.0, 0.8, 20.0)
    q = np.array([1000.0, 300.0, 50.0, 80.0, 60.0, 0.0, 0.0])
    ref = robust_lq_gain(params, box, q, 2.0)
    res = robust_lq_gain(params, box, c * q, c * 2.0)
    _assert_certified_and_stable(res, params, box)
    # K agrees to the solver's accuracy, which depends on the BLAS kernel: measured up to
    # 3.7e-7 of max|K| (frozen box) with OPENBLAS_CORETYPE unset or Haswell, 2.3e-6 with
    # Prescott (the robust box 3.5e-9); the bound to 2e-10 relative
    assert_allclose(res.K, ref.K, rtol=0, atol=1e-5 * np.abs(ref.K).max())
    assert_allclose(res.cost_bound, c * ref.cost_bound, rtol=1e-6)


def test_fast_rope_speed_certifies():
    """l' in +-5: feasible (refused as infeasible before); needs the stabilising-point pass."""
    params, box = CraneParameters(), UncertaintyBox(ld_bounds=(-5.0, 5.0))
    res = robust_lq_gain(params, box)
    _assert_certified_and_stable(res, params, box)
    assert closed_loop_poles(params, box.grid(7), res.K).real.max() < 0


# ---------------------------------------------------------------- certification
def test_returned_point_satisfies_every_vertex_lmi(robust_default):
    res = robust_default
    p, box = CraneParameters(), UncertaintyBox()
    blocks, sign = theorem1_lmi_blocks(p, box, PAPER_Q_DIAG, 1.0, res.X11, res.X21, res.X22,
                                       res.Y, res.Z)
    assert len([k for k in blocks if k.startswith("lmi5")]) == 8
    margins = lmi_margins(blocks, sign)
    assert min(margins.values()) > 0
    assert_allclose(min(margins.values()), res.info.worst_margin, rtol=1e-9)
    assert res.info.worst_margin > 0
    # the package's convention (positive = satisfied), recomputed from the eigenvalues
    assert_allclose(res.info.worst_margin, min(margins.values()), rtol=1e-9)
    assert res.info.worst_margin == margins[res.info.worst_block]
    rel = min(margins[k] / np.abs(np.linalg.eigvalsh(M)).max() for k, M in blocks.items())
    assert_allclose(res.info.worst_relative_margin, rel, rtol=1e-9)
    assert res.info.worst_relative_margin > 1e3 * res.info.acceptance_rel_tol
    assert res.info.worst_equilibrated_margin > res.info.acceptance_rel_tol
    # the gain as returned (Y replaced by K X11) still satisfies every block strictly
    blocks_K, _ = theorem1_lmi_blocks(p, box, PAPER_Q_DIAG, 1.0, res.X11, res.X21, res.X22,
                                      res.K @ res.X11, res.Z)
    assert min(lmi_margins(blocks_K, sign).values()) > 0 and res.info.gain_relative_margin > 0
    assert min(res.info.scaled_margins.values()) > res.info.design_margin / 10
    # K = Y X11^-1 and the bound dominates trace X11^-1
    assert_allclose(res.K @ res.X11, res.Y, rtol=1e-9, atol=1e-12)
    assert res.cost_bound >= res.info.trace_X11_inv
    assert res.info.solver == "CLARABEL" and "tol_feas" in res.info.settings


def test_certification_rejects_a_wrong_gain(robust_default):
    """Planted bug: flip the sign of Y (u = +K x) -> LMI (5) must fail."""
    res = robust_default
    blocks, sign = theorem1_lmi_blocks(CraneParameters(), UncertaintyBox(), PAPER_Q_DIAG, 1.0,
                                       res.X11, res.X21, res.X22, -res.Y, res.Z)
    with pytest.raises(LMICertificationError) as err:
        certify_lmis(blocks, sign, tol=0.0, status="optimal")
    assert err.value.status == "optimal"
    assert min(err.value.margins.values()) < 0


def test_certify_lmis_margins_and_errors():
    blocks = {"neg": -np.diag([1.0, 2.0]), "pos": np.diag([3.0, 0.5])}
    m = certify_lmis(blocks, {"neg": -1, "pos": 1}, tol=0.1)
    assert_allclose([m["neg"], m["pos"]], [1.0, 0.5])
    with pytest.raises(LMICertificationError):
        certify_lmis(blocks, {"neg": -1, "pos": 1}, tol=0.6)
    with pytest.raises(ValueError, match="symmetric"):
        certify_lmis({"a": np.array([[0.0, 1.0], [0.0, 0.0]])})


# ---------------------------------------------------------------- robustness beyond vertices
def test_frozen_closed_loop_stable_on_dense_grid(robust_default):
    grid = UncertaintyBox().grid(20)
    assert grid.shape == (8000, 3)
    poles = closed_loop_poles(CraneParameters(), grid, robust_default.K)
    assert poles.real.max() < -0.1


def test_frozen_vertex_costs_below_bound(robust_default):
    p, box = CraneParameters(), UncertaintyBox()
    for v in box.vertices:
        cost = frozen_lq_cost(p, v, robust_default.K)
        assert np.isfinite(cost) and cost < robust_default.cost_bound


def test_ltv_closed_loop_at_box_limits_bounded_and_lyapunov_decreasing(robust_default):
    res, p, box = robust_default, CraneParameters(), UncertaintyBox()
    t, x = ltv_closed_loop_response(p, res.K, box, [0.1, 0.05, 0.0, 0.0, 0.0], 12.0, n_out=600)
    V = np.einsum("ti,ij,tj->t", x, res.P, x)
    assert np.all(np.diff(V) <= 1e-6 * V[0])  # quadratic stability for moving theta
    assert V[-1] < 1e-2 * V[0]


# ---------------------------------------------------------------- paper's K
def test_paper_K_stabilises_vertices_but_costs_more(robust_default):
    p, box = CraneParameters(), UncertaintyBox()
    poles = closed_loop_poles(p, box.vertices, PAPER_K)
    assert poles.real.max() < 0
    ours = [frozen_lq_cost(p, v, robust_default.K) for v in box.vertices]
    paper = [frozen_lq_cost(p, v, PAPER_K) for v in box.vertices]
    assert np.all(np.array(paper) > np.array(ours))


# ---------------------------------------------------------------- bad input, infeasible
@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"Q_diag": (1.0,) * 6}, "Q_diag"),
        ({"Q_diag": (1.0, 1.0, 1.0, 1.0, -1.0, 0.0, 0.0)}, "Q_diag"),
        ({"R": 0.0}, "R"),
        ({"R": -1.0}, "R"),
        ({"margin": 0.0}, "margin"),
        ({"solver": "MOSEK"}, "solver"),
    ],
)
def test_bad_input_raises_value_error_naming_parameter(kwargs, name):
    with pytest.raises(ValueError, match=name):
        robust_lq_gain(CraneParameters(), UncertaintyBox(), **kwargs)


def test_reversed_bounds_rejected():
    with pytest.raises(ValueError, match="ldd_bounds"):
        UncertaintyBox(ldd_bounds=(2.0, -2.0))


@pytest.mark.parametrize("ldd", [20.0, 40.0])
def test_infeasible_box_refused_with_its_certificate(ldd):
    with pytest.raises(LMIInfeasibleError) as err:
        robust_lq_gain(CraneParameters(), UncertaintyBox(ldd_bounds=(-ldd, ldd)))
    cert = err.value.certificate
    assert isinstance(err.value, LMICertificationError) and err.value.status == "infeasible"
    assert cert["residual_l1"] <= theorem1.INFEASIBILITY_TOL and cert["margin"] <= 0
    assert f"{cert['residual_l1']:.2e}" in str(err.value)  # the numbers are in the message
    assert "no robust LQ controller for this box" in str(err.value)


def test_solver_failure_is_not_called_infeasible():
    """An iteration cap the solver cannot meet: LMISolverError, with the passes tried."""
    with pytest.raises(LMISolverError) as err:
        robust_lq_gain(CraneParameters(), UncertaintyBox(), max_iter=2)
    assert not isinstance(err.value, LMIInfeasibleError)
    assert err.value.status != "infeasible" and err.value.attempts
    assert "no infeasibility is claimed" in str(err.value)


def test_equilibrated_certification_resolves_graded_blocks_without_passing_bad_ones():
    # diag(1e8, 1e-8) is positive definite, but its smallest eigenvalue is 1e-16 of its norm:
    # below the floating-point resolution of a raw eigenvalue test. The congruence D M D keeps
    # the inertia and resolves it; an indefinite graded block must still fail.
    graded_pd = np.array([[1e8, 1e-1], [1e-1, 1e-8 + 1e-10]])
    with pytest.raises(LMICertificationError):
        certify_lmis({"M": graded_pd}, +1, tol=0.0, rel_tol=100 * np.finfo(float).eps)
    margins = certify_lmis({"M": graded_pd}, +1, tol=0.0, rel_tol=100 * np.finfo(float).eps,
                           equilibrate=True)
    assert margins["M"] > 0  # raw margin still reported
    graded_indefinite = np.array([[1e8, 2e0], [2e0, 1e-8]])  # det < 0
    with pytest.raises(LMICertificationError):
        certify_lmis({"M": graded_indefinite}, +1, tol=0.0, rel_tol=1e-14, equilibrate=True)


@pytest.mark.parametrize("q_factor", [(10.0, 1.0), (1.0, 0.1)])
def test_frozen_extreme_weights_match_riccati(q_factor):
    # l = 0.1, R = 0.01 with xi x 10 or z x 0.1
    q = np.asarray(PAPER_Q_DIAG, dtype=float).copy()
    q[0] *= q_factor[0]
    q[4] *= q_factor[1]
    params = CraneParameters()
    res = robust_lq_gain(params, UncertaintyBox.frozen(0.1), q, 0.01)
    assert res.info.status == "optimal" and res.info.worst_margin > 0
    K_lqr, P_lqr = _lqr_oracle(params, (0.1, 0.0, 0.0), q, 0.01)
    assert_allclose(res.K, K_lqr, rtol=0, atol=1e-2 * np.abs(K_lqr).max())
    assert_allclose(res.cost_bound, np.trace(P_lqr), rtol=1e-2)


# ---------------------------------------------------------------- degenerate boxes (issue 19)
DEGENERATE = {
    "l' = 0": {"ld_bounds": (0.0, 0.0)},
    "l'' = 0": {"ldd_bounds": (0.0, 0.0)},
    "l fixed, rates": {"l_bounds": (0.4, 0.4)},
    "l' = l'' = 0": {"ld_bounds": (0.0, 0.0), "ldd_bounds": (0.0, 0.0)},
    "l fixed, l' = 0": {"l_bounds": (0.4, 0.4), "ld_bounds": (0.0, 0.0)},
}
_TINY = 1e-6


def _widened(bounds):
    """The same box with every zero-width interval opened to +-1e-6 around its value."""
    out = {}
    for name, (lo, hi) in bounds.items():
        out[name] = (lo - _TINY, hi + _TINY) if lo == hi else (lo, hi)
    return out


@pytest.mark.parametrize("name", list(DEGENERATE))
def test_box_with_degenerate_intervals_solves_like_a_tiny_box(name):
    """Issue 19: a zero-width interval (l' = 0, l'' = 0 or l fixed with rates) must solve,
    with the K of the box opened to +-1e-6 (a feasible set O(1e-6) larger)."""
    params = CraneParameters()
    box = UncertaintyBox(**DEGENERATE[name])
    res = robust_lq_gain(params, box)
    assert res.info.worst_margin > 0
    assert res.info.status in ("optimal", "optimal_inaccurate")
    assert res.info.inaccurate_certified == (res.info.status == "optimal_inaccurate")
    # the paper-coordinate LMIs recomputed here, independently of the info record
    blocks, sign = theorem1_lmi_blocks(params, box, PAPER_Q_DIAG, 1.0, res.X11, res.X21,
                                       res.X22, res.Y, res.Z)
    assert min(lmi_margins(blocks, sign).values()) > 0
    tiny = robust_lq_gain(params, UncertaintyBox(**_widened(DEGENERATE[name])))
    # Measured: bounds within 1.5e-5 (relative); K within 2.5e-5 of max|K|, except with l
    # fixed (1.0e-3 and 3.8e-3): the robust optimum is flat in K there, a bound 1.5e-5
    # lower moves K by 4e-3 along its valley.
    k_tol = 1e-2 if name.startswith("l fixed") else 1e-4
    assert_allclose(res.K, tiny.K, rtol=0, atol=k_tol * np.abs(tiny.K).max())
    assert_allclose(res.cost_bound, tiny.cost_bound, rtol=5e-5)
    assert closed_loop_poles(params, box.vertices, res.K).real.max() < 0
    assert res.cost_bound <= tiny.cost_bound * (1 + 1e-6)  # a smaller box: bound not above


def test_fully_frozen_box_from_degenerate_intervals_is_the_riccati_lqr():
    """l fixed, l' = l'' = 0 given as intervals (not UncertaintyBox.frozen): control.lqr."""
    params, l = CraneParameters(), 0.4
    box = UncertaintyBox((l, l), (0.0, 0.0), (0.0, 0.0))
    res = robust_lq_gain(params, box)
    K_lqr, P_lqr = _lqr_oracle(params, (l, 0.0, 0.0), PAPER_Q_DIAG, 1.0)
    # same tolerances as the frozen oracle above (measured 3.1e-5 at this point)
    assert_allclose(res.K, K_lqr, rtol=0, atol=3e-4 * np.abs(K_lqr).max())
    assert_allclose(res.cost_bound, np.trace(P_lqr), rtol=2e-4)


# ---------------------------------------------------------------- the one solve policy
def test_policy_is_one_table_of_rounds():
    names = [s.name for s in sdp.SOLVE_POLICY]
    assert len(names) == len(set(names)) == 9
    starts = [s for s in sdp.SOLVE_POLICY if s.coordinates == "initial"]
    assert [s.tolerances for s in starts] == ["default", "tight feasibility", "looser"]
    assert set(s.tolerances for s in sdp.SOLVE_POLICY) <= set(sdp.TOLERANCE_STEPS)
    looser = sdp.step_settings(sdp.CLARABEL_SETTINGS, "looser")
    assert looser["tol_gap_abs"] == 10 * sdp.CLARABEL_SETTINGS["tol_gap_abs"]


def test_default_box_is_accepted_at_the_second_step(robust_default):
    info = robust_default.info
    assert info.step == sdp.SOLVE_POLICY[1].name and not info.inaccurate_certified
    assert info.note == "" and [a["step"] for a in info.attempts] == \
        [s.name for s in sdp.SOLVE_POLICY[:2]]


def test_solve_certified_generic_program_matches_lyapunov_solution():
    """A generic program through the one policy: min trace P s.t. A^T P + P A <= -I for
    one Hurwitz A has the Lyapunov solution as its unique minimiser (scipy, independent)."""
    import scipy.linalg

    A = np.array([[-1.0, 2.0, 0.0], [0.0, -3.0, 1.0], [0.5, 0.0, -2.0]])
    n = A.shape[0]
    prog = sdp.Program()
    prog.add_var("P", (n, n), symmetric=True)
    P = prog.expr("P")
    prog.psd("lyap", prog.const(-np.eye(n)) - sdp.he(sdp.mul(A.T, P)))
    prog.psd("P", P, 1e-9)
    values, info = sdp.solve_program(prog, prog.trace("P"))
    strict = {}

    def certify(v):  # the strict LMIs the program stands for, as eq. (15) would
        strict.update(certify_lmis({"A'P+PA": A.T @ v["P"] + v["P"] @ A, "P": v["P"]},
                                   {"A'P+PA": -1, "P": 1}, tol=0.0))
        return strict

    values2, info2 = sdp.solve_program(prog, prog.trace("P"), certify=certify)
    assert_allclose(values2["P"], values["P"], rtol=0, atol=1e-12)
    assert strict["A'P+PA"] > 0.5 and info2.margins == strict
    P_ref = scipy.linalg.solve_continuous_lyapunov(A.T, -np.eye(n))
    # solver tolerance 1e-8: the optimum is pinned to ~1e-4 of its scale along the
    # boundary (measured 2e-5)
    assert_allclose(values["P"], P_ref, rtol=0, atol=1e-4 * np.abs(P_ref).max())
    assert info.status == "optimal" and info.step == sdp.SOLVE_POLICY[0].name
    # the posed constraint is tight at the optimum: its margin is ~ -tol_feas (measured -3e-9)
    assert info.margins["lyap"] > -1e-7 and info.margins["P"] > 0.1 and len(info.attempts) == 1


def test_solve_certified_refuses_a_point_its_certificate_rejects():
    """A certify callback that refuses every point: every step is tried, nothing returned."""
    prog = sdp.Program()
    prog.add_var("p", (1, 1))
    prog.psd("p >= 1", prog.expr("p"), 1.0)

    def refuse(values):
        raise LMICertificationError("optimal", {"p": -1.0}, "planted refusal")

    with pytest.raises(LMISolverError) as err:
        sdp.solve_program(prog, prog.trace("p"), certify=refuse)
    assert len(err.value.attempts) == 3  # no coordinates: the three rounds' first steps
    assert all("not certified" in a["status"] for a in err.value.attempts)
