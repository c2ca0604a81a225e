"""The simulator's actuator and sensor options (saturation, current loop, sampled-data
controller with zero-order hold, measurement noise, quantization) against closed forms
(:mod:`jibcrane_core.mathematics.sampled`), invariances and limits.
"""

from pathlib import Path

import control
import numpy as np
import pytest
import scipy.stats
from numpy.testing import assert_allclose

from jibcrane_core.mathematics.model import CraneParameters, augmented_state_space
from jibcrane_core.mathematics.sampled import (
    largest_stable_sample_time, sampled_loop_matrices, sampled_spectral_radius,
)
from jibcrane_core.mathematics.simulate import (
    CHANNELS, GainSchedule, HoistProfile, Scenario, mrac_setup, simulate, simulate_batch,
)
from jibcrane_core.mathematics.simulate.rhs import eval_measure, eval_normal

# Four 12 s runs with every option off (stick-slip LQ + MRAC, no friction + MRAC, a scheduled
# gain with stick-slip, tanh with saturation; the friction runs below the first break of f_c,
# whose crossings are events since), channels without "i_loop", stored in
# tests/data/reference_runs.npz (every tenth sample; tests/data/reference_runs.py). Fixed-step
# RK4 at h = 1 ms: the simulator's runs before the actuator and sensor options existed (an
# independent route; the script checked that this machine reproduced them bit for bit).
# Default (Dormand-Prince 5(4)) integration: computed with every option off (a pin).
REFERENCE_RUNS = Path(__file__).resolve().parent / "data" / "reference_runs.npz"
REFERENCE_EVERY = 10  # every tenth sample (0.1 s)
#: Tolerance relative to the largest magnitude of each run's channel. The runs depend on the
#: machine through the LQR gain (LAPACK): with OPENBLAS_CORETYPE unset, Haswell and Prescott
#: on an AVX-512 x86-64, RK4 differs by up to 1.4e-10 (u_ad; W1 8e-11, the plant 4e-13) and
#: the error-controlled driver, whose steps follow the error estimate, by up to 2.1e-6 (u;
#: the plant 6e-7); with NUMBA_CPU_NAME=generic not at all. The tolerances leave a factor of
#: 50 to 70; a saturation, hold or current loop left on changes u by 1e-3 of its range or more.
OPTIONS_OFF_RTOL = {"rk4": 1e-8, "default": 1e-4}


@pytest.fixture(scope="module")
def plant():
    return CraneParameters()


def lqr_gain(plant):
    A, B, _, _ = augmented_state_space(plant, (0.4, 0.0, 0.0))
    return control.lqr(A, B, np.diag([2000.0, 500.0, 100.0, 100.0, 100.0]), 1.0)[0][0]


def paper_mrac(plant, K):
    return mrac_setup(plant, K, np.diag([4.0, 2.0, 1.0, 0.5]), 5.5, 5e-5, error_model="paper")


@pytest.fixture(scope="module")
def K(plant):
    return lqr_gain(plant)


@pytest.fixture(scope="module")
def mrac(plant, K):
    return paper_mrac(plant, K)


def options_off_scenarios(K, mrac, **options):
    """The four reference runs' scenarios, with ``options`` (default: none)."""
    sched = GainSchedule.from_function(lambda l: K * (1 + 0.2 * (l - 0.1)), (0.1, 0.7), 33)
    return [Scenario(K, r=0.15, friction="stick-slip", mrac=mrac, **options),
            Scenario(K, r=0.5, friction="none", mrac=mrac, **options),
            Scenario(K, r=0.15, friction="stick-slip", schedule=sched, **options),
            Scenario(K, r=0.15, friction="tanh", plant="linear", **{"i_max": 0.1, **options})]


DRIVERS = {"rk4": {"h": 1e-3}, "default": {}}


def run_options_off(plant, K=None, mrac=None, **options):
    """driver name -> the batch of :func:`options_off_scenarios` (12 s)."""
    K = lqr_gain(plant) if K is None else K
    mrac = paper_mrac(plant, K) if mrac is None else mrac
    return {how: simulate_batch(plant, options_off_scenarios(K, mrac, **options), 12.0, **kw)
            for how, kw in DRIVERS.items()}


def test_options_off_leave_the_continuous_law(plant, K, mrac):
    stored = np.load(REFERENCE_RUNS)
    keep = [CHANNELS.index(c) for c in stored["channels"]]
    runs = run_options_off(plant, K, mrac)
    for how, batch in runs.items():
        assert np.all(batch.channel("i_loop") == 0.0)
        got, want = batch.data[:, keep, ::REFERENCE_EVERY], stored[f"options_off_{how}"]
        assert got.shape == want.shape, how
        scale = np.abs(want).max(axis=-1, keepdims=True)
        worst = (np.abs(got - want) / np.where(scale > 0, scale, 1.0)).max(axis=(0, 2))
        assert worst.max() <= OPTIONS_OFF_RTOL[how], (how, dict(zip(stored["channels"], worst)))
    # in one process, bit for bit: the options given their neutral values (no noise, no
    # quantization, a noise seed; the tanh run's own saturation kept) change nothing
    neutral = run_options_off(plant, K, mrac, noise_std=(0.0, 0.0), quantization=(0.0, 0.0),
                              noise_seed=7)
    for how, batch in runs.items():
        assert np.array_equal(neutral[how].data, batch.data), how


def test_zero_noise_is_the_noiseless_sampled_run_bit_for_bit(plant, K, mrac):
    base = dict(r=0.5, friction="stick-slip", mrac=mrac, sample_time=1e-3)
    runs = simulate_batch(plant, [
        Scenario(K, **base),
        Scenario(K, **base, noise_std=(0.0, 0.0), quantization=(0.0, 0.0), noise_seed=7),
        Scenario(K, **base, noise_std=(1e-5, 1e-4), noise_seed=7),
    ], 10.0)
    assert np.array_equal(runs.data[0], runs.data[1])
    assert not np.array_equal(runs.data[0], runs.data[2])


def test_noise_depends_on_the_seed_only(plant, K):
    sc = [Scenario(K, r=0.5, sample_time=2e-3, noise_std=(2e-5, 2e-4), noise_seed=s)
          for s in (3, 4, 3)]
    parallel = simulate_batch(plant, sc, 6.0)
    serial = simulate_batch(plant, sc, 6.0, n_threads=1)
    assert np.array_equal(parallel.data, serial.data)
    assert np.array_equal(parallel.data[0], parallel.data[2])
    assert not np.array_equal(parallel.data[0], parallel.data[1])


def test_the_noise_generator_is_standard_normal_and_white():
    n = 200_000
    k = np.arange(n, dtype=np.int64)
    x0, x1 = np.empty(n), np.empty(n)
    eval_normal(11, k, 0, x0)
    eval_normal(11, k, 1, x1)
    for x in (x0, x1):
        assert abs(x.mean()) < 5 / np.sqrt(n)
        assert abs(x.std() - 1.0) < 0.01
        assert abs(np.corrcoef(x[:-1], x[1:])[0, 1]) < 0.01  # white
        assert scipy.stats.kstest(x, "norm").pvalue > 1e-3
    assert abs(np.corrcoef(x0, x1)[0, 1]) < 0.01  # the two sensors are independent


def test_quantization_rounds_to_the_nearest_step():
    values = np.linspace(-0.01, 0.01, 1001)
    step = 1.5e-3
    out = np.empty_like(values)
    eval_measure(values, 0.0, step, 0, 0, out)
    assert_allclose(out / step, np.round(out / step), atol=1e-9)
    assert np.abs(out - values).max() <= 0.5 * step * (1 + 1e-12)
    eval_measure(values, 0.0, 0.0, 0, 0, out)
    assert np.array_equal(out, values)


@pytest.mark.parametrize("bandwidth", [None, 2000.0])
def test_sampled_loop_equals_its_discrete_closed_form(plant, K, bandwidth):
    """Linear plant, constant rope, no friction: the run at the sample instants is
    ``zeta_{k+1} = M zeta_k + N r`` of :func:`sampled_loop_matrices` (exact hold)."""
    T, l, r = 2e-3, 0.4, 0.3
    x0 = np.array([0.05, 0.02, 0.0, 0.0, 0.01])
    sc = Scenario(K, r=r, plant="linear", friction="none", profile=HoistProfile.constant(l),
                  x0=x0, sample_time=T, current_bandwidth=bandwidth)
    res = simulate(plant, sc, 3.0, dt_out=T, rtol=1e-10, atol=1e-12)
    M, N = sampled_loop_matrices(plant, K, l, T, bandwidth)
    n_w = 4 if bandwidth is None else 5
    zeta = np.concatenate([x0[:4], [0.0] * (n_w - 4), [x0[4]], x0[:2]])
    names = ["xi", "gamma", "xi_d", "gamma_d"] + (["i_loop"] if bandwidth else []) + ["z"]
    sim_states = np.stack([res[c] for c in names])
    pred = [zeta[:n_w + 1]]
    for _ in range(len(res.t) - 1):
        zeta = M @ zeta + N * r
        pred.append(zeta[:n_w + 1])
    pred = np.array(pred).T
    scale = np.abs(pred).max(axis=1, keepdims=True)
    assert np.abs(sim_states - pred).max() / scale.min() < 1e-7


def test_spectral_radius_decides_the_sampled_run(plant, K):
    """The LQR gain's fast pole (-449 1/s) needs a short sample time: the closed form's
    radius crosses 1 between 3 and 5 ms, and the simulated run follows it."""
    l = 0.4
    radius = {T: sampled_spectral_radius(plant, K, [l], T) for T in (1e-3, 3e-3, 5e-3, 1e-2)}
    assert radius[3e-3] < 1.0 < radius[5e-3]
    for T, rho in radius.items():
        sc = Scenario(K, r=0.0, plant="linear", friction="none",
                      profile=HoistProfile.constant(l), x0=[0.05, 0.02, 0, 0, 0],
                      sample_time=T)
        res = simulate_batch(plant, [sc], 20.0, dt_out=0.01, x_limit=10.0)
        final = abs(res.channel("xi")[0, -1])
        if rho < 1.0:
            assert res.ok[0] and final < 0.05 * 0.05
        else:
            assert not res.ok[0] or final > 0.05


def test_sampled_law_converges_to_the_continuous_law(plant, K, mrac):
    """With MRAC on the nonlinear plant and a moving rope, the sampled run approaches the
    continuous one at first order in the sample time (backward differences, hold)."""
    base = dict(r=0.5, friction="none", mrac=mrac)
    cont = simulate(plant, Scenario(K, **base), 8.0, rtol=1e-9, atol=1e-11)
    channels = ("xi", "gamma", "W1", "W3")
    err = []
    for T in (2e-3, 1e-3, 5e-4):
        res = simulate(plant, Scenario(K, **base, sample_time=T), 8.0, rtol=1e-9, atol=1e-11)
        err.append([np.abs(res[c] - cont[c]).max() / np.abs(cont[c]).max() for c in channels])
    err = np.array(err)
    ratios = err[:-1] / err[1:]
    assert np.all((ratios > 1.8) & (ratios < 2.2)), (err, ratios)
    # at 0.5 ms: the plant within 1e-3 relative; W1 (which integrates the small error e) 0.11
    assert err[-1, :2].max() < 1e-3 and err[-1].max() < 0.15


@pytest.mark.parametrize("friction, sensors, tolerance", [
    ("none", {"noise_std": (1e-5, 1e-4), "quantization": (1e-5, 1e-4)}, 1e-6),
    ("stick-slip", {"noise_std": (1e-5, 1e-4)}, 1e-3)])
def test_both_drivers_run_the_same_sampled_law(plant, K, mrac, friction, sensors, tolerance):
    """RK4 at h = 0.1 ms and the error-controlled driver agree on the sampled loop. (With
    stick-slip and quantization they need not: a state difference of 1e-9 may flip one
    quantization level, which the backward difference turns into a jump of K q / T_s.)"""
    sc = Scenario(K, r=0.5, mrac=mrac, friction=friction, sample_time=2e-3,
                  current_bandwidth=500.0, noise_seed=5, **sensors)
    fixed = simulate(plant, sc, 6.0, h=1e-4)
    adaptive = simulate(plant, sc, 6.0, rtol=1e-9, atol=1e-11)
    for c in ("xi", "gamma", "u", "W1"):
        assert_allclose(fixed[c], adaptive[c], rtol=0,
                        atol=tolerance * np.abs(adaptive[c]).max())


@pytest.mark.parametrize("options", [
    {}, {"current_bandwidth": 300.0}, {"sample_time": 2e-3, "current_bandwidth": 300.0,
                                       "noise_std": (1e-4, 1e-3)}])
def test_saturation_is_never_exceeded(plant, K, options):
    i_max = 0.05
    free = simulate(plant, Scenario(K, r=0.5, **options), 10.0)
    assert np.abs(free["u"]).max() > 2 * i_max  # the limit is active
    res = simulate(plant, Scenario(K, r=0.5, i_max=i_max, **options), 10.0)
    assert np.abs(res["u"]).max() <= i_max * (1 + 1e-9)


def test_current_loop_lags_the_command_at_its_bandwidth(plant, K):
    """Without friction and at a fixed rope the loop with a fast current loop approaches the
    loop without one (first order in 1 / bandwidth)."""
    base = dict(r=0.5, friction="none", profile=HoistProfile.constant(0.4))
    ideal = simulate(plant, Scenario(K, **base), 6.0, rtol=1e-9, atol=1e-11)
    err = [np.abs(simulate(plant, Scenario(K, **base, current_bandwidth=w), 6.0, rtol=1e-9,
                           atol=1e-11)["xi"] - ideal["xi"]).max() for w in (500.0, 1000.0)]
    assert 1.7 < err[0] / err[1] < 2.3


@pytest.mark.parametrize("kwargs, name", [
    ({"noise_std": (-1e-5, 0.0), "sample_time": 1e-3}, "noise_std"),
    ({"quantization": (0.0, -1e-3), "sample_time": 1e-3}, "quantization"),
    ({"noise_std": (1e-5, 0.0)}, "noise_std"),
    ({"quantization": (1e-5, 0.0)}, "quantization"),
    ({"i_max": 0.0}, "i_max"),
    ({"current_bandwidth": -5.0}, "current_bandwidth"),
    ({"sample_time": 0.0}, "sample_time"),
    ({"noise_seed": 1.5}, "noise_seed"),
])
def test_bad_options_are_refused_by_name(K, kwargs, name):
    with pytest.raises(ValueError, match=name):
        Scenario(K, **kwargs)


def test_sample_time_must_be_a_multiple_of_the_step(plant, K):
    with pytest.raises(ValueError, match="sample_time"):
        simulate(plant, Scenario(K, sample_time=1.5e-3), 1.0, h=1e-3)


def test_largest_stable_sample_time_is_where_the_radius_crosses_one(plant, K):
    T = largest_stable_sample_time(plant, K, [0.1, 0.4, 0.7])
    assert sampled_spectral_radius(plant, K, [0.1, 0.4, 0.7], T) < 1.0
    assert sampled_spectral_radius(plant, K, [0.1, 0.4, 0.7], T * 1.002) > 1.0
    # a slower current loop costs stability margin: a shorter sample time
    assert largest_stable_sample_time(plant, K, [0.4], current_bandwidth=300.0) < T
