"""The disturbance observer and the Coulomb feed-forward (:mod:`jibcrane_core.mathematics.
disturbance_observer`) in the simulator, against closed forms and invariances."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from jibcrane_core.mathematics import disturbance_observer as dob
from jibcrane_core.mathematics.friction import FrictionParameters
from jibcrane_core.mathematics.model import CraneParameters
from jibcrane_core.mathematics.printed import PAPER_K
from jibcrane_core.mathematics.simulate import HoistProfile, Scenario, simulate, simulate_batch
from jibcrane_core.mathematics.simulate.layout import N_STATE

from .kernel_probe import closed_loop_rhs

#: One Coulomb level on every segment and no viscous or static part: while the trolley slides
#: forward, the friction is the constant force F_n = 3 N, so d = -F_n = -3 N (linear plant).
CONSTANT_COULOMB = FrictionParameters(f_v=0.0, f_s=0.0, f_c_levels=(3.0, 3.0, 3.0))
SLIDING_START = np.array([0.0, 0.0, 0.3, 0.0, 0.0])


@pytest.fixture(scope="module")
def params():
    return CraneParameters()


@pytest.fixture(scope="module")
def K():
    return np.asarray(PAPER_K, dtype=float)


def _sliding(K, **options):
    return Scenario(K, r=0.5, plant="linear", friction="stick-slip",
                    friction_params=CONSTANT_COULOMB, profile=HoistProfile.constant(0.4),
                    x0=SLIDING_START, **options)


@pytest.mark.parametrize("how, tolerance", [({"h": 1e-4}, 1e-9), ({}, 1e-5)])
def test_continuous_observer_has_the_first_order_step_response(params, K, how, tolerance):
    """A constant d = -3 N (the trolley slides forward all along): d^(t) = d (1 - e^(-w t))
    whatever the loop does, to the integration's accuracy."""
    omega = 15.0
    res = simulate(params, _sliding(K, dob_bandwidth=omega), 0.6, dt_out=1e-3, **how)
    assert np.all(res["mode"] == 1) and res["xi_d"].min() > 0.0  # d is constant
    assert_allclose(res["d_hat"], dob.observer_step_response(-3.0, omega, res.t), rtol=0,
                    atol=tolerance * 3.0)


def test_sampled_observer_has_the_discrete_step_response(params, K):
    """Sampled at T = 1 ms on noiseless measurements: d^_k = d (1 - a^(k-1)), a = e^(-w T),
    up to the gamma term's O(T^2) (a relative 1e-4 here)."""
    omega, T = 15.0, 1e-3
    res = simulate(params, _sliding(K, dob_bandwidth=omega, sample_time=T), 0.6, dt_out=T,
                   h=1e-4)
    assert np.all(res["mode"] == 1)
    k = np.arange(len(res.t))
    assert_allclose(res["d_hat"], dob.sampled_step_response(-3.0, omega, T, k), rtol=0,
                    atol=1e-4 * 3.0)
    # ... and it is the continuous response one sample late
    assert_allclose(res["d_hat"][1:], dob.observer_step_response(-3.0, omega, res.t[1:] - T),
                    rtol=0, atol=1e-4 * 3.0)


def test_the_observer_of_an_exact_model_without_disturbance_changes_nothing(params, K):
    """Linear plant of eq. (25), no friction, a moving rope: there is nothing to estimate
    (d = 0 at every (l, l', l'')), so the run with the observer is the run without it."""
    base = dict(r=0.5, plant="linear", friction="none")
    runs = simulate_batch(params, [Scenario(K, **base), Scenario(K, dob_bandwidth=30.0, **base)],
                          12.0, rtol=1e-10, atol=1e-12)
    for c in ("xi", "gamma", "u", "z"):
        scale = np.abs(runs.channel(c)[0]).max()
        assert np.abs(runs.channel(c)[1] - runs.channel(c)[0]).max() < 1e-7 * scale, c
    assert np.abs(runs.channel("d_hat")[1]).max() < 1e-7 * 25.0 * np.abs(runs.channel("u")).max()


@pytest.mark.parametrize("options", [{}, {"sample_time": 1e-3, "noise_std": (1e-5, 1e-4),
                                          "i_max": 0.3, "current_bandwidth": 300.0}])
def test_compensation_off_is_the_theorem1_run_bit_for_bit(params, K, options):
    """Every way of saying "no compensation" runs the Theorem 1 path unchanged, in one batch:
    the default Scenario, both options given as None, and a feed-forward level of 0."""
    runs = simulate_batch(params, [
        Scenario(K, r=0.5, **options),
        Scenario(K, r=0.5, dob_bandwidth=None, coulomb_ff_level=None, **options),
        Scenario(K, r=0.5, coulomb_ff_level=0.0, **options)], 10.0)
    assert np.array_equal(runs.data[0], runs.data[1])
    assert np.array_equal(runs.data[0], runs.data[2])
    assert not runs.channel("d_hat").any() and not runs.channel("dob_state").any()
    with_dob = simulate_batch(params, [Scenario(K, r=0.5, dob_bandwidth=20.0, **options)], 10.0)
    assert not np.array_equal(with_dob.data[0], runs.data[0])


def test_compensation_enters_the_command_with_its_sign(params, K):
    """At one state: the observer subtracts d^ / k_t, the feed-forward adds f^_c sgn(xi') / k_t
    (the sliding mode's sign; none while stuck)."""
    rng = np.random.default_rng(3)
    s = rng.normal(size=N_STATE) * 0.1
    s[2] = 0.2
    s[14] = 0.0
    _, off = closed_loop_rhs(params, Scenario(K, friction="stick-slip"), 1.0, s, mode=1)
    omega = 12.0
    _, on = closed_loop_rhs(params, Scenario(K, friction="stick-slip", dob_bandwidth=omega),
                            1.0, s, mode=1)
    d_hat = s[15] + omega * params.trolley_mass * s[2]
    assert on["d_hat"] == pytest.approx(d_hat, rel=1e-14)
    assert on["u"] - off["u"] == pytest.approx(-d_hat / params.k_t, rel=1e-12)
    ff = Scenario(K, friction="stick-slip", coulomb_ff_level=3.2)
    for mode, sign in ((1, 1.0), (-1, -1.0), (0, 0.0)):
        _, base = closed_loop_rhs(params, Scenario(K, friction="stick-slip"), 1.0, s, mode=mode)
        _, with_ff = closed_loop_rhs(params, ff, 1.0, s, mode=mode)
        assert with_ff["u"] - base["u"] == pytest.approx(sign * 3.2 / params.k_t, abs=1e-15)


def test_observer_rate_is_the_momentum_balance(params):
    """eta' + omega M xi'' = omega (d - d^): the realisation without xi'' is the filter."""
    rng = np.random.default_rng(0)
    M, k_t, m_p, g = params.trolley_mass, params.k_t, params.m_p, params.g
    for _ in range(20):
        eta, gam, xid, cur, ldd, xidd, omega = rng.normal(size=7)
        omega = abs(omega) + 0.1
        d = M * xidd - k_t * cur - m_p * (ldd - g) * gam  # the lumped force of eq. (25)'s sum
        d_hat = dob.observer_estimate(eta, omega, M, xid)
        rate = dob.observer_rate(eta, omega, M, k_t, m_p, g, ldd, gam, xid, cur) \
            + omega * M * xidd
        assert rate == pytest.approx(omega * (d - d_hat), rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("value", [0.0, -5.0, math.nan, math.inf, "fast"])
def test_bad_bandwidth_is_refused_by_name(K, value):
    with pytest.raises(ValueError, match="dob_bandwidth"):
        Scenario(K, dob_bandwidth=value)


@pytest.mark.parametrize("value", [-0.1, math.nan, "3.2 N"])
def test_bad_feedforward_level_is_refused_by_name(K, value):
    with pytest.raises(ValueError, match="coulomb_ff_level"):
        Scenario(K, coulomb_ff_level=value)


# ------------------------------------------------------------------ the frozen loops

def test_frozen_loop_is_theorem1_and_the_observer_pole(params, K):
    """Without current loop or viscous friction the estimation error decouples (e' = -w e): the
    eigenvalues are those of A - B K and -w, at any (l, l', l'')."""
    from jibcrane_core.mathematics.closed_loop import closed_loop_matrix
    omega = 17.0
    for theta in ((0.1, 0.0, 0.0), (0.7, 0.26, -2.0), (0.4, -0.2, 1.5)):
        got = np.sort_complex(np.linalg.eigvals(dob.frozen_dob_loop_matrix(params, K, theta,
                                                                           omega)))
        want = np.sort_complex(np.concatenate([
            np.linalg.eigvals(closed_loop_matrix(params, theta, K)), [-omega]]))
        assert_allclose(got, want, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("current_bandwidth, f_v", [(None, 6.2), (400.0, 6.2), (400.0, 0.0)])
def test_frozen_loop_matrix_is_the_simulated_linear_loop(params, K, current_bandwidth, f_v):
    """The assembled matrix against the simulator (an independent implementation): linear
    plant, fixed rope, viscous friction f_v only (tanh law with no Coulomb part), r = 0; the
    run is expm(A_cl t) w(0), w = [x~, (i), eta]."""
    import scipy.linalg
    l, omega = 0.35, 25.0
    x0 = np.array([0.05, 0.02, 0.1, 0.0, 0.01])
    fr = FrictionParameters(f_v=f_v, f_s=0.0, f_c_levels=(0.0, 0.0, 0.0))
    sc = Scenario(K, r=0.0, plant="linear", friction="tanh", friction_params=fr,
                  profile=HoistProfile.constant(l), x0=x0, dob_bandwidth=omega,
                  current_bandwidth=current_bandwidth)
    res = simulate(params, sc, 4.0, dt_out=0.05, rtol=1e-11, atol=1e-13)
    A_cl = dob.frozen_dob_loop_matrix(params, K, (l, 0.0, 0.0), omega, current_bandwidth, f_v)
    names = ["xi", "gamma", "xi_d", "gamma_d", "z"] + (["i_loop"] if current_bandwidth else []) \
        + ["dob_state"]
    w0 = np.stack([res[c][0] for c in names])
    pred = np.stack([scipy.linalg.expm(A_cl * t) @ w0 for t in res.t], axis=1)
    got = np.stack([res[c] for c in names])
    # agreement to about 1e-12 of the largest state (a 1 % error in f_v shows as 1e-3)
    assert np.abs(got - pred).max() < 1e-9 * np.abs(pred).max()


@pytest.mark.parametrize("current_bandwidth", [None, 2000.0])
def test_sampled_loop_with_the_observer_is_the_simulated_run(params, K, current_bandwidth):
    """The sampled loop's zeta_{k+1} = M zeta_k + N r with the observer against the simulated
    run at the sample instants (tight tolerances), from k = 2 (the simulator's observer starts
    there; zeta_2 is read off the run)."""
    from jibcrane_core.mathematics.sampled import sampled_loop_matrices
    T, l, r, omega = 4e-3, 0.4, 0.3, 30.0
    x0 = np.array([0.05, 0.02, 0.0, 0.0, 0.01])
    sc = Scenario(K, r=r, plant="linear", friction="none", profile=HoistProfile.constant(l),
                  x0=x0, sample_time=T, current_bandwidth=current_bandwidth,
                  dob_bandwidth=omega)
    res = simulate(params, sc, 3.0, dt_out=T, rtol=1e-11, atol=1e-13)
    M, N = sampled_loop_matrices(params, K, l, T, current_bandwidth, omega)
    xi, gam, z = res["xi"], res["gamma"], res["z"]

    def command(k):  # u_k = -K x^_k - d^_k / k_t (d^_0 = d^_1 = 0), backward differences
        v = 0.0 if k == 0 else (xi[k] - xi[k - 1]) / T
        w = 0.0 if k == 0 else (gam[k] - gam[k - 1]) / T
        return -K @ np.array([xi[k], gam[k], v, w, z[k]])

    plant = [res[c][2] for c in ("xi", "gamma", "xi_d", "gamma_d")]
    loop = [res["i_loop"][2]] if current_bandwidth else []
    zeta = np.array(plant + loop + [z[2], xi[1], gam[1], xi[0], command(1), command(0), 0.0])
    n_w = 4 + len(loop)
    pred = [np.concatenate([zeta[:n_w + 1], [zeta[-1]]])]
    for _ in range(len(res.t) - 3):
        zeta = M @ zeta + N * r
        pred.append(np.concatenate([zeta[:n_w + 1], [zeta[-1]]]))
    pred = np.array(pred).T  # rows: plant, (i), z, d^_{k-1}
    names = ["xi", "gamma", "xi_d", "gamma_d"] + (["i_loop"] if current_bandwidth else []) \
        + ["z"]
    got = np.stack([res[c][2:] for c in names])
    scale = np.abs(got).max(axis=1, keepdims=True)
    assert np.all(np.abs(got - pred[:-1]).max(axis=1) < 1e-7 * scale.max())
    d_hat = res["d_hat"][1:-1]  # d^_{k-1}
    assert np.abs(d_hat - pred[-1]).max() < 1e-7 * max(np.abs(d_hat).max(), 1e-3)


def test_largest_stable_sample_time_with_the_observer_brackets_radius_one(params, K):
    from jibcrane_core.mathematics.sampled import (largest_stable_sample_time,
                                                   sampled_spectral_radius)
    lengths = np.linspace(0.1, 0.7, 7)
    record = {}
    T = largest_stable_sample_time(params, K, lengths, 3000.0, dob_bandwidth=20.0,
                                   record=record)
    lo, hi = record["bracket"]
    assert lo == T and hi - lo <= 1e-3 * lo
    assert record["evaluations"] == record["grid_points"] + record["bisection_steps"]
    assert sampled_spectral_radius(params, K, lengths, lo, 3000.0, 20.0) < 1.0
    assert sampled_spectral_radius(params, K, lengths, hi, 3000.0, 20.0) >= 1.0
    with pytest.raises(ValueError, match="dob_bandwidth"):
        largest_stable_sample_time(params, K, lengths, dob_bandwidth=-1.0)


def test_a_wrong_observer_model_couples_the_loop_but_its_scale_does_not(params, K):
    """The compensation d^ / k_t is invariant when the observer's masses and k_t are scaled
    together (the eigenvalues stay); a wrong trolley mass alone moves them off Theorem 1's."""
    theta, omega = (0.5, 0.0, 0.0), 20.0
    exact = np.sort_complex(np.linalg.eigvals(dob.frozen_dob_loop_matrix(
        params, K, theta, omega, 500.0)))
    scaled = CraneParameters(3 * params.m_j, 3 * params.m_p, 3 * params.k_t, params.g)
    assert_allclose(np.sort_complex(np.linalg.eigvals(dob.frozen_dob_loop_matrix(
        params, K, theta, omega, 500.0, observer_params=scaled))), exact, rtol=1e-9, atol=1e-9)
    heavy = CraneParameters(params.m_j + 0.5, params.m_p, params.k_t, params.g)
    moved = np.sort_complex(np.linalg.eigvals(dob.frozen_dob_loop_matrix(
        params, K, theta, omega, 500.0, observer_params=heavy)))
    assert np.abs(moved - exact).max() > 1e-3
