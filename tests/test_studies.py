"""The studies of chapter 6 (jibcrane_core.book.studies): chapter 5's design, rows against direct
runs, seeded draws, validation before work, in-process = Dask, a killed worker loses nothing."""

import ast
import json
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from jibcrane_core.mathematics import simulate as sim
from jibcrane_core.mathematics.model import CraneParameters
from jibcrane_core.book import chapter5, studies, study_summaries

REPO = Path(__file__).resolve().parent.parent


def _parameters_cell(pattern):
    nb = json.loads(next((REPO / "notebooks").glob(pattern)).read_text())
    cell = next(c for c in nb["cells"] if "parameters" in c["metadata"].get("tags", []))
    tree = ast.parse("".join(cell["source"]))
    return {n.targets[0].id: ast.literal_eval(n.value) for n in tree.body
            if isinstance(n, ast.Assign)}


def test_defaults_are_chapter_5s_parameters_cell():
    cell = _parameters_cell("05_*.ipynb")
    assert {k: v for k, v in cell.items() if k in chapter5.CHAPTER5_DEFAULTS} == \
        chapter5.CHAPTER5_DEFAULTS
    assert set(cell) - set(chapter5.CHAPTER5_DEFAULTS) <= {"extra_studies", "results_path"}
    assert studies.CHAPTER5_DEFAULTS is chapter5.CHAPTER5_DEFAULTS  # one home


def test_mrac_gains_rows_equal_direct_single_runs():
    """A row of the batch study equals `simulate.simulate` of the same scenario, run alone."""
    mg = studies.mrac_gains([5.5e-5, 5.5], [5e-5], ["paper"], progress=False, t_final=10.0)
    assert len(mg) == 2 and list(mg.gamma_s) == [5.5e-5, 5.5]
    short = studies.chapter5_point(t_final=10.0)
    lq = sim.simulate(short.plant, short.scenario(None), 10.0, h=studies.STEP).metrics()
    for _, row in mg.iterrows():
        mrac = short.mrac["paper"].with_rates(row.gamma_s, 5e-5)
        alone = sim.simulate(short.plant, short.scenario(mrac), 10.0, h=studies.STEP).metrics()
        for m in sim.METRIC_NAMES:
            assert_allclose(row[f"mrac_{m}"], alone[m], rtol=1e-12)
            assert_allclose(row[f"lq_{m}"], lq[m], rtol=1e-12)
        assert_allclose(row.iae_ratio, alone["iae"] / lq["iae"], rtol=1e-12)
    # the flags follow claim_support on the ratios (chapter 5 judges with the same rule,
    # tests/test_chapter5.py)
    sup, inert = sim.claim_support(mg.iae_ratio, mg.ess_ratio, mg.swing_ratio)
    assert list(mg.supported) == list(sup) and list(mg.inert) == list(inert)


def test_qr_scaling_R_and_Q_scale_together():
    """Theorem 1 depends on Q/R only: (c Q, c R) gives the same K (an invariance)."""
    Q = np.array(studies.CHAPTER5_DEFAULTS["Q_diag"])
    qr = studies.qr_scaling([tuple(Q), tuple(10.0 * Q)], [1.0, 10.0], progress=False)
    assert qr.certified.all() and len(qr) == 4
    K = qr.set_index(["Q_xi", "R"])[[f"K_{j}" for j in range(1, 6)]]
    assert_allclose(K.loc[(2000.0, 1.0)], K.loc[(20000.0, 10.0)], rtol=1e-4)
    assert not np.allclose(K.loc[(2000.0, 1.0)], K.loc[(2000.0, 10.0)], rtol=1e-4)


def test_bad_input_is_refused_before_any_work(no_heavy_work):
    cases = [
        (lambda: studies.mrac_gains([1e-3], [-1.0]), "sigma_values\\[0\\] must be >= 0"),
        (lambda: studies.mrac_gains([1e-3], [0.0], gamma_s=1.0), "gamma_s is varied"),
        (lambda: studies.mrac_gains([], [0.0]), "gamma_s_values must not be empty"),
        (lambda: studies.friction_level([1.0], R=-1.0), "R must be > 0"),
        (lambda: studies.friction_level([1.0], Rr=1.0), "Rr is not a parameter"),
        (lambda: studies.friction_level([1.0], plants=["stiff"]), "plants\\[0\\]"),
        (lambda: studies.friction_monte_carlo(0, 1), "n must be an integer >= 1"),
        (lambda: studies.friction_monte_carlo(3, -1), "seed must be"),
        (lambda: studies.friction_monte_carlo(3, 1, spread=1.5), "spread must be < 1"),
        (lambda: studies.friction_monte_carlo(3, 1, hoist_duration=0.1),
         "hoist_duration \\(too short"),
        (lambda: studies.qr_scaling(R_values=[0.0]), "R must be > 0"),
        (lambda: studies.qr_scaling(gamma_s=1.0), "gamma_s is not a parameter of qr_scaling"),
        # issue 32 item 4: every public function of the module names its bad argument
        (lambda: studies.qr_scaling(progress="x"), "progress must be True or False"),
        (lambda: studies.mrac_gains([1.0], [0.0], progress="x"), "progress must be"),
        (lambda: studies.friction_monte_carlo(3, 1, progress=1), "progress must be"),
        (lambda: studies.friction_monte_carlo(3, 1, plant_spread=1.0),
         "plant_spread must be < 1"),
        (lambda: studies.friction_monte_carlo(3, 1, plant_spread="x"), "plant_spread must be"),
        (lambda: studies.claim_counts("x"), "frame must be a study's pandas DataFrame"),
        (lambda: studies.claim_counts(pd.DataFrame({"a": [1]}), by="zz"), "by must be a column"),
        (lambda: studies.mrac_gains_summary("x", 1.0, 1.0), "frame must be"),
        (lambda: studies.mrac_gains_summary(pd.DataFrame({"a": [1]}), 1.0, 1.0),
         "frame has no column 'error_model'"),
        (lambda: studies.mrac_gains_sentence("paper", "x"), "summary must be"),
        (lambda: studies.friction_curve("x", "linear", 1.0, "iae"), "frame must be"),
        (lambda: studies.friction_curve(pd.DataFrame(
            {"plant": ["linear"], "gamma_s": [1.0], "friction_scale": [1.0]}), "stiff", 1.0,
            "gamma_s"), "plant must be one of"),
        (lambda: studies.friction_curve(pd.DataFrame(
            {"plant": ["linear"], "gamma_s": [1.0], "friction_scale": [1.0]}), "linear", 1.0,
            "zz"), "column must be a column"),
        (lambda: studies.iae_change_percent("x"), "iae_ratio must be"),
        (lambda: studies.rate_list(5), "values must be a list"),
        (lambda: studies.q_variants(5), "Q_diag"),
        (lambda: studies.mismatch_bins([]), "mismatch must be"),
    ]
    for call, message in cases:
        with pytest.raises(ValueError, match=message):
            call()


def test_monte_carlo_draws_are_seeded_within_their_ranges_and_outside_box_reported():
    a = studies.friction_monte_carlo(6, 7, progress=False, t_final=2.0, chunk_size=4)
    b = studies.friction_monte_carlo(6, 7, progress=False, t_final=2.0, chunk_size=1)
    pd.testing.assert_frame_equal(a, b)  # chunking does not change anything
    # one chunk runs on every numba thread, several chunks on a thread each: the same frame
    one = studies.friction_monte_carlo(6, 7, progress=False, t_final=2.0, chunk_size=6)
    pd.testing.assert_frame_equal(a, one)
    c = studies.friction_monte_carlo(6, 8, progress=False, t_final=2.0)
    assert not np.allclose(a.f_v, c.f_v)
    nominal = studies.CHAPTER5_DEFAULTS
    levels = np.array(nominal["f_c_levels"])
    draws = a[["f_v", "f_s", "f_c_0", "f_c_1", "f_c_2"]].to_numpy()
    centre = np.r_[nominal["f_v"], nominal["f_s"], levels]
    assert np.all(np.abs(draws / centre - 1) <= 0.3)
    assert a.hoist_l_end.between(0.3, 0.7).all() and a.hoist_duration.between(4.5, 8.0).all()
    # 0.6 m in 1 s: |l'| = 1.125 m/s, outside the box of eq. (29): reported, not simulated
    d = studies.friction_monte_carlo(3, 1, progress=False, t_final=2.0,
                                     hoist_duration_range=(1.0, 1.0),
                                     hoist_l_end_range=(0.7, 0.7))
    assert (d.status == "outside box").all() and d.error.str.contains("hoist_").all()
    assert "mrac_iae" not in d and len(d) == 3


def test_monte_carlo_draws_half_each_direction_and_cranes_within_the_spread():
    """Directions half each; m_j, m_p, k_t within +-plant_spread, m_j > m_p; the profile
    goes the drawn way between hoist_l_start and the far length; plant_spread 0: the design."""
    mc = studies.friction_monte_carlo(7, 11, progress=False, t_final=1.0, plant_spread=0.3)
    assert (mc.direction == "hauling_up").sum() == 3 and (mc.direction == "lowering").sum() == 4
    design = np.array([2.5, 1.0, 25.0])
    cranes = mc[["m_j", "m_p", "k_t"]].to_numpy()
    assert np.all(np.abs(cranes / design - 1) <= 0.3) and (mc.m_j > mc.m_p).all()
    assert_allclose(mc.mismatch, np.max(np.abs(cranes / design - 1), axis=1), rtol=1e-12)
    up = mc.direction == "hauling_up"
    assert (mc.l_start[up] > mc.l_end[up]).all() and (mc.l_start[~up] < mc.l_end[~up]).all()
    assert_allclose(np.maximum(mc.l_start, mc.l_end), mc.hoist_l_end)
    assert np.allclose(np.minimum(mc.l_start, mc.l_end), 0.1)
    # the friction and profile draws do not depend on the crane draws after them
    same = studies.friction_monte_carlo(7, 11, progress=False, t_final=1.0, plant_spread=0.0)
    assert_allclose(same[["f_v", "f_s", "hoist_l_end"]], mc[["f_v", "f_s", "hoist_l_end"]])
    assert (same.m_j == 2.5).all() and (same.k_t == 25.0).all() and (same.mismatch == 0).all()
    # a light trolley: cranes with m_j <= m_p are drawn again, never kept
    light = studies.friction_monte_carlo(20, 2, progress=False, t_final=1.0, plant_spread=0.5,
                                         m_j=1.5, m_p=1.0)
    assert (light.m_j > light.m_p).all() and light.m_j.min() < 1.0 * 1.5 - 0.3  # redrawn


def test_mismatch_bins_and_the_monte_carlo_sentence_cases():
    labels, order = studies.mismatch_bins([0.0, 0.1, 0.2, 0.3, 0.1])
    assert order == ["0–10 %", "10–20 %", "20–30 %"] and labels[0] == "0–10 %"
    assert labels[-1] == "10–20 %" and labels[3] == "20–30 %"
    assert studies.mismatch_bins([0.0, 0.0]) == (["0 %", "0 %"], ["0 %"])
    # two close draws (a 2-scenario re-run): edges that round alike get more digits
    labels, order = studies.mismatch_bins([0.166, 0.174], n_bins=3)
    assert len(set(order)) == len(order) and all(a != b for a, b in (
        o.removesuffix(" %").split("–") for o in order)), order

    def counts(keys, support, n, left=0, failed=0):
        return pd.DataFrame([{"gamma_s": 5.5, "key": k, "n": n, "failed": failed,
                              "supported_inside_theorem2_box": s_, "left_theorem2_box": left}
                             for k, s_ in zip(keys, support)]).set_index(["gamma_s", "key"])

    dirs = counts(["lowering", "hauling_up"], [2, 4], 4)
    text, parts = studies.monte_carlo_sentence(dirs, counts(["a", "b"], [4, 1], 4), 5.5,
                                               ["a", "b"])
    assert parts["trend"] == "falls"
    assert "lowered, the claim is supported inside the Theorem 2 box in 2 of 4 scenarios;" in text
    assert "hauled up, in all 4 scenarios." in text
    assert studies.monte_carlo_sentence(dirs, counts(["a", "b"], [1, 1], 4), 5.5,
                                        ["a", "b"])[1]["trend"] == "does not change"
    assert studies.monte_carlo_sentence(dirs, counts(["a", "b", "c"], [1, 3, 2], 4), 5.5,
                                        ["a", "b", "c"])[1]["trend"] == "is not monotonic"
    one = studies.monte_carlo_sentence(dirs, counts(["a"], [1], 4), 5.5, ["a", "b"])
    assert one[1]["trend"] == "not measured" and one[1]["b"] == "no scenario"
    boxed = studies.monte_carlo_sentence(counts(["lowering"], [0], 3, left=2, failed=1),
                                         counts(["a", "b"], [0, 0], 3), 5.5, ["a", "b"])[0]
    assert ("none of the 4 scenarios (of these, 2 left the box, 1 failed and 1 stayed inside "
            "it without supporting the claim);") in boxed
    assert "hauled up, in no scenario." in boxed


@pytest.mark.parametrize("supported, left, failed, want", [
    (9, 14, 0, "9 of 23 scenarios (the other 14 left the box)"),
    (22, 1, 0, "22 of 23 scenarios (the other one left the box)"),
    (12, 3, 1, "12 of 23 scenarios (of the other 11, 3 left the box, 1 failed and 7 stayed "
               "inside it without supporting the claim)"),
    (8, 14, 0, "8 of 23 scenarios (of the other 15, 14 left the box and 1 stayed inside it "
               "without supporting the claim)"),  # issue 35: every run accounted for
    (12, 0, 1, "12 of 23 scenarios (of the other 11, 1 failed and 10 stayed inside the box "
               "without supporting the claim)"),
    (9, 0, 0, "9 of 23 scenarios"),
    (20, 0, 3, "20 of 23 scenarios (the other 3 failed)"),
    (0, 23, 0, "none of the 23 scenarios (all 23 left the box)"),
    (0, 5, 0, "none of the 23 scenarios (of these, 5 left the box and 18 stayed inside it "
              "without supporting the claim)"),
    (23, 0, 0, "all 23 scenarios"),
])
def test_support_phrase_says_what_the_other_scenarios_did(supported, left, failed, want):
    row = {"n": 23 - failed, "failed": failed, "supported_inside_theorem2_box": supported,
           "left_theorem2_box": left}
    assert study_summaries.support_phrase(row) == want


@pytest.mark.parametrize("supported, left, failed, want", [
    (0, 1, 0, "none of the scenarios (there is only one, and it left the box)"),
    (0, 0, 1, "none of the scenarios (there is only one, and it failed)"),
    (1, 0, 0, "the only one of the scenarios"),
    (None, 2, 0, "neither of the two scenarios (both left the box)"),
])
def test_support_phrase_of_one_or_two_scenarios(supported, left, failed, want):
    n = 2 if supported is None else 1  # and of two that both left
    row = {"n": n - failed, "failed": failed, "supported_inside_theorem2_box": supported or 0,
           "left_theorem2_box": left}
    assert study_summaries.support_phrase(row) == want


def test_claim_count_counts_support_only_inside_the_box():
    """Hand-made pairs: one supported and inside, one supported but out of the box, ..."""
    supported = [True, True, False, False, True]
    left = [False, True, True, False, False]
    assert sim.claim_count(supported, left) == {
        "n": 5, "supported_inside_theorem2_box": 2, "left_theorem2_box": 2,
        "supported_left_box": 1}
    assert list(sim.supported_inside_box(supported, left)) == [True, False, False, False, True]
    with pytest.raises(ValueError, match="same length"):
        sim.claim_count([True], [True, False])
    # best_supported_rate picks among the same runs: the lowest IAE is out of the box
    assert sim.best_supported_rate([1, 2, 3, 4, 5], [5, 1, 0, 0, 4], supported,
                                   ~np.array(left), [True] * 5) == 5


def test_monte_carlo_counts_equal_an_independent_count_with_runs_leaving_the_box():
    """claim_counts of a Monte Carlo against a count recomputed from its rows' metrics and
    from each MRAC run simulated again alone (the box of eq. (34) checked on the samples)."""
    bounds = {"phi1_bounds": [-1.1, 1.1], "phi3_bounds": [-0.3, 0.3]}
    mc = studies.friction_monte_carlo(4, 7, gamma_s_values=[5.5e-5, 5.5], progress=False,
                                      t_final=10.0, **bounds)
    counts = studies.claim_counts(mc)
    point = studies.chapter5_point(t_final=10.0, **bounds)
    base = point.friction_params
    left = []
    for _, row in mc.iterrows():
        friction = type(base)(row.f_v, row.f_s, (row.f_c_0, row.f_c_1, row.f_c_2),
                              base.f_c_breaks)
        profile = studies.hoist_profile(row.l_start, row.l_end, 0.5, row.hoist_duration,
                                        point.box)
        crane = CraneParameters(row.m_j, row.m_p, row.k_t, point.plant.g)  # the drawn crane,
        run = sim.simulate(crane, point.scenario(  # the design's gain and MRAC
            point.mrac["paper"].with_rates(row.gamma_s), friction_params=friction,
            profile=profile), 10.0, box=point.box)
        left.append(bool(np.any(np.abs(run["xi"]) > 1.1) or np.any(np.abs(run["xi_d"]) > 0.3)))
        assert_allclose(run.metrics()["iae"], row.mrac_iae, rtol=1e-12)
    mc["left_again"] = left
    ratio = {m: (mc[f"mrac_{m}"].abs() / mc[f"lq_{m}"].abs())
             for m in ("iae", "steady_state_error", "residual_swing")}
    mc["supported_again"] = ((ratio["iae"] < 0.95) & (ratio["steady_state_error"] < 1)
                             & (ratio["residual_swing"] <= 1))
    assert mc.left_again.any(), "the case must have runs that leave the box"
    assert (mc.supported_again & ~mc.left_again).any(), "and runs supported inside it"
    for gs, grp in mc.groupby("gamma_s"):
        row = counts.loc[gs]
        assert row.n == len(grp) and row.failed == 0
        assert row.left_theorem2_box == grp.left_again.sum()
        assert row.supported_inside_theorem2_box == (grp.supported_again & ~grp.left_again).sum()
        assert row.supported_left_box == (grp.supported_again & grp.left_again).sum()
        assert_allclose(row.median_iae_ratio, np.median(ratio["iae"][grp.index]), rtol=1e-12)
        assert_allclose(row.median_iae_change_percent,
                        100 * (np.median(ratio["iae"][grp.index]) - 1), rtol=1e-12)
    assert list(mc.supported_inside_box) == list(mc.supported_again & ~mc.left_again)


def test_mrac_gains_summary_and_friction_curve_read_their_frames():
    mg = studies.mrac_gains([5.5e-5, 5.5], [5e-5, 5e-4], ["paper"], progress=False,
                            t_final=5.0)
    summary = studies.mrac_gains_summary(mg, 5.5e-5, 5e-5)["paper"]
    at = mg[(mg.gamma_s == 5.5e-5) & (mg.sigma == 5e-5)].iloc[0]
    assert summary["iae_change_percent_at_chapter_point"] == pytest.approx(
        100 * (at.mrac_iae / at.lq_iae - 1), rel=1e-12)
    assert summary["cells"] == 4
    assert summary["supported_cells"] == int((mg.supported & ~mg.left_box).sum())
    assert summary["left_box_cells"] == int(mg.left_box.sum())
    with pytest.raises(ValueError, match="no row at"):
        studies.mrac_gains_summary(mg, 1.0, 5e-5)
    assert studies.rate_list([]) == "none"
    assert studies.rate_list([5.5, 0.55]) == "5.5, 0.55"
    assert studies.rate_list([5.5e-5]) == "5.5 × 10⁻⁵"
    sentence = studies.mrac_gains_sentence("paper", summary)
    assert study_summaries.signed_percent(summary["iae_change_percent_at_chapter_point"]) in sentence
    assert "e-0" not in sentence and "e+0" not in sentence
    from jibcrane_core.book.wording import count_phrase  # the one home of "k of n" in words

    assert count_phrase(summary["supported_cells"], summary["cells"], "cells of the grid") \
        in sentence and f"{summary['cells']} cells;" not in sentence
    fl = pd.DataFrame({"plant": ["linear", "nonlinear", "nonlinear"], "gamma_s": [1.0] * 3,
                       "friction_scale": [0.0, 2.0, 1.0], "x": [1.0, -3.0, 2.0]})
    scales, values = studies.friction_curve(fl, "nonlinear", 1.0, "x")
    assert list(scales) == [1.0, 2.0] and list(values) == [2.0, 3.0]


def _cluster():
    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=":0", silence_logs=50)
    return cluster, Client(cluster)


def test_in_process_and_local_cluster_give_identical_frames_and_a_killed_worker_loses_nothing():
    kwargs = dict(progress=False, gamma_s_values=[5.5e-5, 5.5], chunk_size=2)
    here = studies.friction_monte_carlo(40, 3, **kwargs)
    cluster, client = _cluster()
    try:
        there = studies.friction_monte_carlo(40, 3, client=client, **kwargs)
        pd.testing.assert_frame_equal(here, there)

        pids = client.run(os.getpid)  # worker address -> process id
        killed = []

        def kill_a_busy_worker():
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline and not killed:
                busy = [w for w, keys in client.processing().items() if keys and w in pids]
                if busy and any(client.who_has().values()):  # running, some chunks finished
                    os.kill(pids[busy[0]], signal.SIGKILL)
                    killed.append(pids[busy[0]])
                time.sleep(0.01)

        killer = threading.Thread(target=kill_a_busy_worker)
        killer.start()
        again = studies.friction_monte_carlo(40, 3, client=client, **kwargs)
        killer.join()
        assert killed, "no worker was killed during the study"
        with pytest.raises(ProcessLookupError):
            os.kill(killed[0], 0)  # that worker process is gone
        pd.testing.assert_frame_equal(here, again)  # every scenario, the same numbers
    finally:
        client.close()
        cluster.close()


def test_mrac_gains_summary_gives_no_best_rate_where_none_is_supported():
    # set B of session 14: best_supported_rate's lowest-IAE fallback was quoted as the best rate
    def frame(supported):
        return pd.DataFrame([dict(error_model="paper", gamma_s=gs, sigma=5e-5, iae_ratio=r,
                                  ess_ratio=1.0, swing_ratio=1.0, mrac_iae=r, lq_iae=1.0,
                                  supported=s, supported_inside_box=s, left_box=False,
                                  status="simulated", lq_status="ok", mrac_status="ok")
                             for gs, r, s in zip((5.5e-6, 5.5e-5, 5.5e-4), (0.9, 1.0, 1.1),
                                                 supported)])
    none = studies.mrac_gains_summary(frame([False] * 3), 5.5e-5, 5e-5)["paper"]
    assert np.isnan(none["best_rate"])
    some = studies.mrac_gains_summary(frame([False, True, True]), 5.5e-5, 5e-5)["paper"]
    assert some["best_rate"] == 5.5e-5


def test_run_status_words_cover_every_status_of_the_simulator():
    from jibcrane_core.mathematics.simulate.run import STATUS_NAMES
    for status in STATUS_NAMES[1:]:
        words = study_summaries.run_status_words(status)
        assert "_" not in words and words != "did not finish", status
    assert study_summaries.run_status_words("step_limit") == "hit the solver's step limit"
