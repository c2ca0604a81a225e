"""Closed-loop integrator: closed form, refinement, plants, MRAC wiring, faults, batch, metrics."""

import control
import numpy as np
import pytest
import scipy.linalg
from numpy.testing import assert_allclose

from jibcrane_core.mathematics import model, reference
from jibcrane_core.mathematics.simulate import layout
from jibcrane_core.mathematics.simulate.layout import N_STATE
from jibcrane_core.mathematics.model import CraneParameters, UncertaintyBox, augmented_state_space
from jibcrane_core.mathematics.closed_loop import (
    check_frozen_stable, frozen_loop_is_hurwitz, spectral_abscissa,
)
from jibcrane_core.mathematics.simulate import (
    MATERIAL_IAE_GAIN, GainSchedule, HoistProfile, Scenario, SimulationDivergedError,
    UnstableGainError, best_supported_rate, check_gain_choice, check_plant, claim_ratios,
    claim_support, mrac_setup, reference_model_affine_terms, region_exit, scheduled_mrac_setup,
    simulate, simulate_batch, step_metrics,
)

from .kernel_probe import closed_loop_rhs, plant_accelerations

Q5 = np.diag([2000.0, 500.0, 100.0, 100.0, 100.0])  # eq. (31), first five entries


@pytest.fixture(scope="session")
def mrac_ingredients():
    """Development gain (control.lqr at l = 0.4, eq. (31) Q, R = 1) and a 5x5 Lyapunov P
    (augmented error model)."""
    params = CraneParameters()
    A, B, _, _ = augmented_state_space(params, (0.4, 0.0, 0.0))
    K = control.lqr(A, B, Q5, 1.0)[0][0]
    P = scipy.linalg.solve_continuous_lyapunov((A - B @ K[None]).T, -np.eye(5))
    return K, mrac_setup(params, K, P, error_model="augmented")


@pytest.fixture(scope="session")
def mrac_paper_setup(mrac_ingredients):
    """The same gain with the paper's error model: 4x4 P of A_s - B_s K_x at l = 0.4."""
    params = CraneParameters()
    K, _ = mrac_ingredients
    A_m4 = reference.error_matrices(params, K[:4], K[4], 0.4, error_model="paper")[0]
    P4 = scipy.linalg.solve_continuous_lyapunov(A_m4.T, -np.eye(4))
    return mrac_setup(params, K, P4, error_model="paper")


def test_friction_free_linear_run_matches_matrix_exponential(params, mrac_ingredients):
    K, _ = mrac_ingredients
    l, r = 0.4, 0.3
    x0 = np.array([0.05, 0.02, -0.1, 0.0, 0.01])
    sc = Scenario(K, r=r, plant="linear", friction="none", profile=HoistProfile.constant(l),
                  x0=x0)
    res = simulate(params, sc, 8.0, h=1e-3, dt_out=0.05)
    A, B, B_r, _ = augmented_state_space(params, (l, 0.0, 0.0))
    M = np.zeros((6, 6))
    M[:5, :5] = A - B @ K[None]
    M[:5, 5] = B_r[:, 0] * r
    exact = np.array([(scipy.linalg.expm(M * t) @ np.r_[x0, 1.0])[:5] for t in res.t])
    sim = np.stack([res[c] for c in ("xi", "gamma", "xi_d", "gamma_d", "z")], axis=1)
    assert_allclose(sim, exact, rtol=0, atol=1e-6)
    assert_allclose(res["u"], -(exact @ K), rtol=0, atol=1e-5)


def test_step_refinement_changes_final_position_and_peak_swing_below_1e4(params,
                                                                          mrac_ingredients):
    K, setup = mrac_ingredients
    sc = Scenario(K, r=0.7, plant="nonlinear", friction="stick-slip",
                  mrac=setup.with_rates(gamma_s=0.5, sigma=5e-5))
    coarse = simulate(params, sc, 30.0, h=1e-3, dt_out=0.01)
    fine = simulate(params, sc, 30.0, h=1e-4, dt_out=0.01)
    assert coarse.info["n_events"] > 0
    assert abs(coarse.x_p[-1] - fine.x_p[-1]) < 1e-4
    assert abs(np.abs(coarse["gamma"]).max() - np.abs(fine["gamma"]).max()) < 1e-4


def test_kernel_plants_match_model_routines(params, rng):
    n = 200
    q = rng.normal(size=(2, n)) * [[0.3], [0.4]]
    qd = rng.normal(size=(2, n)) * [[0.3], [1.0]]
    theta = np.stack([rng.uniform(0.1, 0.7, n), rng.uniform(-0.26, 0.26, n),
                      rng.uniform(-2.0, 2.0, n)])
    f = rng.normal(size=n) * 5
    assert_allclose(plant_accelerations(params, "nonlinear", q, qd, theta, f),
                    model.nonlinear_accelerations(params, q, qd, theta, f), rtol=1e-12, atol=1e-12)
    lin = plant_accelerations(params, "linear", q, qd, theta, f)
    for i in range(10):
        A_s, B_s = model.plant_state_space(params, theta[:, i])
        x = np.r_[q[:, i], qd[:, i]]
        assert_allclose(lin[:, i], (A_s @ x + B_s[:, 0] * f[i] / params.k_t)[2:], rtol=1e-11)


def test_nonlinear_plant_matches_linear_for_small_swings(params, mrac_ingredients):
    K, _ = mrac_ingredients

    def swing(gamma0, plant):
        sc = Scenario(K, r=0.0, plant=plant, friction="none", x0=[0, gamma0, 0, 0, 0],
                      profile=HoistProfile(0.6, 0.2, 1.0, 4.0))
        return simulate(params, sc, 8.0)["gamma"]

    for gamma0, bound in ((0.01, 1e-4), (0.3, None)):
        g_lin, g_nl = swing(gamma0, "linear"), swing(gamma0, "nonlinear")
        rel = np.abs(g_nl - g_lin).max() / np.abs(g_lin).max()
        if bound is not None:
            assert rel < bound  # the difference is O(gamma^2) relative
        else:
            assert rel > 3e-3  # at 0.3 rad the nonlinearity shows: the check is not vacuous


@pytest.mark.parametrize("error_model", ["augmented", "paper"])
def test_mrac_right_hand_side_is_the_adaptive_module_law(params, mrac_ingredients, mrac_paper_setup,
                                                         rng, error_model):
    K, setup = mrac_ingredients
    setup = (setup if error_model == "augmented" else mrac_paper_setup).with_rates(
        gamma_s=0.7, sigma=0.03)
    n = reference.error_dimension(error_model)
    assert setup.error_model == error_model and setup.P.shape == (n, n)
    sc = Scenario(K, r=0.4, plant="nonlinear", friction="stick-slip", mrac=setup)
    for _ in range(5):
        s = rng.normal(size=N_STATE) * 0.2
        t = rng.uniform(0, 6)
        ds, aux = closed_loop_rhs(params, sc, t, s, mode=1)
        l = aux["l"]
        ref = reference.reference_model(params, K[:4], K[4], l)
        x_s, x_m, W = s[:5], s[5:10], s[10:14]
        phi = reference.basis_phi(x_s)
        u_ad = reference.adaptive_input(W, phi)
        # eq. (14): e = x_m - x_s (paper, B_s) or [x_m - x_s; z_m - z] (augmented, [B_s; 0])
        PB = setup.P @ ref.B_ad[:n, 0]
        assert_allclose(aux["u_ad"], u_ad, rtol=1e-12)
        assert_allclose(aux["u"], -K @ x_s - u_ad, rtol=1e-12)
        assert_allclose(ds[5:10], reference.reference_model_rhs(ref, x_m, 0.4), rtol=1e-10,
                        atol=1e-12)
        assert_allclose(ds[10:14], reference.adaptive_law_rate(W, phi, (x_m - x_s)[:n], PB, 0.7,
                                                            0.03), rtol=1e-10, atol=1e-15)
        # plant rows: Lagrange equations with the sliding friction
        Fn = aux["friction"]
        acc = model.nonlinear_accelerations(params, s[:2], s[2:4], (l, aux["l_d"], aux["l_dd"]),
                                            params.k_t * aux["u"] - Fn)
        assert_allclose(ds[2:4], acc, rtol=1e-12)
        assert_allclose(ds[4], 0.4 - (s[0] - l * s[1]), rtol=1e-12)


@pytest.mark.parametrize("error_model", ["augmented", "paper"])
def test_mrac_without_uncertainty_leaves_the_lq_response_unchanged(params, mrac_ingredients,
                                                                 mrac_paper_setup, error_model):
    # W = 0 (no friction), linear plant, constant l: the plant is the reference model, so
    # e = 0 and W_hat = 0 for all time, for either error model, at any adaptation rate
    K, setup = mrac_ingredients
    setup = setup if error_model == "augmented" else mrac_paper_setup
    profile = HoistProfile.constant(0.4)
    runs = simulate_batch(params, [
        Scenario(K, r=0.5, plant="linear", friction="none", profile=profile),
        Scenario(K, r=0.5, plant="linear", friction="none", profile=profile,
                 mrac=setup.with_rates(gamma_s=50.0, sigma=5e-5))], 10.0, h=1e-3, dt_out=0.05)
    # (fixed step: the error-controlled steps differ once x_m and W_hat enter its error norm)
    assert runs.ok.all()
    assert_allclose(runs.data[1, :5], runs.data[0, :5], rtol=0, atol=1e-12)
    assert np.abs(runs.channel("W1")[1]).max() < 1e-12
    # with friction the same law does act (the test above could not pass by a dead law)
    fr = simulate(params, Scenario(K, r=0.5, plant="linear", friction="stick-slip",
                                   profile=profile, mrac=setup.with_rates(gamma_s=50.0)), 10.0)
    assert np.abs(fr["W3"]).max() > 1e-4


def test_mrac_setup_checks_P_against_the_error_model(params, mrac_ingredients):
    K, setup = mrac_ingredients
    with pytest.raises(ValueError, match="P must be 4x4 for error_model='paper'"):
        mrac_setup(params, K, setup.P, error_model="paper")
    with pytest.raises(ValueError, match="error_model must be one of"):
        mrac_setup(params, K, setup.P, error_model="5-state")


def test_region_exit_reports_first_time_outside_the_theorem2_box():
    t = np.linspace(0.0, 10.0, 101)
    xi = np.where(t > 4.0, 1.2, 0.5)          # leaves |xi| <= 1.1 at t = 4.1
    xi_d = np.where((t > 2.0) & (t < 2.35), -0.4, 0.0)   # leaves |xi'| <= 0.3 at t = 2.1
    out = region_exit(t, np.stack([xi, 0 * xi]), np.stack([xi_d, 0 * xi]))
    assert out["left"].tolist() == [True, False]
    assert_allclose(out["t_exit"][0], 2.1) and np.isnan(out["t_exit"][1])
    assert_allclose(out["time_outside"][0], 0.1 * (3 + 60))
    assert_allclose(out["max_abs_xi"], [1.2, 0.0])


def test_unstable_gain_and_divergence_raise_clear_errors(params, mrac_ingredients):
    K, _ = mrac_ingredients
    bad = -K
    with pytest.raises(UnstableGainError, match="does not stabilise"):
        simulate(params, Scenario(bad), 5.0)
    with pytest.raises(SimulationDivergedError, match="diverged") as info:
        simulate(params, Scenario(bad, friction="none"), 30.0, check_gain=False)
    assert 0 < info.value.t_fail < 30.0


def test_batch_flags_failures_and_reproduces_single_runs(params, mrac_ingredients):
    K, setup = mrac_ingredients
    good = [Scenario(K, r=0.5), Scenario(K, r=0.3, plant="linear", mrac=setup),
            Scenario(K, r=0.6, friction="paper", profile=HoistProfile(0.6, 0.2, 1.0, 3.0))]
    bad = [Scenario(-K), Scenario(-K, friction="none")]
    batch = simulate_batch(params, good + bad, 10.0, n_threads=2)
    assert batch.status_names == ["ok", "ok", "ok", "unstable_gain", "unstable_gain"]
    unchecked = simulate_batch(params, bad, 10.0, check_gain=False)
    assert unchecked.status_names == ["diverged", "diverged"]
    assert np.all(np.isfinite(unchecked.data))  # flagged, not NaN-filled
    assert np.isnan(unchecked.metrics()["iae"]).all()
    for i, sc in enumerate(good):
        single = simulate(params, sc, 10.0)
        assert_allclose(batch.data[i], single.data, rtol=0, atol=0)


def test_rope_profile_outside_the_box_is_rejected(params, mrac_ingredients):
    K, _ = mrac_ingredients
    with pytest.raises(ValueError, match=r"l' spans"):
        simulate(params, Scenario(K, profile=HoistProfile(0.1, 0.7, 0.0, 1.0)), 2.0)
    with pytest.raises(ValueError, match=r"l spans"):
        simulate(params, Scenario(K, profile=HoistProfile(0.1, 0.8, 0.0, 8.0)), 2.0)
    with pytest.raises(ValueError, match=r"l'' spans"):
        HoistProfile(0.1, 0.7, 0, 0.9).check_in_box(UncertaintyBox(ld_bounds=(-2, 2)))
    prof = HoistProfile()
    prof.check_in_box(UncertaintyBox())
    t = np.linspace(0, 6, 60001)
    l, ld, ldd = prof.evaluate(t)
    assert_allclose(np.gradient(l, t)[1:-1], ld[1:-1], atol=1e-6)
    assert_allclose(np.abs(ld).max(), prof.peak_rates[0], rtol=1e-6)
    assert_allclose(np.abs(ldd).max(), prof.peak_rates[1], rtol=1e-6)


def test_saturation_limits_the_current(params, mrac_ingredients):
    K, _ = mrac_ingredients
    res = simulate(params, Scenario(K, r=0.5, i_max=0.05), 10.0)
    assert np.abs(res["u"]).max() <= 0.05
    free = simulate(params, Scenario(K, r=0.5), 10.0)
    assert np.abs(free["u"]).max() > 0.05


def test_step_metrics_on_known_responses():
    t = np.linspace(0, 20, 20001)
    tau, r = 2.0, 0.5
    y = r * (1 - np.exp(-t / tau))
    m = step_metrics(t, y, 0.01 * np.exp(-t), np.exp(-t), r)
    assert_allclose(m["settling_time"], tau * np.log(50), atol=2e-3)
    assert m["overshoot"] == 0.0
    assert_allclose(m["iae"], r * tau * (1 - np.exp(-20 / tau)), rtol=1e-6)
    assert_allclose(m["steady_state_error"], r * np.exp(-10), rtol=1e-9)
    assert_allclose(m["peak_gamma"], 0.01)
    assert_allclose(m["residual_swing"], 0.01 * np.exp(-tau * np.log(50)), rtol=1e-2)
    assert_allclose(m["peak_u"], 1.0)
    zeta, wn = 0.2, 2.0
    wd = wn * np.sqrt(1 - zeta**2)
    y2 = r * (1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2)
                                            * np.sin(wd * t)))
    m2 = step_metrics(t, np.stack([y, y2]), np.zeros((2, t.size)), np.zeros((2, t.size)), r)
    assert_allclose(m2["overshoot"][1], 100 * np.exp(-zeta * np.pi / np.sqrt(1 - zeta**2)),
                    rtol=1e-4)
    assert np.isinf(step_metrics(t[:100], y[:100], y[:100], y[:100], r)["settling_time"])


def test_choice_validators_name_the_parameter():
    with pytest.raises(ValueError, match="plant must be one of"):
        check_plant("plant", "nonlinar")
    with pytest.raises(ValueError, match="gain must be one of"):
        check_gain_choice("gain", "lqr")
    with pytest.raises(ValueError, match="t_final"):
        simulate(CraneParameters(), Scenario(np.ones(5)), -1.0)
    with pytest.raises(ValueError, match="multiple of the step"):
        simulate(CraneParameters(), Scenario(np.ones(5)), 1.0005, h=1e-3)


def test_claim_support_and_best_rate_follow_their_definitions():
    iae = np.array([0.999, 0.96, 0.94, 0.5, 0.5, 0.4])
    ess = np.array([1.005, 0.5, 0.5, 0.5, 1.2, 0.3])
    swing = np.array([1.0, 0.9, 0.9, 1.0, 0.5, 0.2])
    ok = np.array([True, True, True, True, True, False])
    supported, inert = claim_support(iae, ess, swing, ok)
    # IAE must drop by the material gain; |e_ss| must drop; swing must not grow; failed runs never count
    assert MATERIAL_IAE_GAIN == 0.05
    assert supported.tolist() == [False, False, True, True, False, False]
    assert inert.tolist() == [True, False, False, False, False, False]
    rates = np.array([1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1.0])
    inside = np.array([True, True, True, False, True, True])
    # lowest IAE among supported runs inside the box (index 2), not index 3 (outside)
    assert best_supported_rate(rates, iae, supported, inside, ok) == 1e-3
    assert best_supported_rate(rates, iae, supported, np.zeros(6, bool), ok) == 1e-2
    assert best_supported_rate(rates, iae, np.zeros(6, bool), inside, ok) == 1e-2
    assert np.isnan(best_supported_rate(rates, iae, np.zeros(6, bool), inside, np.zeros(6, bool)))


def test_claim_rule_on_one_pair_is_the_rule_on_arrays():
    # one LQ / LQ + MRAC pair as plain numbers: at the 5 % edge, and each condition failing
    lq = {"iae": 2.0, "steady_state_error": -1e-3, "residual_swing": 0.01}
    cases = [  # (mrac metrics, supported, inert)
        ({"iae": 1.89, "steady_state_error": 5e-4, "residual_swing": 0.01}, True, False),
        ({"iae": 1.91, "steady_state_error": 5e-4, "residual_swing": 0.01}, False, False),
        ({"iae": 1.5, "steady_state_error": 1e-3, "residual_swing": 0.01}, False, False),
        ({"iae": 1.5, "steady_state_error": 5e-4, "residual_swing": 0.0101}, False, False),
        ({"iae": 2.01, "steady_state_error": -1.005e-3, "residual_swing": 0.00999}, False, True),
    ]
    for mrac, want_supported, want_inert in cases:
        ratios = claim_ratios(lq, mrac)
        assert ratios[0] == mrac["iae"] / lq["iae"]
        assert ratios[1] == abs(mrac["steady_state_error"]) / 1e-3
        s, i = claim_support(*ratios)
        assert np.ndim(s) == 0 and bool(s) == want_supported and bool(i) == want_inert, mrac
        assert not claim_support(*ratios, ok=False)[0]
    # the same pairs as arrays give the same verdicts
    arr = {m: np.array([c[0][m] for c in cases]) for m in lq}
    s, i = claim_support(*claim_ratios(lq, arr))
    assert s.tolist() == [c[1] for c in cases] and i.tolist() == [c[2] for c in cases]
    # no swing in either run: 0/0 is NaN, neither supported nor inert, no warning
    z = dict(lq, residual_swing=0.0)
    with np.errstate(all="raise"):
        ratios = claim_ratios(z, dict(z, iae=1.0))
        s, i = claim_support(*ratios)
    assert np.isnan(ratios[2]) and not s and not i


def test_frozen_hurwitz_check_matches_an_independent_eigenvalue_route(params, mrac_ingredients):
    K, _ = mrac_ingredients
    ls = np.linspace(0.1, 0.7, 5)

    def abscissa(Kl, l):  # built from eq. (25) by scipy, not through closed_loop_matrix
        A, B, _, _ = augmented_state_space(params, (l, 0.0, 0.0))
        return scipy.linalg.eigvals(A - np.outer(B[:, 0], Kl)).real.max()

    want = [abscissa(K, l) for l in ls]
    stable, worst, l_worst = frozen_loop_is_hurwitz(params, K, ls)
    assert stable and worst < 0
    assert_allclose(worst, max(want), rtol=1e-9)
    assert l_worst == ls[int(np.argmax(want))]
    assert check_frozen_stable("gain", params, K, ls) == worst
    assert_allclose(spectral_abscissa(np.diag([-1.0, 2.0, -3.0])), 2.0, rtol=0)
    # a gain that destabilises the long rope only, as a function of l
    fn = lambda l: K if l < 0.5 else -K  # noqa: E731
    stable, worst, l_worst = frozen_loop_is_hurwitz(params, fn, ls)
    assert not stable and l_worst >= 0.5
    assert_allclose(worst, max(abscissa(fn(l), l) for l in ls), rtol=1e-9)
    with pytest.raises(ValueError, match=r"^gain: K\(l\) does not stabilise .* l=0\.\d+ m"):
        check_frozen_stable("gain", params, fn, ls)
    with pytest.raises(ValueError, match=r"^K_user: K=\[-?\d.*\] does not .*largest real part"):
        check_frozen_stable("K_user", params, -K, [0.4])
    with pytest.raises(ValueError, match="at least one"):
        frozen_loop_is_hurwitz(params, K, [])


def test_reference_model_split_is_exact_in_l_and_inverse_l(params, mrac_ingredients):
    K, _ = mrac_ingredients
    A_0, A_l, A_p, B_0, B_p = reference_model_affine_terms(params, K)
    # measured: 2e-16 of max |B_ad|, a few 1e-16 of max |A_m| (rounding of the read-off)
    for l in (0.1, 0.25, 0.7, 1.3):
        ref = reference.reference_model(params, K[:4], K[4], l)
        assert_allclose(A_0 + l * A_l + A_p / l, ref.A_m, rtol=0,
                        atol=1e-13 * np.abs(ref.A_m).max())
        assert_allclose(B_0 + B_p / l, ref.B_ad[:, 0], rtol=0, atol=1e-14 * np.abs(ref.B_ad).max())
    # the integrator row carries l (C_s), the pendulum rows 1/l; nothing else depends on l
    assert np.count_nonzero(A_l) == 1 and A_l[4, 1] == 1.0


def test_parameter_layout_is_contiguous_and_checked():
    ends = [(layout.OFFSETS[n], layout.OFFSETS[n] + size)
            for n, size in layout.FIELDS + layout.SCHEDULE_FIELDS]
    assert ends[0][0] == 0 and ends[-1][1] == layout.N_PAR_SCHED
    assert all(a[1] == b[0] for a, b in zip(ends, ends[1:]))  # no gap, no overlap
    assert layout.OFFSETS["SCHED"] == layout.N_PAR
    sp = np.zeros(layout.N_PAR)
    layout.put(sp, "PROF", [1, 2, 3, 4])
    assert sp[layout.I_PROF:layout.I_PROF + 4].tolist() == [1, 2, 3, 4] and sp.sum() == 10
    with pytest.raises(ValueError, match="'PROF' has size 4, got 3"):
        layout.put(sp, "PROF", [1, 2, 3])
    with pytest.raises(ValueError, match="repeated"):
        layout.field_offsets((("A", 1), ("A", 2)))


@pytest.mark.parametrize("error_model", ["augmented", "paper"])
def test_error_signal_is_the_kernels_e_T_P_B(params, mrac_ingredients, mrac_paper_setup, rng,
                                             error_model):
    # W1' = -gamma_s xi e^T P B - sigma W1 in the kernel; error_signal recomputes e^T P B
    K, setup = mrac_ingredients
    setup = (setup if error_model == "augmented" else mrac_paper_setup).with_rates(0.7, 0.03)
    sc = Scenario(K, r=0.4, plant="linear", friction="none", mrac=setup)
    for _ in range(3):
        s = rng.normal(size=N_STATE) * 0.2
        ds, aux = closed_loop_rhs(params, sc, rng.uniform(0, 6), s)
        eTPB = -(ds[10] + 0.03 * s[10]) / (0.7 * s[0])
        assert_allclose(setup.error_signal(s[:5], s[5:10], aux["l"]), eTPB, rtol=1e-9)


# ---------------------------------------------------------------- scheduled gain K(l(t))
def _affine_schedule(K, n=65):
    """K(l) = K (1 + 2 (l - 0.4)) : affine in l, exact under linear interpolation."""
    fn = lambda l: K * (1.0 + 2.0 * (l - 0.4))  # noqa: E731
    return fn, GainSchedule.from_function(fn, (0.1, 0.7), n)


def test_constant_gain_packs_the_unchanged_layout(params, mrac_ingredients):
    K, setup = mrac_ingredients
    sp = Scenario(K, mrac=setup).pack(params)
    assert sp.size == layout.N_PAR  # no scheduled entries for a constant gain
    assert_allclose(sp[:5], K, rtol=0, atol=0)


def test_pack_writes_every_field_where_the_layout_says(params, mrac_ingredients):
    K, setup = mrac_ingredients
    prof = HoistProfile(0.6, 0.2, 1.0, 5.0)
    sc = Scenario(K, r=-0.3, plant="linear", friction="tanh", mrac=setup, i_max=2.0,
                  current_bandwidth=300.0, sample_time=1e-3, noise_std=(1e-4, 2e-3),
                  quantization=(1e-5, 0.0), noise_seed=7, v_eps=2e-3, profile=prof,
                  dob_bandwidth=25.0, coulomb_ff_level=3.2)
    sp = sc.pack(params, 50.0, 1.0)

    def field(name):
        return sp[layout.OFFSETS[name]:layout.OFFSETS[name] + layout.SIZES[name]].tolist()

    want = {"K": K.tolist(), "R": [-0.3], "FR": sc.friction_params.as_array().tolist(),
            "FMODEL": [3.0], "VEPS": [2e-3], "PROF": [0.6, 0.2, 1.0, 5.0], "UMAX": [2.0],
            "CURBW": [300.0], "TS": [1e-3], "NOISE": [1e-4, 2e-3], "QUANT": [1e-5, 0.0],
            "SEED": [7.0], "PLANT": [0.0], "PAR": [params.m_j, params.m_p, params.k_t, params.g],
            "XLIM": [50.0], "GLIM": [1.0], "MRAC": [1.0], "GS": [setup.gamma_s],
            "SIG": [setup.sigma], "AM": setup.A_terms.ravel().tolist(),
            "PB": setup.PB_terms.ravel().tolist(), "HOLD": [0.0] * layout.SIZES["HOLD"],
            "DOB": [25.0], "FFC": [3.2], "DOBHOLD": [0.0] * layout.SIZES["DOBHOLD"]}
    assert set(want) == {name for name, _ in layout.FIELDS}
    for name, values in want.items():
        assert field(name) == values, name
    assert field("UMAX") == [2.0] and Scenario(K).pack(params)[layout.I_UMAX] == np.inf


def test_constant_schedule_reproduces_the_constant_gain_run(params, mrac_ingredients):
    K, _ = mrac_ingredients
    sched = GainSchedule(0.1, 0.7, np.tile(K, (9, 1)))
    for friction in ("none", "tanh"):
        a = simulate(params, Scenario(K, friction=friction), 10.0)
        b = simulate(params, Scenario(K, friction=friction, schedule=sched), 10.0)
        # same gain, only the summation order of -K x differs (a few ulp)
        assert_allclose(b.data, a.data, rtol=1e-9, atol=1e-12)


def test_scheduled_gain_in_the_kernel_is_K_of_l_times_x(params, mrac_ingredients, rng):
    K, _ = mrac_ingredients
    fn, sched = _affine_schedule(K)
    sc = Scenario(K, r=0.4, friction="none", schedule=sched)
    for _ in range(6):
        s = rng.normal(size=N_STATE) * 0.2
        s[5:] = 0.0
        t = rng.uniform(0, 6)
        _, aux = closed_loop_rhs(params, sc, t, s)
        assert_allclose(aux["u"], -fn(aux["l"]) @ s[:5], rtol=1e-12, atol=1e-14)
        # linear interpolation of an affine K(l) is exact up to a few roundings (no BLAS,
        # no solver involved): 1e-13 is hundreds of ulps on any IEEE-754 machine
        assert_allclose(sched(aux["l"]), fn(aux["l"]), rtol=1e-13)
    assert sched.interpolation_error(fn) < 1e-13
    # held at the end values outside the table
    assert_allclose(sched(0.05), fn(0.1), rtol=1e-13)
    assert_allclose(sched(0.9), fn(0.7), rtol=1e-13)


def test_scheduled_linear_run_matches_frozen_matrix_exponential(params, mrac_ingredients):
    """Constant rope: the scheduled loop is the LTI loop with K(l0) (closed form)."""
    K, _ = mrac_ingredients
    fn, sched = _affine_schedule(K)
    l, r = 0.55, 0.3
    x0 = np.array([0.05, 0.02, -0.1, 0.0, 0.01])
    sc = Scenario(K, r=r, plant="linear", friction="none", profile=HoistProfile.constant(l),
                  x0=x0, schedule=sched)
    res = simulate(params, sc, 6.0, h=1e-3, dt_out=0.05)
    A, B, B_r, _ = augmented_state_space(params, (l, 0.0, 0.0))
    M = np.zeros((6, 6))
    M[:5, :5] = A - B @ fn(l)[None]
    M[:5, 5] = B_r[:, 0] * r
    exact = np.array([(scipy.linalg.expm(M * t) @ np.r_[x0, 1.0])[:5] for t in res.t])
    sim_x = np.stack([res[c] for c in ("xi", "gamma", "xi_d", "gamma_d", "z")], axis=1)
    assert_allclose(sim_x, exact, rtol=0, atol=1e-6)


def test_scheduled_mrac_reference_model_and_law(params, mrac_ingredients, rng):
    K, _ = mrac_ingredients
    fn, sched = _affine_schedule(K, n=257)

    def P_of_l(l):
        A_m4 = reference.error_matrices(params, fn(l)[:4], fn(l)[4], l)[0]
        return scipy.linalg.solve_continuous_lyapunov(A_m4.T, -np.eye(4))

    setup = scheduled_mrac_setup(params, sched, P_of_l, 0.7, 0.03)
    sc = Scenario(K, r=0.4, friction="none", mrac=setup, schedule=sched)
    for _ in range(5):
        s = rng.normal(size=N_STATE) * 0.2
        ds, aux = closed_loop_rhs(params, sc, rng.uniform(0, 6), s)
        l = aux["l"]
        ref = reference.reference_model(params, fn(l)[:4], fn(l)[4], l)
        x_s, x_m, W = s[:5], s[5:10], s[10:14]
        phi = reference.basis_phi(x_s)
        assert_allclose(ds[5:10], reference.reference_model_rhs(ref, x_m, 0.4), rtol=1e-10,
                        atol=1e-12)
        # P(l) B(l) is interpolated on 257 nodes: error O(dl^2 |(PB)''|) / 8, measured
        # below 2e-4 of |PB| (it curves like 1/l near l = 0.1)
        PB = P_of_l(l) @ ref.B_ad[:4, 0]
        rate = reference.adaptive_law_rate(W, phi, (x_m - x_s)[:4], PB, 0.7, 0.03)
        e_PB = setup.error_signal(x_s[:, None], x_m[:, None], l)[0]
        assert_allclose(e_PB, (x_m - x_s)[:4] @ PB, rtol=0,
                        atol=1e-3 * np.abs(x_m - x_s).sum() * np.abs(PB).max())
        # the kernel's law is eq. (14) with the same interpolated e^T P(l) B(l)
        rate_k = reference.sigma_modification_rate(W, phi, e_PB, 0.7, 0.03)
        assert_allclose(ds[10:14], rate_k, rtol=1e-10, atol=1e-15)
        assert_allclose(ds[10:14], rate, rtol=0, atol=2e-3 * np.abs(rate).max() + 1e-15)
    # an MRAC built for another gain is refused
    with pytest.raises(ValueError, match="another gain schedule"):
        Scenario(K, mrac=setup)
    with pytest.raises(ValueError, match="another gain schedule"):
        Scenario(K, mrac=mrac_ingredients[1], schedule=sched)


def test_gain_schedule_rejects_bad_tables():
    with pytest.raises(ValueError, match="K_table must have shape"):
        GainSchedule(0.1, 0.7, np.zeros((1, 5)))
    with pytest.raises(ValueError, match="K_table must have shape"):
        GainSchedule(0.1, 0.7, np.zeros((3, 4)))
    with pytest.raises(ValueError, match="l_end must be > l_start"):
        GainSchedule(0.7, 0.1, np.zeros((3, 5)))
    with pytest.raises(ValueError, match="non-finite"):
        GainSchedule(0.1, 0.7, np.full((3, 5), np.nan))
    with pytest.raises(ValueError, match="schedule must be a GainSchedule"):
        Scenario(np.ones(5), schedule=np.ones((3, 5)))


def test_unstable_schedule_is_refused_before_integrating(params, mrac_ingredients):
    K, _ = mrac_ingredients
    sched = GainSchedule(0.1, 0.7, np.stack([K, -K]))  # unstable near l = 0.7
    with pytest.raises(UnstableGainError, match="K\\(l\\)"):
        simulate(params, Scenario(K, schedule=sched), 5.0)
    batch = simulate_batch(params, [Scenario(K), Scenario(K, schedule=sched)], 2.0)
    assert batch.status_names == ["ok", "unstable_gain"]


def test_shortest_hoist_duration_meets_the_binding_rate_bound_exactly():
    # inverse of peak_rates: at the shortest duration one bound is met with equality and the
    # other is not exceeded (checked on the dense profile too)
    from jibcrane_core.mathematics.simulate import HoistProfile

    for ld_max, ldd_max in ((0.2609, 2.0218), (5.0, 0.05)):
        T = HoistProfile.shortest_duration(0.1, 0.6, ld_max, ldd_max)
        prof = HoistProfile(0.1, 0.6, 0.0, T)
        ld, ldd = prof.peak_rates
        assert ld <= ld_max * (1 + 1e-12) and ldd <= ldd_max * (1 + 1e-12)
        assert np.isclose(ld, ld_max, rtol=1e-12) or np.isclose(ldd, ldd_max, rtol=1e-12)
        _, ld_t, ldd_t = prof.evaluate(np.linspace(0.0, T, 20001))
        assert np.abs(ld_t).max() <= ld_max * (1 + 1e-9)
        assert np.abs(ldd_t).max() <= ldd_max * (1 + 1e-6)
    assert HoistProfile.shortest_duration(0.3, 0.3, 0.0, 0.0) == 0.0
    with pytest.raises(ValueError, match="ld_max must be > 0"):
        HoistProfile.shortest_duration(0.1, 0.6, 0.0, 1.0)


def test_compile_kernels_reaches_every_driver_and_evaluator_python_calls():
    """``make venv``'s warm-up: each kernel Python calls (the four drivers, every ``eval_*`` of
    the kernel's module, every numpy face ``_map_*`` of the friction laws) is compiled by it,
    so a kernel added without a warm-up call fails here."""
    from jibcrane_core.mathematics import friction
    from jibcrane_core.mathematics.simulate import compile_kernels, rhs

    reached = set(compile_kernels())
    expected = {"adaptive.run_serial", "adaptive.run_batch", "kernel.run_serial",
                "kernel.run_batch"}
    expected |= {f"rhs.{n}" for n in vars(rhs) if n.startswith("eval_")}
    expected |= {f"friction.{n}" for n in vars(friction) if n.startswith("_map_")}
    assert len(expected) == 4 + 5 + 4 and expected <= reached
