"""Actual LQ cost of a state feedback (jibcrane_core.mathematics.closed_loop): the frozen cost
against control.lqr's Riccati solution and a simulated integral, the cost along the rope
sweep against the frozen cost (frozen box) and against the simulated response."""

import control
import numpy as np
import pytest
import scipy.integrate
from numpy.testing import assert_allclose

from jibcrane_core.mathematics import closed_loop as cl, lq, printed, theorem1
from jibcrane_core.mathematics.model import CraneParameters, UncertaintyBox
from jibcrane_core.mathematics.simulate import GainSchedule

PLANTS = [(CraneParameters(), (0.1, 0.0, 0.0), printed.PAPER_Q_DIAG, 1.0),
          (CraneParameters(), (0.55, 0.2, -1.0), printed.PAPER_Q_DIAG, 1.0),
          (CraneParameters(5.0, 2.0, 40.0), (0.4, 0.0, 0.0),
           (10.0, 50.0, 1.0, 1.0, 30.0, 3.0, 2.0), 0.2)]


@pytest.fixture(scope="module")
def th1():
    return theorem1.robust_lq_gain(CraneParameters(), UncertaintyBox())


@pytest.mark.parametrize("params, theta, q, R", PLANTS)
def test_frozen_cost_of_the_lqr_gain_is_trace_of_control_lqr_riccati_P(params, theta, q, R):
    """For the Riccati gain, the Lyapunov cost of the closed loop is the Riccati ``P``."""
    A, B, Qr, Rr, Nr = lq.reduced_lq_weights(params, theta, q, R)
    K, P, _ = control.lqr(A, B, Qr, Rr, Nr)
    assert_allclose(cl.frozen_lq_cost(params, theta, np.ravel(K), q, R), np.trace(P),
                    rtol=1e-8)
    # any other gain costs more (the Riccati gain is optimal at a frozen point)
    assert cl.frozen_lq_cost(params, theta, 1.05 * np.ravel(K), q, R) > np.trace(P)


def _simulated_cost(params, theta, K, q, R, t_end=80.0):
    """E[J] for x~(0) ~ N(0, I): the integral of x^T Q x + 2 x^T N u + u^T R u from e_1..e_5."""
    A, B, Qr, Rr, Nr = lq.reduced_lq_weights(params, theta, q, R)
    A_cl = A - B @ K[None, :]

    def rhs(t, y):
        x = y[:5]
        u = -K @ x
        return np.concatenate([A_cl @ x, [x @ Qr @ x + 2 * x @ Nr[:, 0] * u + Rr[0, 0] * u * u]])

    return sum(scipy.integrate.solve_ivp(rhs, (0, t_end), np.r_[np.eye(5)[i], 0.0],
                                         method="Radau", rtol=1e-10, atol=1e-12).y[5, -1]
               for i in range(5))


@pytest.mark.slow  # about 20 s (ten Radau runs at rtol 1e-10 over 80 s)
def test_frozen_cost_of_theorem1_gain_equals_the_simulated_integral(th1):
    params = CraneParameters()
    for theta in [(0.1, 0.0, 0.0), (0.7, 0.0, 0.0)]:
        # slowest pole about -0.28 1/s: after 80 s the rest is below 1e-17 of the cost
        assert_allclose(cl.frozen_lq_cost(params, theta, th1.K),
                        _simulated_cost(params, theta, th1.K, printed.PAPER_Q_DIAG, 1.0),
                        rtol=1e-6)


def test_unstable_loop_has_infinite_cost():
    assert cl.frozen_lq_cost(CraneParameters(), (0.4, 0.0, 0.0), np.zeros(5)) == np.inf


def test_swept_cost_on_a_frozen_box_is_the_frozen_cost(th1):
    """With l' = 0 the sweep stays at l_min: the LTV cost is the frozen Lyapunov cost."""
    params = CraneParameters()
    box = UncertaintyBox((0.3, 0.7), (0.0, 0.0), (0.0, 0.0))
    gain = lambda l: th1.K * (1.0 + 0.2 * l)  # a callable gain
    J_T, Phi_T, l_T = cl.ltv_lq_cost(params, gain, box, t_final=60.0)
    assert l_T == 0.3
    assert np.abs(Phi_T).max() < 1e-5
    # Radau at rtol 1e-6 on the transition matrix
    assert_allclose(J_T, cl.frozen_lq_cost(params, (0.3, 0.0, 0.0), gain(0.3)), rtol=1e-5)


@pytest.mark.slow  # about 17 s (five LTV runs and the weights at 4001 instants)
def test_swept_cost_equals_the_integral_along_the_simulated_response(th1):
    """Independent route: ltv_closed_loop_response from each unit state and the trapezoid
    rule on x^T Q_K(t) x with the weights rebuilt at theta(t)."""
    params, box, T = CraneParameters(), UncertaintyBox(), 4.0
    J_T, _, _ = cl.ltv_lq_cost(params, th1.K, box, t_final=T)
    total = 0.0
    for i in range(5):
        t, x = cl.ltv_closed_loop_response(params, th1.K, box, np.eye(5)[i], T, n_out=4001)
        l, ld, ldd = cl.rope_sweep_profile(box, t)
        w = []
        for k in range(len(t)):
            _, _, Qr, Rr, Nr = lq.reduced_lq_weights(params, (l[k], ld[k], ldd[k]),
                                                      printed.PAPER_Q_DIAG, 1.0)
            u = -th1.K @ x[k]
            w.append(x[k] @ Qr @ x[k] + 2 * x[k] @ Nr[:, 0] * u + Rr[0, 0] * u * u)
        total += np.trapezoid(w, t)
    # trapezoid on 1 ms samples (fastest pole about -30 1/s) and the two integrators' tolerances
    assert_allclose(J_T, total, rtol=2e-3)


def test_bad_horizon_is_refused():
    with pytest.raises(ValueError, match="t_final must be > 0"):
        cl.ltv_lq_cost(CraneParameters(), np.ones(5), UncertaintyBox(), t_final=0.0)


def _per_length(params, K, ls):
    """The frozen check length by length: one closed loop and one eigenvalue call each."""
    re = [np.linalg.eigvals(cl.closed_loop_matrix(params, (l, 0.0, 0.0),
                                                  K(l) if callable(K) else K)).real.max()
          for l in ls]
    i = int(np.argmax(re))
    return bool(re[i] < 0.0), float(re[i]), float(ls[i])


def test_stacked_frozen_check_is_the_per_length_loop_bit_for_bit(th1, rng):
    """:func:`frozen_loop_is_hurwitz` (one stack, one eigenvalue call) and
    :func:`frozen_loops_are_hurwitz` (many sets at once) give exactly the per-length loop's
    verdict, worst real part and length, for constant, unstable and scheduled gains."""
    K0 = np.asarray(th1.K, dtype=float)
    schedule = GainSchedule.from_function(lambda l: K0 * (1.0 + 0.8 * l), (0.1, 0.7), n=17)
    cases = 0
    for params in [p[0] for p in PLANTS]:
        for trial in range(6):
            K = K0 * rng.uniform(0.5, 1.5, 5) if trial else K0
            ls = np.linspace(rng.uniform(0.05, 0.3), rng.uniform(0.3, 1.2), 7)
            flip = lambda l, K=K: K if l < 0.5 else -K  # noqa: E731
            for gain in (K, -K, flip, schedule):
                want = _per_length(params, gain, ls)
                got = cl.frozen_loop_is_hurwitz(params, gain, ls)
                assert got == want and tuple(map(type, got)) == (bool, float, float)
                cases += 1
        sets = np.array([np.linspace(0.1, e, 7) for e in rng.uniform(0.2, 0.7, 12)])
        gains = K0 * rng.uniform(0.2, 2.0, (12, 5))
        stable, worst, l_worst = cl.frozen_loops_are_hurwitz(params, gains, sets)
        for j in range(12):
            assert (stable[j], worst[j], l_worst[j]) == _per_length(params, gains[j], sets[j])
    assert cases == 72
    with pytest.raises(ValueError, match=r"^K\[1, 2\] must be finite"):
        cl.closed_loop_matrix(CraneParameters(), np.full((2, 3), 0.3),
                              np.array([K0, np.r_[K0[:2], np.nan, K0[3:]]]))
    with pytest.raises(ValueError, match=r"^l must be > 0"):
        cl.frozen_loops_are_hurwitz(CraneParameters(), K0, [[0.2, 0.0]])
    with pytest.raises(ValueError, match="one gain per set"):
        cl.frozen_loops_are_hurwitz(CraneParameters(), np.stack([K0] * 3), sets[:2])
