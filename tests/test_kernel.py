"""Fixed-step driver (:mod:`jibcrane_core.mathematics.simulate.kernel`): ``h=`` keeps RK4.

The reference numbers below are the step metrics of four 30 s runs at h = 1 ms (stick-slip LQ,
stick-slip + MRAC, eq. (24) literally on the linear plant, tanh) with the breaks of f_c(xi)
moved outside the trolley's travel, computed by the RK4 kernel before the breaks were
located as events, written as hex floats; ``tests/data/reference_runs.npz`` holds the same
runs' samples (every 20th, written by ``tests/data/reference_runs.py`` only when this
machine reproduced that kernel's samples bit for bit). On runs that cross no break the
segment logic must not change them: compared within :data:`REFERENCE_RTOL`, and bit for bit
against the same runs with the segments laid out otherwise (one process). Runs that cross
breaks are checked for convergence instead.
"""

import dataclasses
from pathlib import Path

import control
import numpy as np
import pytest
import scipy.linalg
from numpy.testing import assert_allclose

from jibcrane_core.mathematics.friction import FrictionParameters
from jibcrane_core.mathematics.model import CraneParameters, augmented_state_space
from jibcrane_core.mathematics.simulate import (
    CHANNELS, HoistProfile, Scenario, mrac_setup, simulate, simulate_batch,
)

REFERENCE_METRICS = {
    'settling_time': [float.fromhex('0x1.211eb851eb852p+4'), float.fromhex('0x1.1deb851eb851fp+4'), float.fromhex('0x1.2147ae147ae14p+4'), float.fromhex('0x1.20f5c28f5c28fp+4')],
    'overshoot': [float.fromhex('0x0.0p+0'), float.fromhex('0x0.0p+0'), float.fromhex('0x0.0p+0'), float.fromhex('0x1.678e4c8b26880p-5')],
    'steady_state_error': [float.fromhex('0x1.fd9e202f36400p-11'), float.fromhex('0x1.85ab09c670400p-11'), float.fromhex('0x1.6c9c3da6eb600p-11'), float.fromhex('-0x1.cc3b434179000p-13')],
    'iae': [float.fromhex('0x1.c3113daf78efbp+1'), float.fromhex('0x1.c1a3047e47570p+1'), float.fromhex('0x1.42a88f14f82b7p+1'), float.fromhex('0x1.41d968c561a8cp+1')],
    'peak_gamma': [float.fromhex('0x1.5f19ecbafaa58p-6'), float.fromhex('0x1.5f1981f154b73p-6'), float.fromhex('0x1.f533727288923p-7'), float.fromhex('0x1.f4ec9b4509be9p-7')],
    'residual_swing': [float.fromhex('0x1.2a9cd7b9b8f4ep-14'), float.fromhex('0x1.3b0d4c3c5cf8cp-14'), float.fromhex('0x1.aa56094810af4p-15'), float.fromhex('0x1.977f21f7255eap-15')],
    'peak_u': [float.fromhex('0x1.57abf6bacc680p-3'), float.fromhex('0x1.57ab74e79a6f1p-3'), float.fromhex('0x1.405e0fdce9d80p-3'), float.fromhex('0x1.405c0591afb00p-3')],
}
#: Tolerance of the comparison with the reference, relative to each metric and to the largest
#: magnitude of each run's channel. The runs depend on the machine through the LQR gain and P
#: (LAPACK): with OPENBLAS_CORETYPE unset, Haswell and Prescott on an AVX-512 x86-64 they
#: differ by up to 5.3e-12 (metrics) and 4.3e-12 (samples, W1 and u_ad); with
#: NUMBA_CPU_NAME=generic not at all. 1e-10 leaves a factor of 20; a change of the law is
#: orders of magnitude larger.
REFERENCE_RTOL = 1e-10
REFERENCE_EVERY = 20  # the stored samples: every 20th (0.2 s)
REFERENCE_RUNS = Path(__file__).resolve().parent / "data" / "reference_runs.npz"
REFERENCE_EVENTS = [1, 1, 0, 0]
#: Breaks of f_c(xi) outside the runs' travel, so no run crosses one.
FAR_BREAKS = FrictionParameters(f_c_breaks=(-2.0, -1.0))


def reference_scenario_list(params):
    """The four reference runs' scenarios, the printed breaks of f_c (see the docstring)."""
    Q5 = np.diag([2000.0, 500.0, 100.0, 100.0, 100.0])
    A, B, _, _ = augmented_state_space(params, (0.4, 0.0, 0.0))
    K = control.lqr(A, B, Q5, 1.0)[0][0]
    P = scipy.linalg.solve_continuous_lyapunov((A - B @ K[None]).T, -np.eye(5))
    setup = mrac_setup(params, K, P, error_model="augmented")
    prof = HoistProfile(0.3, 0.6, 1.0, 5.0)
    return [Scenario(K, r=0.7, plant="nonlinear", friction="stick-slip", profile=prof),
            Scenario(K, r=0.7, plant="nonlinear", friction="stick-slip", profile=prof,
                     mrac=setup.with_rates(gamma_s=0.5, sigma=5e-5)),
            Scenario(K, r=0.5, plant="linear", friction="paper", profile=prof),
            Scenario(K, r=0.5, plant="nonlinear", friction="tanh", profile=prof)]


def run_far_from_breaks(params, friction=FAR_BREAKS, scenarios=None):
    """The reference runs with ``friction`` (default: the breaks outside the travel)."""
    scenarios = reference_scenario_list(params) if scenarios is None else scenarios
    far = [dataclasses.replace(sc, friction_params=friction) for sc in scenarios]
    return simulate_batch(params, far, 30.0, h=1e-3, dt_out=0.01)


@pytest.fixture(scope="module")
def reference_scenarios():
    return reference_scenario_list(CraneParameters())


def test_fixed_step_reproduces_the_previous_kernel(params, reference_scenarios):
    b = run_far_from_breaks(params, scenarios=reference_scenarios)
    assert b.info["method"] == "rk4" and list(b.info["n_events"]) == REFERENCE_EVENTS
    met = b.metrics()
    for name, values in REFERENCE_METRICS.items():
        assert_allclose(met[name], values, rtol=REFERENCE_RTOL, atol=0, err_msg=name)
    # the samples too (the current-loop channel, added since, is left out: constant 0
    # without a current loop)
    assert not b.channel("i_loop").any()
    stored = np.load(REFERENCE_RUNS)
    keep = [CHANNELS.index(c) for c in stored["channels"]]
    got, want = b.data[:, keep, ::REFERENCE_EVERY], stored["kernel"]
    assert got.shape == want.shape
    scale = np.abs(want).max(axis=-1, keepdims=True)
    worst = (np.abs(got - want) / np.where(scale > 0, scale, 1.0)).max(axis=(0, 2))
    assert worst.max() <= REFERENCE_RTOL, dict(zip(stored["channels"], worst))


def test_segments_not_crossed_do_not_change_a_bit(params, reference_scenarios):
    """In one process: the same Coulomb level over the whole travel, reached through the last
    segment (breaks below the travel) or the first (breaks above it), gives the same bits."""
    below = run_far_from_breaks(params, scenarios=reference_scenarios)
    levels = FAR_BREAKS.f_c_levels
    above = FrictionParameters(f_c_levels=(levels[2], levels[0], levels[1]),
                               f_c_breaks=(5.0, 6.0))
    b = run_far_from_breaks(params, above, scenarios=reference_scenarios)
    assert list(b.info["n_events"]) == list(below.info["n_events"])
    assert np.array_equal(b.data, below.data)


def test_fixed_step_counts_four_stages_per_step(params, reference_scenarios):
    res = simulate(params, reference_scenarios[0], 2.0, h=1e-3)
    assert res.info["n_steps"] == 2000 and res.info["n_rhs"] == 8000
    assert res.info["n_rejected"] == 0 and res.info["rtol"] is None


def test_runs_crossing_breaks_count_them_and_match_the_refined_step(params, reference_scenarios):
    """The same four runs with the printed breaks: every crossing is an event (stick-slip: one
    stop and the breaks 0.2 m, 0.6 m; eq. (24) and tanh: 0.2 m), and the stick-slip runs at
    1 ms agree with 0.1 ms to round-off level (measured: IAE 4e-14, e_ss 1.4e-11, residual
    swing 6e-11 relative; with the jump of f_c inside a step, 3e-10, 2.5e-7, 1.5e-8)."""
    coarse = simulate_batch(params, reference_scenarios, 30.0, h=1e-3, dt_out=0.01)
    fine = simulate_batch(params, reference_scenarios, 30.0, h=1e-4, dt_out=0.01)
    assert list(coarse.info["n_events"]) == [3, 3, 1, 1] == list(fine.info["n_events"])
    a, b = coarse.metrics(), fine.metrics()
    for name, rtol in (("iae", 1e-12), ("steady_state_error", 1e-9), ("residual_swing", 1e-9),
                       ("peak_gamma", 1e-10)):
        assert_allclose(a[name][:2], b[name][:2], rtol=rtol, atol=0, err_msg=name)


def _sliding_push(params, h, force=3.0, xi0=0.15, v0=0.1, t_final=1.0):
    """A constant motor force on a trolley sliding at ``v0`` from ``xi0``, fixed rope: it
    crosses 0.2 m (f_c 2.2 -> 4.2 N > force) and comes to rest there (2 events)."""
    sc = Scenario(K=[0, 0, 0, 0, -1.0], r=xi0, plant="nonlinear", friction="stick-slip",
                  profile=HoistProfile.constant(0.4), x0=[xi0, 0, v0, 0, force / params.k_t])
    return simulate(params, sc, t_final, check_gain=False, dt_out=0.04, h=h)


def test_fixed_step_converges_at_fourth_order_across_a_break(params):
    """Halving h divides the change of the final position by 2^4 (measured orders 4.01, 4.00;
    with the jump inside a step it was 1.00)."""
    runs = [_sliding_push(params, h) for h in (4e-3, 2e-3, 1e-3)]
    assert all(r.info["n_events"] == 2 for r in runs)
    assert all(0.2 <= r["xi"][-1] < 0.21 and r["mode"][-1] == 0 for r in runs)
    x = np.array([r["xi"][-1] for r in runs])
    order = np.log2(abs(x[0] - x[1]) / abs(x[1] - x[2]))
    assert 3.7 < order < 4.3, order
