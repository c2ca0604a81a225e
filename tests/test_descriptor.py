"""Section 2 as a general method: any affine descriptor system, checked against independent routes.

Oracles: at a single vertex Theorem 1 is the Riccati LQR of the reduced system
(``control.lqr`` on a state space written by hand), for the two-mass benchmark at each ``k``
and for the crane; the crane through the generic path is the crane's own call, bit for bit
(same process); a redundant ``delta`` (zero matrices) changes nothing; eq. (15) for one
matrix is the Lyapunov solution; bad input is refused naming the argument.
"""

import control
import numpy as np
import pytest
import scipy.linalg
from numpy.testing import assert_allclose

from jibcrane_core.mathematics.descriptor import (AffineDescriptorSystem,
                                                  redundant_descriptor_form)
from jibcrane_core.mathematics.descriptor_loops import frozen_grid, step_response
from jibcrane_core.mathematics.lyapunov import common_lyapunov_P
from jibcrane_core.mathematics.model import (CraneParameters, UncertaintyBox,
                                             augmented_state_space, crane_system,
                                             descriptor_matrices)
from jibcrane_core.mathematics.printed import PAPER_Q_DIAG
from jibcrane_core.mathematics.theorem1 import robust_lq_gain
from jibcrane_core.mathematics.theorem2 import theorem2_lmi

Q5 = np.ones(5)  # Q = I on [x1, x2, v1, v2, z]


def two_masses(k_bounds, m_1=1.0, m_2=1.0, extra=None):
    """Wie & Bernstein's benchmark in eq. (1): E = diag(1, 1, m_1, m_2), spring k."""
    A0 = np.zeros((4, 4))
    A0[0, 2] = A0[1, 3] = 1.0
    Ak = np.zeros((4, 4))
    Ak[2, :2] = [-1.0, 1.0]
    Ak[3, :2] = [1.0, -1.0]
    E = [np.diag([1.0, 1.0, m_1, m_2]), np.zeros((4, 4))]
    A = [A0, Ak]
    B = [[[0.0], [0.0], [1.0], [0.0]], np.zeros((4, 1))]
    C = [[[0.0, 1.0, 0.0, 0.0]], np.zeros((1, 4))]
    bounds = [k_bounds]
    if extra is not None:  # a redundant parameter: zero matrices
        E, A, B, C = (M + [np.zeros_like(np.asarray(M[1]))] for M in (E, A, B, C))
        bounds.append(extra)
    return AffineDescriptorSystem(E, A, B, C, bounds)


def two_masses_lqr(k, m_1=1.0, m_2=1.0):
    """Independent route: the state space with integrator written by hand, control.lqr."""
    A = np.array([[0, 0, 1, 0, 0], [0, 0, 0, 1, 0], [-k / m_1, k / m_1, 0, 0, 0],
                  [k / m_2, -k / m_2, 0, 0, 0], [0, -1, 0, 0, 0]], dtype=float)
    B = np.array([[0], [0], [1 / m_1], [0], [0]])
    K, P, _ = control.lqr(A, B, np.eye(5), 1.0)
    return np.asarray(K).ravel(), P


@pytest.mark.parametrize("k, m_1, m_2", [(0.5, 1.0, 1.0), (1.0, 1.0, 1.0), (2.0, 1.0, 1.0),
                                         (1.3, 0.2, 5.0)])
def test_single_vertex_is_the_riccati_lqr_of_the_two_masses(k, m_1, m_2):
    res = robust_lq_gain(two_masses((k, k), m_1, m_2), Q5, 1.0)
    K_lqr, P_lqr = two_masses_lqr(k, m_1, m_2)
    # the margin 1e-5 of the solver's coordinates keeps it from being exact (crane: 1e-4)
    assert_allclose(res.K, K_lqr, rtol=0, atol=3e-4 * np.abs(K_lqr).max())
    assert_allclose(res.cost_bound, np.trace(P_lqr), rtol=2e-4)
    assert res.cost_bound >= np.trace(P_lqr) * (1 - 1e-6)
    assert res.info.status == "optimal" and res.info.worst_margin > 0


def test_single_vertex_is_the_riccati_lqr_of_the_crane_through_the_generic_system():
    params, l = CraneParameters(m_j=4.0, m_p=0.5, k_t=10.0), 0.5
    res = robust_lq_gain(crane_system(params, UncertaintyBox.frozen(l)), PAPER_Q_DIAG, 1.0)
    A, B, _, _ = augmented_state_space(params, (l, 0.0, 0.0))
    K_lqr, P_lqr, _ = control.lqr(A, B, np.diag(PAPER_Q_DIAG[:5]), 1.0)
    K_lqr = np.asarray(K_lqr).ravel()
    assert_allclose(res.K, K_lqr, rtol=0, atol=3e-4 * np.abs(K_lqr).max())
    assert_allclose(res.cost_bound, np.trace(P_lqr), rtol=2e-4)


def test_crane_through_the_generic_path_is_the_crane_call_bit_for_bit():
    params, box = CraneParameters(), UncertaintyBox()
    a = robust_lq_gain(params, box)
    b = robust_lq_gain(crane_system(params, box), PAPER_Q_DIAG, 1.0)
    assert a.K.tobytes() == b.K.tobytes() and a.cost_bound == b.cost_bound
    assert a.info.margins == b.info.margins


def test_crane_form_is_eq_28_at_every_vertex():
    params = CraneParameters(m_j=3.1, m_p=1.3, k_t=7.0, g=9.7)
    form = redundant_descriptor_form(crane_system(params))
    A_v, B_d, verts = form.vertex_matrices()
    for A, theta in zip(A_v, verts):
        E_d, A_d, B = descriptor_matrices(params, theta)
        assert np.array_equal(A, A_d) and np.array_equal(B_d, B) and np.array_equal(form.E_d, E_d)


def test_redundant_parameter_with_zero_matrices_changes_nothing():
    plain = robust_lq_gain(two_masses((0.5, 2.0)), Q5, 1.0)
    padded = robust_lq_gain(two_masses((0.5, 2.0), extra=(-1.0, 3.0)), Q5, 1.0)
    assert len(two_masses((0.5, 2.0), extra=(-1.0, 3.0)).vertices) == 4
    # the same LMIs, each imposed twice: equal to the solver's accuracy. The bound is the
    # objective (measured 1.2e-8 apart); K is not pinned by min trace Z on a robust box
    # (measured 2.7e-5 max|K| apart), tolerances about four times those
    assert_allclose(padded.cost_bound, plain.cost_bound, rtol=1e-6)
    assert_allclose(padded.K, plain.K, rtol=0, atol=1e-4 * np.abs(plain.K).max())


def test_robust_bound_bounds_every_frozen_cost_of_the_two_masses():
    system = two_masses((0.5, 2.0))
    res = robust_lq_gain(system, Q5, 1.0)
    grid = frozen_grid(system, res.K, Q5, 1.0, n_points=41)
    assert grid["stable"].all()
    # the bound trace Z >= trace X11^-1 >= the frozen cost of K >= the Riccati optimum
    assert (grid["actual_cost"] <= res.cost_bound * (1 + 1e-9)).all()
    assert (grid["lqr_cost"] <= grid["actual_cost"] * (1 + 1e-9)).all()
    # the Riccati optimum of the grid's ends is the single-vertex oracle
    assert_allclose(grid["lqr_cost"][[0, -1]],
                    [np.trace(two_masses_lqr(k)[1]) for k in (0.5, 2.0)], rtol=1e-9)


def test_no_descriptor_variable_when_nothing_depends_on_delta():
    # double integrator, no uncertainty: the form is the state space with integrator
    system = AffineDescriptorSystem(np.eye(2), [[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]],
                                    [[1.0, 0.0]], np.zeros((0, 2)))
    assert redundant_descriptor_form(system).n_desc == 3
    res = robust_lq_gain(system, [1.0, 2.0, 3.0], 0.5)
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    K, P, _ = control.lqr(A, [[0.0], [1.0], [0.0]], np.diag([1.0, 2.0, 3.0]), 0.5)
    assert_allclose(res.K, np.ravel(K), rtol=0, atol=3e-4 * np.abs(K).max())
    assert_allclose(res.cost_bound, np.trace(P), rtol=2e-4)


def test_input_matrix_depending_on_delta_gets_an_input_variable():
    # force gain b in [0.5, 1]: u_s joins the descriptor state, the input matrix stays constant
    system = AffineDescriptorSystem(np.eye(2), [[0.0, 1.0], [0.0, 0.0]],
                                    [[[0.0], [0.0]], [[0.0], [1.0]]], [[1.0, 0.0]], [(1.0, 1.0)])
    form = redundant_descriptor_form(system)
    assert form.n_desc == 2 + 1 + 1 + 1  # [x, v, z, v', u_s]
    assert form.B_d[:, 0].tolist() == [0.0, 0.0, 0.0, 0.0, 1.0]
    res = robust_lq_gain(system, [1.0, 1.0, 1.0], 1.0)
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    K, P, _ = control.lqr(A, [[0.0], [1.0], [0.0]], np.eye(3), 1.0)
    assert_allclose(res.cost_bound, np.trace(P), rtol=2e-4)


def test_common_P_of_one_matrix_is_the_lyapunov_solution():
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-6.0, -11.0, -6.0]])
    res = common_lyapunov_P(A)
    assert_allclose(res.P, scipy.linalg.solve_continuous_lyapunov(A.T, -np.eye(3)), rtol=1e-5)
    assert res.p_margin > 0


def test_theorem2_closed_form_certificate_is_feasible():
    A_m = np.array([[0.0, 1.0], [-2.0, -3.0]])
    P = scipy.linalg.solve_continuous_lyapunov(A_m.T, -np.eye(2))
    res = theorem2_lmi([A_m, 1.5 * A_m], [[0.0], [1.0]], P, [(-1.0, 1.0), (0.0, 0.0)],
                       gamma_s=10.0, sigma=0.1)
    assert res.margin > 0 and res.vertices.shape == (4, 3)
    assert res.info["solver_t"] >= res.closed_form_margin * (1 - 1e-6)


def test_step_response_settles_at_the_reference():
    system = two_masses((1.0, 1.0))
    K, _ = two_masses_lqr(1.0)
    t, y = step_response(system, K, [1.0], 60.0)
    assert t[0] == 0.0 and y[0] == 0.0 and abs(y[-1] - 1.0) < 1e-3


@pytest.mark.parametrize("kwargs, message", [
    (dict(A=[np.zeros((4, 4))] * 3), r"A must be affine in the 1 parameter\(s\)"),
    (dict(B=np.zeros((4, 2))), r"B matrices must have shape \(4, 1\)"),
    (dict(C=np.zeros((1, 3))), r"C matrices must have shape \(1, 4\)"),
    (dict(bounds=[(2.0, 0.5)]), r"bounds\[0\] is reversed"),
    (dict(bounds=[(0.5, np.inf)]), r"bounds\[0\]\[1\] must be finite"),
    (dict(E=[np.diag([1.0, 1.0, 1.0, 0.0]), np.diag([0.0, 0.0, 0.0, 1.0])], bounds=[(0.0, 1.0)]),
     r"E: E\(delta\) is singular at the vertex \(delta1=0\)"),
    (dict(A=[np.zeros((4, 4)), np.full((4, 4), np.nan)]), r"A\[1\] must be finite"),
])
def test_bad_input_is_refused_naming_the_argument(kwargs, message):
    base = dict(E=np.eye(4), A=[np.zeros((4, 4)), np.eye(4)], B=np.zeros((4, 1)),
                C=np.zeros((1, 4)), bounds=[(0.5, 2.0)])
    with pytest.raises(ValueError, match=message):
        AffineDescriptorSystem(**{**base, **kwargs})


def test_weights_and_box_arguments_are_checked_before_any_solve():
    system = two_masses((0.5, 2.0))
    with pytest.raises(ValueError, match="Q_diag must have exactly 7 values"):
        robust_lq_gain(system, np.ones(6), 1.0)
    with pytest.raises(ValueError, match="R must be > 0"):
        robust_lq_gain(system, Q5, -1.0)
    with pytest.raises(ValueError, match="box: a descriptor system carries its own box"):
        robust_lq_gain(system, UncertaintyBox(), Q5)
    with pytest.raises(ValueError, match="Q_diag is required"):
        robust_lq_gain(system)


def test_docstring_examples_of_the_public_entry_points_run():
    import doctest

    from jibcrane_core.mathematics import descriptor, lyapunov, scheduled, theorem1, theorem2
    from jibcrane_core.mathematics.simulate import run
    for module in (descriptor, theorem1, lyapunov, theorem2, scheduled, run):
        result = doctest.testmod(module)
        assert result.attempted > 0 and result.failed == 0, module.__name__


def test_eq15_and_theorem2_refuse_bad_matrices_naming_the_argument():
    A = np.array([[0.0, 1.0], [-2.0, -3.0]])
    with pytest.raises(ValueError, match=r"A_list\[1\] is not Hurwitz"):
        common_lyapunov_P([A, -A])
    with pytest.raises(ValueError, match="A_list must be one or more square matrices"):
        common_lyapunov_P(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="Q must be a symmetric positive-definite 2x2"):
        common_lyapunov_P(A, Q=-np.eye(2))
    P = np.eye(2)
    with pytest.raises(ValueError, match="A_m must be finite"):
        theorem2_lmi(np.full((2, 2), np.nan), [[0.0], [1.0]], P, [(-1.0, 1.0)])
    with pytest.raises(ValueError, match=r"B_s must be one \(2, 1\) matrix or one per A_m"):
        theorem2_lmi([A, A], np.zeros((3, 2, 1)), P, [(-1.0, 1.0)])
    with pytest.raises(ValueError, match=r"phi_bounds\[0\] is reversed"):
        theorem2_lmi(A, [[0.0], [1.0]], P, [(1.0, -1.0)])
    with pytest.raises(ValueError, match="P must be 2x2"):
        theorem2_lmi(A, [[0.0], [1.0]], np.eye(3), [(-1.0, 1.0)])
