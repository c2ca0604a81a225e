"""Theorem 1 (jibcrane_core.lmi): oracle = control.lqr on the reduced model, certification,
robustness beyond the vertices, bad input, infeasible boxes."""

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from jibcrane_core import lmi
from jibcrane_core.lmi import (
    PAPER_K,
    PAPER_Q_DIAG,
    LMICertificationError,
    certify_lmis,
    closed_loop_poles,
    frozen_lq_cost,
    lmi_margins,
    ltv_closed_loop_response,
    robust_lq_gain,
    theorem1_lmi_blocks,
)
from jibcrane_core.model import CraneParameters, UncertaintyBox, augmented_state_space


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
        ((2.5, 1.0, 25.0), 0.1, PAPER_Q_DIAG, 1.0),
        ((2.5, 1.0, 25.0), 0.4, PAPER_Q_DIAG, 1.0),
        ((2.5, 1.0, 25.0), 0.7, PAPER_Q_DIAG, 1.0),
        ((4.0, 0.5, 10.0), 0.5, PAPER_Q_DIAG, 1.0),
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
    # 1 % per gain, relative to the largest gain (a gain near 0, e.g. K_gamma' ~ 0.5
    # next to 50, is compared at the scale of K).
    assert_allclose(res.K, K_lqr, rtol=0, atol=1e-2 * np.abs(K_lqr).max())
    assert_allclose(res.K, K_lqr, rtol=1e-2, atol=1e-2)
    assert_allclose(res.cost_bound, np.trace(P_lqr), rtol=1e-2)
    # A bound: never below the optimum (beyond solver tolerance).
    assert res.cost_bound >= np.trace(P_lqr) * (1 - 1e-6)
    assert res.info.status == "optimal" and res.info.lmi_margin < 0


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
    assert_allclose(res.K, np.ravel(K), rtol=1e-2, atol=1e-2)
    assert_allclose(res.cost_bound, np.trace(P), rtol=1e-2)


def test_joint_scaling_of_masses_and_motor_constant_leaves_K_unchanged(robust_default):
    """Congruence diag(I, s I) maps the feasible sets onto each other (NOTES claims otherwise)."""
    scaled = robust_lq_gain(CraneParameters(m_j=25.0, m_p=10.0, k_t=250.0), UncertaintyBox())
    assert_allclose(scaled.K, robust_default.K, rtol=2e-2, atol=2e-3)
    assert_allclose(scaled.cost_bound, robust_default.cost_bound, rtol=1e-3)


# ---------------------------------------------------------------- how the program is solved
def test_reduced_program_matches_literal_15x15_program(robust_default, monkeypatch):
    """Dropping the zero-weight rows of Q^1/2 X_d leaves the optimum unchanged (planted bug:
    dropping a weighted row changes the bound and K by far more than the tolerances)."""
    params, box = CraneParameters(), UncertaintyBox()
    q = np.asarray(PAPER_Q_DIAG)
    monkeypatch.setattr(lmi, "_LIFTED", False)
    reduced = robust_lq_gain(params, box)
    assert lmi._compile(params, box, lmi.DEFAULT_MARGIN, q, 1.0).rows == (0, 1, 2, 3, 4)
    monkeypatch.setattr(lmi, "_REDUCED_ROWS", False)
    literal = robust_lq_gain(params, box)
    assert lmi._compile(params, box, lmi.DEFAULT_MARGIN, q, 1.0).rows == tuple(range(7))
    assert_allclose(reduced.cost_bound, literal.cost_bound, rtol=1e-7)
    assert_allclose(reduced.K, literal.K, rtol=1e-4)


def test_lifted_program_matches_literal_program(robust_default, monkeypatch):
    """One S >= C^T C shared by the vertices is the same LMI (5): same bound and K up to
    the O(margin) difference of the two margin sets."""
    params, box = CraneParameters(), UncertaintyBox()
    cpb = lmi._compile(params, box, lmi.DEFAULT_MARGIN, np.asarray(PAPER_Q_DIAG), 1.0)
    assert cpb.lifted and cpb.variables["S"].shape == (5, 5)
    psd = [c.args[0].shape[0] for c in cpb.problem.constraints]
    assert sorted(psd) == [7] * 8 + [10, 11]  # 8 vertex blocks, LMI (7), S >= C^T C
    monkeypatch.setattr(lmi, "_LIFTED", False)
    monkeypatch.setattr(lmi, "_REDUCED_ROWS", False)
    literal = robust_lq_gain(params, box)
    # measured: bound 2.0e-5, K 2.0e-5 of max|K| apart
    assert_allclose(robust_default.cost_bound, literal.cost_bound, rtol=1e-4)
    assert_allclose(robust_default.K, literal.K, rtol=0, atol=2e-4 * np.abs(literal.K).max())


def test_robust_optimum_is_reproducible_without_tie_break(robust_default):
    """The step-1 optimum (the default for a robust box) does not depend on the margin
    (1e-5 vs 3e-6: K within 4e-5 of max|K| measured) - the reason no tie-break is needed."""
    assert not robust_default.info.refined and robust_default.info.refine_rel == 0
    tighter = robust_lq_gain(CraneParameters(), UncertaintyBox(), margin=3e-6)
    assert_allclose(tighter.K, robust_default.K, rtol=0,
                    atol=2e-4 * np.abs(robust_default.K).max())
    assert_allclose(tighter.cost_bound, robust_default.cost_bound, rtol=1e-4)


def test_optional_tie_break_stays_within_its_slack(robust_default):
    res = robust_lq_gain(CraneParameters(), UncertaintyBox(), refine_rel=1e-4)
    assert res.info.refined and res.info.lmi_margin < 0
    assert_allclose(res.info.bound_step1, robust_default.cost_bound, rtol=1e-6)
    assert robust_default.cost_bound <= res.cost_bound <= (1 + 1e-4) * res.info.bound_step1 * (
        1 + 1e-7)
    # it moves K along the flat valley of the optimum (measured 2.0 %) at <= 1e-4 of bound
    assert np.abs(res.K - robust_default.K).max() > 1e-3 * np.abs(res.K).max()


def test_lifted_form_is_used_for_robust_boxes_only():
    params = CraneParameters()
    q = np.asarray(PAPER_Q_DIAG)
    assert not lmi._compile(params, UncertaintyBox.frozen(0.4), lmi.DEFAULT_MARGIN, q,
                            1.0).lifted
    # acceleration weights make the acceleration columns of C non-zero: S is 7x7
    q_acc = q + np.array([0, 0, 0, 0, 0, 1.0, 1.0])
    cpb = lmi._compile(params, UncertaintyBox(), lmi.DEFAULT_MARGIN, q_acc, 1.0)
    assert cpb.lifted and cpb.variables["S"].shape == (7, 7)


def test_direct_clarabel_data_equal_cvxpy_data_after_parameter_change():
    """The re-filled conic data equal cvxpy's own canonicalisation at new Q/R values."""
    import cvxpy as cp

    params, box = CraneParameters(), UncertaintyBox()
    robust_lq_gain(params, box, refine_rel=1e-4)  # compiles and builds both Clarabel programs
    cpb = lmi._compile(params, box, lmi.DEFAULT_MARGIN, np.asarray(PAPER_Q_DIAG), 1.0)
    lmi._set_weights(cpb, np.array([1000.0, 800.0, 50.0, 100.0, 200.0, 0.0, 0.0]), 2.0)
    cpb.tiebreak.value, cpb.gamma_cap.value = 0.3, 1.7
    for what, problem in (("bound", cpb.problem), ("refine", cpb.refine_problem)):
        prog = cpb.programs[what]
        A, b, c = prog._data(prog._param_vector())
        data, _, _ = problem.get_problem_data(cp.CLARABEL)
        assert A.nnz == data["A"].nnz
        assert_allclose(A.toarray(), data["A"].toarray(), rtol=0, atol=1e-14)
        assert_allclose(b, data["b"], rtol=0, atol=1e-14)
        assert_allclose(c, data["c"], rtol=0, atol=1e-14)


def test_direct_clarabel_matches_cvxpy_solve(robust_default, monkeypatch):
    monkeypatch.setattr(lmi, "_DIRECT_CLARABEL", False)
    via_cvxpy = robust_lq_gain(CraneParameters(), UncertaintyBox())
    assert via_cvxpy.info.iterations == robust_default.info.iterations
    assert_allclose(via_cvxpy.K, robust_default.K, rtol=1e-8)
    assert_allclose(via_cvxpy.cost_bound, robust_default.cost_bound, rtol=1e-10)


def test_failed_lifted_program_falls_back_to_literal_program(robust_default, monkeypatch):
    calls = []
    solve = lmi._ClarabelProgram.solve

    def reduced_fails(prog, settings, what):
        n_rows = next(p.size for p in prog.parameters if p.name() == "q_sqrt")
        calls.append((what, n_rows))
        return ("optimal_inaccurate", 7) if n_rows < 7 else solve(prog, settings, what)

    monkeypatch.setattr(lmi._ClarabelProgram, "solve", reduced_fails)
    res = robust_lq_gain(CraneParameters(), UncertaintyBox())
    assert calls[0] == ("bound", 5) and ("bound", 7) in calls
    assert res.info.status == "optimal" and res.info.lmi_margin < 0
    assert_allclose(res.K, robust_default.K, rtol=0, atol=2e-4 * np.abs(res.K).max())


# ---------------------------------------------------------------- certification
def test_returned_point_satisfies_every_vertex_lmi(robust_default):
    res = robust_default
    p, box = CraneParameters(), UncertaintyBox()
    blocks, sign = theorem1_lmi_blocks(p, box, PAPER_Q_DIAG, 1.0, res.X11, res.X21, res.X22,
                                       res.Y, res.Z)
    assert len([k for k in blocks if k.startswith("lmi5")]) == 8
    margins = lmi_margins(blocks, sign)
    assert min(margins.values()) > 0
    assert_allclose(-min(margins.values()), res.info.lmi_margin, rtol=1e-9)
    assert res.info.lmi_margin < 0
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


@pytest.mark.parametrize("box", [UncertaintyBox(ldd_bounds=(-40.0, 40.0)),
                                 UncertaintyBox(l_bounds=(0.001, 0.7))])
def test_infeasible_box_reported_as_such(box):
    with pytest.raises(LMICertificationError) as err:
        robust_lq_gain(CraneParameters(), box)
    assert err.value.status == "infeasible"
    assert err.value.margins["best_margin"] > 0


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


@pytest.mark.parametrize("scale", [0.1, 10.0])
def test_robust_synthesis_certifies_with_rescaled_weights(scale):
    # Re-running with Q scaled by 10 used to fail the paper-coordinate check of LMI (7):
    # its 10x10 block is graded over ~14 decades. Through the Schur complement and the
    # equilibrated test it certifies, and every LMI is still re-checked.
    q = np.asarray(PAPER_Q_DIAG) * scale
    res = robust_lq_gain(CraneParameters(), UncertaintyBox(), q, 1.0)
    assert res.info.status == "optimal"
    assert res.info.lmi_margin < 0
    blocks, sign = theorem1_lmi_blocks(CraneParameters(), UncertaintyBox(), q, 1.0, res.X11,
                                       res.X21, res.X22, res.Y, res.Z)
    for name, M in blocks.items():
        w = np.linalg.eigvalsh(0.5 * (M + M.T))
        assert (w[-1] < 0) if sign[name] < 0 else (w[0] > 0), name


@pytest.mark.parametrize("c", [30.0, 100.0, 1000.0])
def test_jointly_scaled_weights_give_the_same_gain_and_a_scaled_bound(robust_default, c):
    # (Q, R) -> (c Q, c R) maps the feasible sets onto each other with the same K and c
    # times the bound. Q x 30 and Q x 100 (R = 1) were refused (optimal_inaccurate,
    # solver_error) before the weights were normalised to eq. (31)'s scale.
    q = np.asarray(PAPER_Q_DIAG) * c
    res = robust_lq_gain(CraneParameters(), UncertaintyBox(), q, c)
    assert res.info.status == "optimal" and res.info.lmi_margin < 0
    assert_allclose(res.info.weight_scale, c, rtol=1e-12)
    assert_allclose(res.K, robust_default.K, rtol=0, atol=1e-6 * np.abs(res.K).max())
    assert_allclose(res.cost_bound, c * robust_default.cost_bound, rtol=1e-9)
    # Q alone scaled: a different (but certified) problem, K moves by < 1 % (R barely
    # matters in this box, see chapter 6)
    only_q = robust_lq_gain(CraneParameters(), UncertaintyBox(), q, 1.0)
    assert only_q.info.status == "optimal" and only_q.info.lmi_margin < 0
    assert_allclose(only_q.K, robust_default.K, rtol=0, atol=1e-2 * np.abs(res.K).max())


@pytest.mark.parametrize("q_factor", [(10.0, 1.0), (1.0, 0.1)])
def test_frozen_extreme_weights_certify_through_the_tolerance_fallback(q_factor):
    # l = 0.1, R = 0.01 with xi x 10 or z x 0.1: at the frozen tolerances (1e-9) Clarabel
    # reports "optimal" at a point whose LMI (5) margin is -1e-5 (refused); the robust-box
    # tolerances give a certified point that matches the Riccati LQR.
    q = np.asarray(PAPER_Q_DIAG, dtype=float).copy()
    q[0] *= q_factor[0]
    q[4] *= q_factor[1]
    params = CraneParameters()
    res = robust_lq_gain(params, UncertaintyBox.frozen(0.1), q, 0.01)
    assert res.info.settings["tol_feas"] == lmi._CLARABEL_DEFAULTS["tol_feas"]
    K_lqr, P_lqr = _lqr_oracle(params, (0.1, 0.0, 0.0), q, 0.01)
    assert_allclose(res.K, K_lqr, rtol=0, atol=1e-2 * np.abs(K_lqr).max())
    assert_allclose(res.cost_bound, np.trace(P_lqr), rtol=1e-2)
