"""Friction laws of eqs. (24), (36) and the stick-slip behaviour of the closed-loop kernel."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from jibcrane_core.mathematics.friction import (
    FrictionParameters, breakaway_threshold, check_friction_model, coulomb_coefficient,
    coulomb_scalar, kinetic_friction, paper_friction, tanh_scalar,
)
from jibcrane_core.mathematics.printed import PAPER_F_C_LEVELS
from jibcrane_core.mathematics.simulate import HoistProfile, Scenario, simulate

from .test_simulate import mrac_ingredients  # noqa: F401  (shared fixture)

FR = FrictionParameters()


def test_coulomb_profile_is_eq36_with_negative_extension():
    assert tuple(FR.f_c_levels) == PAPER_F_C_LEVELS  # the default is eq. (36) as printed
    xi = np.array([-0.5, 0.0, 0.1999, 0.2, 0.4, 0.6, 0.6001, 2.0])
    assert_allclose(coulomb_coefficient(FR, xi), [2.2, 2.2, 2.2, 4.2, 4.2, 4.2, 3.2, 3.2],
                    rtol=0, atol=0)
    assert coulomb_coefficient(FR, 0.3) == 4.2


def test_sliding_and_literal_laws_match_hand_formulas():
    xi = np.array([0.1, 0.3, 0.7, 0.3])
    v = np.array([0.2, -0.1, 0.05, 0.0])
    fc = np.array([2.2, 4.2, 3.2, 4.2])
    assert_allclose(kinetic_friction(FR, xi, v), 6.2 * v + np.sign(v) * fc, rtol=1e-15)
    # eq. (24) at rest: sgn(I_j) f_s whatever the magnitude of the push
    assert_allclose(paper_friction(FR, xi, v, -0.01), np.r_[6.2 * v[:3] + np.sign(v[:3]) * fc[:3],
                                                           -2.3], rtol=1e-15)
    assert paper_friction(FR, 0.3, 0.0, 0.0) == 0.0
    fr = FR.as_array()  # the kernel's regularised law, point by point
    tanh_law = [tanh_scalar(fr, coulomb_scalar(fr, x), u, 1e-3) for x, u in zip(xi, v)]
    assert_allclose(tanh_law, 6.2 * v + np.tanh(v / 1e-3) * fc, rtol=1e-15)
    assert_allclose(breakaway_threshold(FR, [0.1, 0.3, 0.7]), [2.3, 4.2, 3.2], rtol=0)


def test_friction_parameters_and_model_names_are_validated():
    with pytest.raises(ValueError, match="f_v"):
        FrictionParameters(f_v=-1.0)
    with pytest.raises(ValueError, match="friction must be one of"):
        check_friction_model("friction", "coulomb")
    with pytest.raises(ValueError, match="friction_scale"):
        FR.scaled(-0.5)
    assert FR.scaled(2.0).f_c_levels == (4.4, 8.4, 6.4)


def _push(params, force, xi0=0.0, t_final=2.0, friction="stick-slip", mrac=None, h=None):
    """Constant motor force: u = -K x~ with K = [0,0,0,0,-1], z(0) = u0, r = xi0 (z stays at u0
    while the trolley is still), fixed rope."""
    u0 = force / params.k_t
    sc = Scenario(K=[0, 0, 0, 0, -1.0], r=xi0, plant="nonlinear", friction=friction,
                  profile=HoistProfile.constant(0.4), x0=[xi0, 0, 0, 0, u0])
    return simulate(params, sc, t_final, check_gain=False, dt_out=0.01, h=h)


@pytest.mark.parametrize("xi0, below, above", [(0.0, 0.9 * 2.3, 1.1 * 2.3),
                                               (0.4, 0.99 * 4.2, 1.05 * 4.2)],
                         ids=["f_c<f_s segment", "f_c>f_s segment"])
def test_constant_push_below_threshold_stays_exactly_still_above_moves(params, xi0, below, above):
    still = _push(params, below, xi0)
    assert np.all(still["xi"] == xi0) and np.all(still["xi_d"] == 0.0)  # exact, not approximate
    assert np.all(still["mode"] == 0)
    assert_allclose(still["friction"], below, rtol=1e-12)  # friction balances the push
    moving = _push(params, above, xi0)
    assert moving["xi"][-1] - xi0 > 1e-3
    assert np.all(np.diff(moving["xi"]) >= 0)


@pytest.mark.parametrize("xi0", [0.4, 0.2, 0.6], ids=["inside", "lower break", "upper break"])
def test_push_between_fs_and_fc_does_not_chatter(params, xi0):
    # f_s < push < f_c on the middle segment: the trolley would break free and be stopped
    # at once by the larger kinetic friction. The Filippov choice keeps it at rest, with
    # no event cascade. On the breaks themselves the middle level holds (closed, as printed).
    res = _push(params, 3.5, xi0, t_final=1.0)
    assert np.all(res["xi_d"] == 0.0)
    assert res.info["n_events"] == 0 and res.info["event_cap_hits"] == 0


def test_just_past_the_upper_break_the_same_push_moves_the_trolley(params):
    res = _push(params, 3.5, 0.6 + 1e-9, t_final=1.0)  # f_c = 3.2 N < 3.5 N there
    assert res["xi"][-1] - 0.6 > 1e-3


@pytest.mark.parametrize("friction, events", [("stick-slip", 2), ("tanh", 1)])
def test_sliding_across_a_break_reports_it_and_switches_level_there(params, friction, events):
    """Sliding from 0.15 m at 0.1 m/s under 3 N: the Coulomb level is 2.2 N up to the crossing
    of 0.2 m and 4.2 N from it (an event, in n_events), then the stick-slip trolley stops
    (4.2 N > 3 N: a second event) a few mm past the break; tanh's 1 mm/s scale makes
    tanh(xi'/v_eps) = 1 to double precision while it slides at >= 0.04 m/s."""
    sc = Scenario(K=[0, 0, 0, 0, -1.0], r=0.15, plant="nonlinear", friction=friction,
                  profile=HoistProfile.constant(0.4), x0=[0.15, 0, 0.1, 0, 3.0 / params.k_t])
    res = simulate(params, sc, 1.0, check_gain=False, dt_out=1e-3)
    assert res.info["n_events"] == events and res.info["event_cap_hits"] == 0
    xi, v = res["xi"], res["xi_d"]
    fc = res["friction"] - FR.f_v * v  # the Coulomb part of the recorded friction
    moving = v > 0.04
    before, after = moving & (xi < 0.2), moving & (xi >= 0.2)
    assert before.sum() > 100 and after.sum() > 5
    assert_allclose(fc[before], 2.2, rtol=1e-12)
    assert_allclose(fc[after], 4.2, rtol=1e-12)
    if friction == "stick-slip":
        assert res["mode"][-1] == 0 and 0.2 < xi[-1] < 0.21 and v[-1] == 0.0


def test_literal_eq24_drift_is_first_order_in_the_step(params):
    # Under eq. (24) taken literally a push below f_s moves a resting trolley in a fixed-step
    # simulation, by an amount proportional to h (measured: 4.6e-4 m in 1 s at h = 1 ms,
    # 4.6e-5 m at 0.1 ms): the velocity chatters about 0, a sliding mode whose exact
    # (Filippov) solution holds the trolley (error control: 4.4e-8 m, but ~1e7 steps in 1 s).
    drift = {h: abs(_push(params, 0.5 * 2.3, 0.0, t_final=1.0, friction="paper", h=h)["xi"][-1])
             for h in (1e-3, 1e-4)}
    assert drift[1e-3] > 1e-4
    assert_allclose(drift[1e-3] / drift[1e-4], 10.0, rtol=0.05)  # first order in h


def test_friction_never_does_positive_work_while_sliding(params, mrac_ingredients):
    K, setup = mrac_ingredients
    for plant in ("linear", "nonlinear"):
        sc = Scenario(K, r=0.5, plant=plant, mrac=setup.with_rates(gamma_s=1.0, sigma=0.0))
        res = simulate(params, sc, 15.0, dt_out=0.001)
        sliding = res["mode"] != 0
        assert sliding.sum() > 100 and (~sliding).sum() > 0  # both regimes visited
        power = -res["friction"] * res["xi_d"]  # power delivered by friction to the trolley
        assert np.all(power[sliding] <= 0.0)
        assert np.all(res["xi_d"][~sliding] == 0.0)
        # while stuck, |friction| stays within the break-away threshold
        thr = breakaway_threshold(FR, res["xi"])
        assert np.all(np.abs(res["friction"][~sliding]) <= thr[~sliding] * (1 + 1e-12))


def test_tanh_regularisation_error_shrinks_with_its_velocity_scale(params, mrac_ingredients):
    K, _ = mrac_ingredients
    exact = simulate(params, Scenario(K, r=0.5, plant="linear", friction="stick-slip"), 6.0,
                     h=1e-4, dt_out=0.01)
    errors = []
    for v_eps in (1e-2, 1e-3, 1e-4):
        reg = simulate(params, Scenario(K, r=0.5, plant="linear", friction="tanh", v_eps=v_eps),
                       6.0, h=1e-4, dt_out=0.01)
        errors.append(np.abs(reg.x_p - exact.x_p).max())
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-3
