"""Chapter 5's design and runs (jibcrane_core.book.chapter5, chapter5_runs, chapter5_figures):
every documented choice runs, the runs agree with each other and with direct runs, one claim
rule, bad input refused before any work."""

import itertools
from dataclasses import replace

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from numpy.testing import assert_allclose  # noqa: E402

from jibcrane_core.book import chapter5, chapter5_runs as runs  # noqa: E402
from jibcrane_core.book import chapter5_figures as ch5fig  # noqa: E402
from jibcrane_core.book import studies  # noqa: E402
from jibcrane_core.mathematics import printed, simulate as sim  # noqa: E402
from jibcrane_core.mathematics.checks import (ERROR_MODEL_CHOICES, FRICTION_CHOICES,  # noqa: E402
                                              PLANT_CHOICES)

T_SHORT = 1.0  # [s]: every choice runs; the agreement checks do not need the full 30 s
GIVEN = [0.2, -0.1, 0.2, 0.15, -0.04]  # stabilising, A_m Hurwitz for both error models
GAINS = ("synthesized", "paper", GIVEN)


@pytest.fixture(scope="module")
def designs():
    """One design per (gain, error model) at a 2 s horizon (plant and friction do not enter)."""
    return {(str(g), em): chapter5.design(gain=g, error_model=em, t_final=T_SHORT)
            for g, em in itertools.product(GAINS, ERROR_MODEL_CHOICES)}


def test_every_documented_choice_runs(designs):
    """plant x friction x gain x error model x extra_studies: runs, verdict and record."""
    for (g, em), base in designs.items():
        for plant, friction, extra in itertools.product(PLANT_CHOICES, FRICTION_CHOICES,
                                                        (True, False)):
            d = replace(base, parameters={**base.parameters, "plant": plant,
                                          "friction": friction, "extra_studies": extra})
            res = runs.run_chapter5(d, extra)
            text, numbers = runs.verdict(res)
            rec = runs.record(res)
            assert numbers["nb05-verdict"] in ("holds", "does not hold"), (g, em)
            assert rec["claim_holds_at_run_values"] == (numbers["nb05-verdict"] == "holds")
            assert (rec["gamma_s_study"] is None) == (not extra)
            assert rec["parameters"]["plant"] == numbers["nb05-plant"] == plant
            assert rec["parameters"]["friction"] == numbers["nb05-friction"] == friction
            assert text.startswith("**Verdict for this run**")
            if extra:
                assert set(rec["gamma_s_study"]["cases"]) == {f"{n}/{m}" for n, m in d.setups}


def test_figures_and_tables_draw_for_extreme_choices(designs):
    for key, plant, friction, extra in [(("synthesized", "paper"), "nonlinear", "stick-slip", True),
                                        ((str(GIVEN), "augmented"), "linear", "none", True),
                                        (("paper", "paper"), "linear", "tanh", False)]:
        base = designs[key]
        d = replace(base, parameters={**base.parameters, "plant": plant, "friction": friction})
        res = runs.run_chapter5(d, extra)
        figures = [ch5fig.figs34_figure(res), ch5fig.detail_figure(res)]
        tables = [ch5fig.gains_table(d), ch5fig.metrics_table(res), ch5fig.verdict_table(res)]
        if extra:
            figures += [ch5fig.gamma_study_figure(res), ch5fig.drift_figure(res),
                        ch5fig.friction_laws_figure(res)]
            tables += [ch5fig.support_table(res), ch5fig.friction_laws_table(res)[0],
                       ch5fig.law_mrac_table(res), ch5fig.normalisation_runs_table(res)]
        rows = [t.data.count("\n* - ") - 1 for t in tables]  # list-table rows after the header
        assert rows[1] == 3 + extra  # LQ, printed rate, no friction (+ best)
        assert rows[2] == 2 + extra  # the verdict: LQ, printed (+ best)
        assert all(n > 0 for n in rows)
        assert all(":name: tbl-nb05-" in t.data for t in tables)
        for fig in figures:
            plt.close(fig)


def test_runs_agree_with_each_other_and_with_direct_runs(designs):
    """The figure's and the study's run at the printed rate are the run of Figs. 3-4, and each
    is `simulate.simulate` of the same scenario alone; a stuck trolley does not move."""
    d = designs[("synthesized", "paper")]
    res = runs.run_chapter5(d, True)
    exp = res.experiment
    alone = sim.simulate(d.plant, d.scenario(d.setup), T_SHORT, h=chapter5.STEP).metrics()
    for m in sim.METRIC_NAMES:
        assert_allclose(exp.metrics["lq_mrac"][m], alone[m], rtol=1e-12)
        assert_allclose(res.figures.metrics["synthesized"]["lq_mrac"][m], alone[m], rtol=1e-12)
    j = int(np.argmin(np.abs(res.study.gamma_s - printed.PAPER_GAMMA_S)))
    assert_allclose(res.study.gamma_s[j], printed.PAPER_GAMMA_S, rtol=1e-12)
    k = res.study.row(("synthesized", "paper"))
    assert_allclose(res.study.metrics["iae"][k, j], alone["iae"], rtol=1e-12)
    stuck = exp.runs.channel("mode")[0] == 0
    assert stuck.any() and np.all(exp.runs.channel("xi_d")[0][stuck] == 0.0)


def test_one_claim_rule_with_the_five_percent_threshold():
    """`claim` is `claim_support` on |MRAC| / |LQ|: 3 % lower IAE is not support, 6 % is."""
    lq = {"iae": 2.0, "steady_state_error": -0.02, "residual_swing": 1e-3}
    for gain, expected in ((0.97, False), (0.94, True)):
        mrac = {"iae": gain * 2.0, "steady_state_error": 0.01, "residual_swing": 0.9e-3}
        c = chapter5.claim(mrac, lq)
        assert_allclose([c["iae_ratio"], c["ess_ratio"], c["swing_ratio"]], [gain, 0.5, 0.9])
        assert bool(c["supported"]) is expected and not c["inert"]
    assert not chapter5.claim({**lq, "iae": 1.0}, lq, ok=False)["supported"]
    c = chapter5.claim({**lq, "iae": 2.01}, lq)
    assert bool(c["inert"]) and not c["supported"]


def test_claim_parts_words_the_ratios_and_agree_with_the_rule():
    """`claim_parts` is `claim` plus the transient swing and the current, worded from them."""
    lq = {"iae": 2.0, "steady_state_error": -0.02, "residual_swing": 1e-3, "peak_gamma": 0.03,
          "peak_u": 0.2}
    mrac = {"iae": 1.0, "steady_state_error": 0.001, "residual_swing": 1e-4, "peak_gamma": 0.06,
            "peak_u": 0.2}
    c = chapter5.claim_parts(mrac, lq)
    rule = chapter5.claim(mrac, lq)
    assert c["supported"] == bool(rule["supported"]) and c["label"] == "supported"
    assert_allclose([c["peak_swing_ratio"], c["peak_current_ratio"], c["iae_change_pct"]],
                    [2.0, 1.0, -50.0])
    assert c["converges"] and c["residual_suppressed"]
    assert "transient swing larger ×2" in c["text"] and "peak current unchanged" in c["text"]
    assert c["text"].startswith("IAE −50 %")
    worse = chapter5.claim_parts({**mrac, "residual_swing": 2e-3}, lq)
    assert worse["label"] == "not supported" and "residual swing larger ×2" in worse["text"]
    assert chapter5.claim_parts(mrac, lq, ok=False)["label"] == "run failed"


def test_normalisation_runs_against_direct_runs(designs):
    """Our row's run is the chapter's LQ + MRAC run; the mA row (P / 1e6) is the run with
    gamma_s / 1e6 and our P; the verdict glues the signed IAE change of the printed rate."""
    d = designs[("synthesized", "paper")]
    res = runs.run_chapter5(d, True)
    norm = res.normalisations
    names = [r["normalisation"] for r in norm.rows]
    for m in sim.METRIC_NAMES:
        assert_allclose(norm.metrics[0][m], res.experiment.metrics["lq_mrac"][m], rtol=1e-12)
    slow = sim.simulate(d.plant, d.scenario(d.setup.with_rates(d.parameters["gamma_s"] / 1e6)),
                        T_SHORT).metrics()
    j = names.index("u in 1/1000 A")
    assert_allclose(norm.metrics[j]["iae"], slow["iae"], rtol=1e-9)
    _, numbers = runs.verdict(res)
    lq, mrac = res.experiment.metrics["lq"], res.experiment.metrics["lq_mrac"]
    assert_allclose(numbers["nb05-iae-change-printed-pct"], 100 * (mrac["iae"] / lq["iae"] - 1),
                    rtol=1e-12)
    assert numbers["nb05-normalisations-n"] == len(names) - 1
    n_sup = sum(c["label"] == "supported" for c in norm.parts[1:])
    assert numbers["nb05-normalisations-supported-n"] == n_sup


def test_chapter_verdict_follows_the_study_rule_at_the_printed_rate(designs):
    """The verdict equals the gamma_s study's `supported` at the printed rate (one rule)."""
    for key in [("synthesized", "paper"), ("paper", "augmented")]:
        res = runs.run_chapter5(designs[key], True)
        j = int(np.argmin(np.abs(res.study.gamma_s - printed.PAPER_GAMMA_S)))
        k = res.study.row((designs[key].gain_name, key[1]))
        assert res.experiment.claim["supported"] == bool(res.study.supported[k, j])


def test_studies_build_chapter_5s_design():
    """`studies.chapter5_point` is chapter 5's design of the chapter's gain (same K, P, setups),
    and `mrac_gains` flags what chapter 5's study flags."""
    point = studies.chapter5_point(t_final=T_SHORT)
    full = chapter5.design(t_final=T_SHORT)
    assert_allclose(point.K, full.K, rtol=0)
    for em in ERROR_MODEL_CHOICES:
        assert_allclose(point.mrac[em].P, full.setups[("synthesized", em)].P, rtol=0)
    mg = studies.mrac_gains(runs.GAMMA_GRID, [printed.PAPER_SIGMA], progress=False,
                            t_final=T_SHORT)
    study = runs.gamma_study(full)
    for em in ERROR_MODEL_CHOICES:
        sub = mg[mg.error_model == em].sort_values("gamma_s")
        k = study.row(("synthesized", em))
        assert list(sub.supported) == list(study.supported[k])
        assert_allclose(sub.mrac_iae, study.metrics["iae"][k], rtol=1e-12)


def test_literal_eq24_creep_is_the_steps_and_the_consistent_solution_holds(designs):
    """`literal_creep`: the displacement under eq. (24) taken literally is first order in h; the
    same push under the stick-slip law (the consistent solution) leaves the trolley exactly
    still; `creep_text` states the measured numbers and the measured direction."""
    d = designs[("synthesized", "paper")]
    c = chapter5.literal_creep(d)
    assert c.push < min(c.f_s, c.f_c)  # the Filippov solution of eq. (24) is rest
    assert abs(c.displacement[0]) > 1e-4
    assert_allclose(c.displacement[0] / c.displacement[1], 10.0, rtol=0.05)  # h ratio 10
    assert_allclose(c.order, 1.0, atol=0.03)
    held = sim.Scenario(K=[0, 0, 0, 0, -1.0], r=0.0, plant=d.parameters["plant"],
                        friction="stick-slip", friction_params=d.friction_params,
                        profile=sim.HoistProfile.constant(d.profile.l_start),
                        x0=[0, 0, 0, 0, c.push / d.plant.k_t])
    still = sim.simulate(d.plant, held, c.t_final, h=c.steps[0], check_gain=False)
    assert np.all(still["xi"] == 0.0) and np.all(still["xi_d"] == 0.0)
    text, numbers = chapter5.creep_text(c)
    assert numbers["nb05-creep-mm-coarse"] == 1e3 * abs(c.displacement[0])
    assert numbers["nb05-creep-mm-fine"] == 1e3 * abs(c.displacement[1])
    assert f"by {1e3 * abs(c.displacement[0]):.2g} mm" in text and "first order" in text
    assert numbers["nb05-creep-direction"] == ("forwards" if c.displacement[0] > 0
                                               else "backwards")
    above = replace(c, push=1.5 * c.f_c)
    assert "even the consistent solution moves" in chapter5.creep_text(above)[0]
    none = chapter5.literal_creep(chapter5.design(friction_scale=0.0, t_final=T_SHORT))
    assert none.displacement == (0.0, 0.0) and np.isnan(none.order)
    assert "no creep to measure" in chapter5.creep_text(none)[0]


def test_bad_input_is_refused_before_any_work(no_heavy_work):
    cases = [
        (dict(r=0.0), "r must be non-zero"),
        (dict(t_final=2.0005), "t_final must be a multiple"),
        (dict(hoist_duration=0.5), "hoist_duration \\(too short"),
        (dict(gain=[-0.1127, -0.2957, -0.1228, -0.1327, 0.0236]), "gain: K="),
        (dict(friction="coulomb"), "friction must be one of"),
        (dict(gama_s=1.0), "gama_s is not a parameter of chapter 5"),
    ]
    for params, message in cases:
        with pytest.raises(ValueError, match=message):
            chapter5.design(**params)
