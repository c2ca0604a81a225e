"""Plant recovery from a Theorem 1 gain (notebook 07).

Modules: mathematics.gain_fit, mathematics.plant_fit, book.plant_recovery.
"""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from jibcrane_core.book.plant_recovery import (COMMAND, READING_LABELS, check_study_matches,
                                              diagnostics_summary, reading_gain_error)
from jibcrane_core.book.results import read_results

from jibcrane_core.mathematics.printed import PAPER_K, PAPER_Q_DIAG
from jibcrane_core.mathematics.gain_fit import (
    CONVENTIONS,
    FAILURE_RESIDUAL,
    GainConvention,
    GainFitObjective,
    relative_gain_error,
)
from jibcrane_core.mathematics.model import UncertaintyBox
from jibcrane_core.mathematics.model import CraneParameters
from jibcrane_core.mathematics.plant_fit import DiagnosticError, fit_plant, joint_scaling_check

# The hidden plant: not the package default (2.5, 1.0, 25), mass ratio 0.25, k_t/M = 13.3.
HIDDEN = {"m_j": 2.0, "m_p": 0.5, "k_t": 20.0}


def test_fit_recovers_hidden_plant():
    """Synthesise K for a known plant, hide the plant, recover it (gains within 1 %).

    Cheap budget: m_j held at its true value (the joint scale is not identifiable, see
    test_joint_scaling_leaves_K_unchanged), the local stage starts 20 %/15 % away from
    the truth, where the gains are off by > 10 %, and gets 30 syntheses.
    """
    K_hidden, rec = GainFitObjective().gains(HIDDEN["m_j"], HIDDEN["m_p"], HIDDEN["k_t"])
    assert rec["status"] == "ok", rec
    start = {"m_p": 0.6, "k_t": 23.0}
    K_start, _ = GainFitObjective().gains(HIDDEN["m_j"], start["m_p"], start["k_t"])
    assert np.max(np.abs(relative_gain_error(K_start, K_hidden))) > 0.10  # the test can fail

    fit = fit_plant(K_hidden, fixed_m_j=HIDDEN["m_j"], n_sobol=0, x0=start,
                    bounds={"m_p": (0.3, 0.9), "k_t": (12.0, 35.0)},
                    local_max_evaluations=30)
    assert_allclose(fit.K_fit, K_hidden, rtol=0.01)
    assert np.max(np.abs(fit.rel_error)) < 0.01
    # With m_j known the other two parameters are identifiable. The gains are ~4x less
    # sensitive to the mass ratio than to k_t/M (Jacobian singular values 4.3 vs 1.0 at
    # the default plant), so gains within 1 % pin k_t to ~1 % and m_p only to ~5 %.
    assert_allclose(fit.params_fit["k_t"], HIDDEN["k_t"], rtol=0.01)
    assert_allclose(fit.params_fit["m_p"], HIDDEN["m_p"], rtol=0.05)
    assert fit.evaluations <= 30
    assert fit.failures == 0


def test_joint_scaling_leaves_K_unchanged():
    """Congruence T = diag(I_5, s^-1 I_2): (s m_j, s m_p, s k_t) gives the same K."""
    obj = GainFitObjective()
    K1, _ = obj.gains(2.5, 1.0, 25.0)
    K10, _ = obj.gains(25.0, 10.0, 250.0)
    assert_allclose(K10, K1, rtol=1e-4)
    # ... while changing one of them alone does change K (the check is not vacuous).
    K_kt, _ = obj.gains(2.5, 1.0, 30.0)
    assert np.max(np.abs(relative_gain_error(K_kt, K1))) > 0.05


def test_a_diagnostic_that_stops_says_why_and_one_that_runs_says_which_gains_are_tie_break_points():
    """The study records the status of the synthesis that stopped a diagnostic (chapter 7
    says "no tie-break point" or "no certified K" from it); a joint-scaling check that runs
    records per factor whether its K is the tie-break point (Table 7.2's caption)."""
    wide = UncertaintyBox((0.1, 0.7), (-0.2609, 0.2609), (-20.0, 20.0))  # certified infeasible
    with pytest.raises(DiagnosticError) as err:
        joint_scaling_check(CraneParameters(), (10.0,), wide)
    assert err.value.status == "infeasible" and isinstance(err.value, RuntimeError)
    ok = joint_scaling_check(CraneParameters(), (10.0,))
    assert ok["refined"] == [True, True] and ok["factors"] == [1.0, 10.0]


def test_failed_or_rejected_plants_are_finite_penalties():
    """m_p >= m_j is rejected without a solve; a box with no robust controller is a
    penalty, never an exception."""
    obj = GainFitObjective()
    r = obj.residuals(np.log([2.0, 3.0, 25.0]))  # m_p > m_j
    assert_allclose(r, FAILURE_RESIDUAL)
    assert obj.n_rejected == 1 and obj.n_syntheses == 0
    # l'' in +-20: no quadratically stabilising controller over that box (certified infeasible)
    wide = GainFitObjective(box=UncertaintyBox((0.1, 0.7), (-0.2609, 0.2609), (-20.0, 20.0)))
    r = wide.residuals(np.log([2.5, 1.0, 25.0]))
    assert np.all(np.isfinite(r))
    assert_allclose(r, FAILURE_RESIDUAL)
    assert wide.n_failures == 1 and wide.history[-1]["status"] == "infeasible"


def test_conventions_map_weights_and_gains():
    """x_p = S x: Q_SI = S Q S and K_p = K_SI S^-1 (degrees); Q^{1/2} squares eq. (31)."""
    deg = CONVENTIONS["gamma_in_degrees"]
    a = 180.0 / np.pi
    assert_allclose(deg.design_q_diag(PAPER_Q_DIAG),
                    [2000, 500 * a**2, 100, 100 * a**2, 100, 0, 0], rtol=1e-12)
    assert_allclose(deg.to_paper_units([1, 1, 1, 1, 1]), [1, 1 / a, 1, 1 / a, 1], rtol=1e-12)
    flip = CONVENTIONS["gamma_sign_flipped"]
    assert_allclose(flip.to_paper_units([1, 2, 3, 4, 5]), [1, -2, 3, -4, 5])
    assert_allclose(flip.design_q_diag(PAPER_Q_DIAG), PAPER_Q_DIAG)
    assert_allclose(CONVENTIONS["Q_is_sqrt"].design_q_diag(PAPER_Q_DIAG),
                    np.asarray(PAPER_Q_DIAG) ** 2)


def test_relative_gain_error_against_paper():
    assert_allclose(relative_gain_error(PAPER_K), 0.0)
    # (2K - K) / |K| = sign(K): K_I < 0 in eq. (32)
    assert_allclose(relative_gain_error(2 * PAPER_K), [1, 1, 1, 1, -1])
    assert_allclose(relative_gain_error(-PAPER_K), [-2, -2, -2, -2, 2])


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"K_target": [1, 2, 3]}, "K_target"),
        ({"K_target": [0.1, 0.0, 0.1, 0.1, -0.1]}, "K_target"),
        ({"n_sobol": -1}, "n_sobol"),
        ({"n_sobol": 2.5}, "n_sobol"),
        ({"bounds": {"m_j": (2, 1), "m_p": (0.1, 1), "k_t": (1, 10)}}, "reversed"),
        ({"bounds": {"m_j": (1, 3), "m_p": (0.0, 1), "k_t": (1, 10)}}, "m_p"),
        ({"fixed_m_j": 1.0, "bounds": {"m_p": (1.5, 2.0), "k_t": (1, 10)}}, "fixed_m_j"),
        ({"convention": "furlongs"}, "convention"),
        ({"Q_diag": [1, 2, 3]}, "Q_diag"),
        ({"R": 0.0}, "R"),
        ({"gain_weights": [0, 0, 0, 0, 0]}, "gain_weights"),
        ({"n_sobol": 0}, "x0"),
    ],
)
def test_bad_input_is_refused_before_any_solve(kwargs, match):
    with pytest.raises(ValueError, match=match):
        fit_plant(**kwargs)


def test_bad_convention_scale():
    with pytest.raises(ValueError, match="angle_scale"):
        GainConvention("bad", angle_scale=0.0)


CACHE = Path(__file__).resolve().parents[1] / "notebooks" / "data" / "07_plant_fit_cache.json"


def test_committed_cache_is_accepted_for_chapter_7_defaults_only():
    """Notebook 07 (rerun_search=False) accepts its committed cache for its own problem
    (eq. (31), R = 1, the box of eq. (29), m_j = 2.5 kg) and refuses it for any other."""
    study = read_results(CACHE)
    assert study["command"] == COMMAND
    box = UncertaintyBox()
    check_study_matches(study, PAPER_Q_DIAG, 1.0, box, 2.5)
    q = list(PAPER_Q_DIAG)
    q[1] *= 1.001
    for args, match in [((q, 1.0, box, 2.5), "Q_diag"), ((PAPER_Q_DIAG, 2.0, box, 2.5), "R"),
                        ((PAPER_Q_DIAG, 1.0, UncertaintyBox((0.2, 0.7)), 2.5), "l_bounds"),
                        ((PAPER_Q_DIAG, 1.0, box, 3.0), "fixed_m_j")]:
        with pytest.raises(ValueError, match=f"{match}.*rerun it with rerun_search=True"):
            check_study_matches(study, *args)


def test_study_command_line_is_the_book_module():
    """The command recorded in the cache runs (its --help; the study itself takes minutes)."""
    out = subprocess.run([sys.executable, "-m", "jibcrane_core.book.plant_recovery", "--help"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "--out" in out.stdout


def test_study_summaries_read_the_cache():
    """The chapter's summaries of the cached study, recomputed from its raw numbers."""
    study = read_results(CACHE)
    for label in ("default", "best"):
        d = diagnostics_summary(study, label)
        sv = np.array(study["diagnostics"][label]["sensitivity"]["singular_values"])
        assert_allclose(d["singular_values"], sv)
        assert_allclose([d["sv13"], d["sv12"]], [sv[0] / sv[2], sv[0] / sv[1]])
        assert d["max_rel_diff"] == study["diagnostics"][label]["joint_scaling"]["max_rel_diff"]
    main = study["main_fit"]
    assert_allclose(reading_gain_error(main, "K_gamma"), 100 * abs(main["rel_error"]["K_gamma"]))
    assert np.isnan(reading_gain_error({"error": "no certified K"}, "K_xi"))
    assert set(study["conventions"]) | {"SI"} <= set(READING_LABELS)
