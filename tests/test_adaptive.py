"""Error-controlled driver (:mod:`jibcrane_core.mathematics.simulate.adaptive`): accuracy
against refined fixed-step RK4, events not stepped over, stiff loops, argument checks."""

import control
import numpy as np
import pytest
import scipy.linalg
from numpy.testing import assert_allclose

from jibcrane_core.mathematics.model import CraneParameters, augmented_state_space
from jibcrane_core.mathematics.simulate import (
    DEFAULT_ATOL, DEFAULT_RTOL, METRIC_NAMES, HoistProfile, Scenario, integration, mrac_setup,
    simulate, simulate_batch,
)

Q5 = np.diag([2000.0, 500.0, 100.0, 100.0, 100.0])


def _gain(params, R=1.0):
    A, B, _, _ = augmented_state_space(params, (0.4, 0.0, 0.0))
    K = control.lqr(A, B, Q5, R)[0][0]
    return K, A, B


@pytest.fixture(scope="module")
def setup():
    params = CraneParameters()
    K, A, B = _gain(params)
    P = scipy.linalg.solve_continuous_lyapunov((A - B @ K[None]).T, -np.eye(5))
    return params, K, mrac_setup(params, K, P, error_model="augmented")


def test_default_run_matches_fixed_step_at_a_tenth_of_a_millisecond(setup):
    """Stick-slip, hoisting (corners off the sampling grid), MRAC at gamma_s = 55: every step
    metric within 1e-5 relative (the default's 1e-4 target, with a margin), the load position
    within 2e-6 m at every sample."""
    params, K, mrac = setup
    prof = HoistProfile(0.3, 0.62, 1.003, 5.4)
    for m in (None, mrac.with_rates(gamma_s=55.0, sigma=5e-5)):
        sc = Scenario(K, r=0.7, plant="nonlinear", friction="stick-slip", profile=prof, mrac=m)
        ref = simulate(params, sc, 12.0, h=1e-4)
        res = simulate(params, sc, 12.0)
        assert res.info["method"] == "dp54" and res.info["rtol"] == DEFAULT_RTOL
        assert res.info["n_events"] > 0
        assert_allclose(res.x_p, ref.x_p, rtol=0, atol=2e-6)
        a, b = res.metrics(), ref.metrics()
        for name in METRIC_NAMES:
            assert_allclose(a[name], b[name], rtol=1e-5, atol=1e-9, err_msg=name)
        # far fewer right-hand sides than the fixed step of chapter 5 (4 per 1 ms step); this
        # gain's pole at -449 1/s bounds the pair's step by stability (h |lambda| <~ 3.3,
        # about 7.3 ms, 6 RHS per step: >= 9,800 for 12 s), so 3.5x fewer, not the
        # chapter-5 design's 20x (measured 11,656 and 11,578)
        assert res.info["n_rhs"] < 4 * 12_000 / 3.5


def test_tighter_tolerance_converges_to_the_refined_reference(setup):
    params, K, _ = setup
    sc = Scenario(K, r=0.5, plant="nonlinear", friction="none",
                  profile=HoistProfile(0.3, 0.6, 0.5, 4.0))
    ref = simulate(params, sc, 8.0, h=5e-5)
    rtols = (1e-4, 1e-6, 1e-8)
    errs = [np.abs(simulate(params, sc, 8.0, rtol=r, atol=r * 1e-2).x_p - ref.x_p).max()
            for r in rtols]
    assert all(e <= 10 * r for e, r in zip(errs, rtols)) and errs[2] < errs[0] / 5


def test_stick_slip_transitions_are_not_stepped_over(setup):
    """Sampled every 1 ms: sliding samples never move against their mode, stuck samples are
    exactly at rest, and the mode sequence is the refined fixed-step run's, its transition
    times within one sample."""
    params, K, _ = setup
    sc = Scenario(K, r=0.4, plant="nonlinear", friction="stick-slip",
                  profile=HoistProfile(0.3, 0.5, 2.0, 5.0), x0=np.array([0, 0.1, 0.3, 0, 0]))
    res = simulate(params, sc, 15.0, dt_out=1e-3)
    ref = simulate(params, sc, 15.0, h=1e-5, dt_out=1e-3)
    mode, v = res["mode"], res["xi_d"]
    assert (mode == 0).any() and (mode != 0).any()
    assert np.all(v[mode == 0] == 0.0)
    assert np.all(mode[mode != 0] * v[mode != 0] >= -1e-9)

    def switches(r):
        m = r["mode"]
        k = np.flatnonzero(np.diff(m) != 0)
        return m[k + 1], r.t[k + 1]

    (m_a, t_a), (m_b, t_b) = switches(res), switches(ref)
    assert list(m_a) == list(m_b) and len(m_a) >= 5
    assert_allclose(t_a, t_b, rtol=0, atol=1.01e-3)


def test_hoist_corners_are_step_ends(setup):
    """A rope profile starting and ending between samples: the run is as accurate as one
    whose corners fall on the grid (the jerk jump is not stepped over)."""
    params, K, _ = setup
    for t0 in (1.0, 1.00371):
        sc = Scenario(K, r=0.5, plant="nonlinear", friction="none",
                      profile=HoistProfile(0.3, 0.65, t0, 3.31))
        ref = simulate(params, sc, 6.0, h=5e-5)
        res = simulate(params, sc, 6.0)
        assert_allclose(res["l"], ref["l"], rtol=0, atol=1e-14)
        assert np.abs(res.x_p - ref.x_p).max() < 1e-6


def test_stiff_loop_without_a_hand_picked_step(setup):
    """A gain with a frozen pole near -4,500 1/s (chapter 8's stiffest is -5,318): RK4 at
    1 ms blows up, the default follows the refined fixed step (h |lambda| <= 0.25)."""
    params, _, _ = setup
    K, A, B = _gain(params, R=1e-2)
    fastest = np.linalg.eigvals(A - B @ K[None]).real.min()
    assert fastest < -3000
    sc = Scenario(K, r=0.5, plant="nonlinear", friction="stick-slip",
                  profile=HoistProfile(0.3, 0.6, 0.5, 4.0))
    h_ref = 0.01 / np.ceil(0.01 * abs(fastest) / 0.25)
    ref = simulate(params, sc, 6.0, h=h_ref)
    res = simulate(params, sc, 6.0)
    assert np.abs(res.x_p - ref.x_p).max() < 1e-5
    assert_allclose(res.metrics()["iae"], ref.metrics()["iae"], rtol=1e-4)
    coarse = simulate_batch(params, [sc], 6.0, h=1e-3)
    assert coarse.status_names == ["non_finite"] or coarse.status_names == ["diverged"]


def test_batch_rows_are_the_single_runs(setup):
    params, K, mrac = setup
    prof = HoistProfile(0.3, 0.55, 0.7, 4.5)
    scs = [Scenario(K, r=0.6, friction="stick-slip", profile=prof),
           Scenario(K, r=0.6, friction="stick-slip", profile=prof, mrac=mrac),
           Scenario(K, r=0.3, friction="tanh", plant="linear")]
    b = simulate_batch(params, scs, 5.0)
    for i, sc in enumerate(scs):
        one = simulate(params, sc, 5.0)
        assert np.array_equal(one.data, b.data[i])
        assert one.info["n_steps"] == b.info["n_steps"][i]
        assert one.info["n_rhs"] == b.info["n_rhs"][i]


def test_bad_integration_arguments_are_refused_by_name():
    for kw, name in [({"rtol": 0.0}, "rtol"), ({"rtol": 1.0}, "rtol"), ({"rtol": -1e-3}, "rtol"),
                     ({"atol": 0.0}, "atol"), ({"atol": 1.5}, "atol"), ({"h": 0.0}, "h"),
                     ({"h": -1e-3}, "h"), ({"h": float("nan")}, "h"),
                     ({"rtol": "1e-6"}, "rtol")]:
        with pytest.raises(ValueError, match=f"^{name} must"):
            integration(10.0, 0.01, **kw)
    with pytest.raises(ValueError, match="either h .* or rtol/atol"):
        integration(10.0, 0.01, h=1e-3, rtol=1e-6)
    with pytest.raises(ValueError, match="t_final=10.0 must be a multiple of the step h"):
        integration(10.0, 0.01, h=3e-3)
    how = integration(10.0, 0.01)
    assert (how.method, how.rtol, how.atol, how.n_rec) == ("dp54", DEFAULT_RTOL, DEFAULT_ATOL,
                                                           1001)
    assert_allclose(how.t, np.arange(1001) * 0.01, rtol=0, atol=1e-12)


def test_a_break_crossing_is_located_so_tighter_tolerances_keep_converging(params):
    """A trolley sliding across f_c's break at 0.2 m (2.2 -> 4.2 N) until it stops there:
    the default run is within 1e-8 m of refined RK4 and rtol = 1e-8 within 1e-10 m (measured
    9.6e-10 and 5.1e-12; with the jump of f_c inside a step both were 2.7e-7 to 2.8e-7)."""
    sc = Scenario(K=[0, 0, 0, 0, -1.0], r=0.15, plant="nonlinear", friction="stick-slip",
                  profile=HoistProfile.constant(0.4), x0=[0.15, 0, 0.1, 0, 3.0 / params.k_t])
    ref = simulate(params, sc, 1.0, h=1e-5, check_gain=False)
    for kw, bound in (({}, 1e-8), ({"rtol": 1e-8, "atol": 1e-10}, 1e-10)):
        res = simulate(params, sc, 1.0, check_gain=False, **kw)
        assert res.info["n_events"] == 2 == ref.info["n_events"]  # the break, then the stop
        assert np.abs(res["xi"] - ref["xi"]).max() < bound, kw
