"""Chapter 9's design x condition study (jibcrane_core.book.comparison) against independent
routes: the conditions' options written out, each row re-simulated outside the module
(``sim.simulate`` of the design's scenario, the seed given by hand), the sampled loop's
radius from :func:`~jibcrane_core.mathematics.sampled.sampled_spectral_radius`, the seed
summary against a pandas groupby, the recommendation rule against a hand-written table with
its answer worked out by hand, and the same frame on a 2-worker Dask cluster.

Two cheap designs (Theorem 1, one 0.4 s solve, and the frozen LQR, Riccati at 61 lengths:
a stiff scheduled gain that the slow sample time breaks) on 3 s runs. In 3 s Theorem 1's
trolley does not break away from stick-slip friction; the frozen LQR's moves, so the rows
re-simulated are mostly its.
"""

import numpy as np
import pandas as pd
import pytest
from jupyter_core.utils import ensure_event_loop

from jibcrane_core.book.chapter5 import DT_OUT
from jibcrane_core.book import comparison, designs
from jibcrane_core.mathematics import sampled
from jibcrane_core.mathematics import simulate as sim
from jibcrane_core.mathematics.model import CraneParameters, UncertaintyBox, augmented_state_space
from jibcrane_core.mathematics.printed import PAPER_Q_DIAG

PARAMS, BOX = CraneParameters(), UncertaintyBox()
R_STEP, T_FINAL, SEEDS = 0.5, 3.0, (0, 7)
I_MAX = 0.03  # below both designs' unsaturated peak current (checked), so the limit binds
SENSOR = dict(noise_std=[1e-5, 2e-4], quantization=[2.5e-5, 3.835e-4])
OPTIONS = dict(SENSOR, i_max=I_MAX, current_bandwidth=3000.0, sample_time=1e-3,
               slow_sample_time=5e-3)
NOISY = ("noise", "all")


@pytest.fixture(scope="module")
def controllers():
    ctrl, _ = designs.build_controllers(PARAMS, BOX, PAPER_Q_DIAG, 1.0, 5.5e-5, 5e-5, R_STEP,
                                        T_FINAL, names=("theorem1", "frozen_lqr"))
    return ctrl


@pytest.fixture(scope="module")
def conds():
    return comparison.conditions(**OPTIONS)


@pytest.fixture(scope="module")
def profile():
    return designs.comparison_profile(BOX)


@pytest.fixture(scope="module")
def frame(controllers, conds, profile):
    return comparison.design_comparison(PARAMS, BOX, controllers, conds, r=R_STEP,
                                        t_final=T_FINAL, profile=profile, seeds=SEEDS,
                                        progress=False)


def _row(frame, design, condition, seed=None):
    sel = (frame["design"] == design) & (frame["condition"] == condition)
    sel &= frame["seed"].isna() if seed is None else frame["seed"] == seed
    (i,) = np.flatnonzero(sel)
    return frame.iloc[i]


def _direct(controller, profile, **options):
    """The run of one row outside the module: ``sim.simulate`` of the design's scenario."""
    res = sim.simulate(PARAMS, controller.scenario(R_STEP, "stick-slip", profile, **options),
                       T_FINAL, dt_out=DT_OUT, box=BOX)
    met = res.metrics()
    return res, {"iae": met["iae"], "steady_state_error": met["steady_state_error"],
                 "settling_time": met["settling_time"], "peak_swing": met["peak_gamma"],
                 "residual_swing": met["residual_swing"], "peak_current": met["peak_u"],
                 "rms_current": float(np.sqrt(np.mean(res["u"] ** 2)))}


# ------------------------------------------------------------------------- conditions

def test_conditions_are_the_six_option_sets():
    got = comparison.conditions(**OPTIONS)
    assert tuple(got) == comparison.CONDITION_NAMES
    sensors = {"noise_std": (1e-5, 2e-4), "quantization": (2.5e-5, 3.835e-4)}
    actuator = {"i_max": I_MAX, "current_bandwidth": 3000.0}
    assert got == {"ideal": {},
                   "noise": {"sample_time": 1e-3, **sensors},
                   "saturation": actuator,
                   "sampled": {"sample_time": 1e-3},
                   "sampled_slow": {"sample_time": 5e-3},
                   "all": {"sample_time": 1e-3, **sensors, **actuator}}
    # each is a valid Scenario (sensors only with a sample time)
    for opts in got.values():
        sim.Scenario(np.ones(5), **opts)


@pytest.mark.parametrize("name, value", [
    ("noise_std", [-1e-5, 0.0]), ("noise_std", [0.0, -2e-4]), ("quantization", [0.0, -1e-4]),
    ("noise_std", [1e-5]), ("i_max", 0.0), ("i_max", -0.2), ("current_bandwidth", 0.0),
    ("current_bandwidth", -3000.0), ("sample_time", 0.0), ("sample_time", -1e-3),
    ("slow_sample_time", 0.0), ("slow_sample_time", float("nan")),
])
def test_conditions_refuse_bad_input_naming_the_parameter(name, value):
    with pytest.raises(ValueError, match=rf"^{name}"):
        comparison.conditions(**{**OPTIONS, name: value})


# ------------------------------------------------------------------ design_comparison

def test_each_noisy_condition_runs_once_per_seed_the_others_once(frame, controllers):
    assert list(frame.columns[:3]) == ["design", "condition", "seed"]
    assert set(comparison.ROW_METRICS) <= set(frame.columns)
    for design in controllers:
        for cond in comparison.CONDITION_NAMES:
            seeds = frame.loc[(frame["design"] == design) & (frame["condition"] == cond), "seed"]
            if cond in NOISY:
                assert sorted(seeds) == list(SEEDS)
            else:
                assert len(seeds) == 1 and seeds.isna().all()
    assert len(frame) == len(controllers) * (len(comparison.CONDITION_NAMES)
                                             + len(NOISY) * (len(SEEDS) - 1))


def test_ideal_row_of_theorem1_is_chapter8s_run(frame, controllers, profile):
    _, want = _direct(controllers["theorem1"], profile)
    row = _row(frame, "theorem1", "ideal")
    for key, value in want.items():
        assert row[key] == pytest.approx(value, rel=1e-12, abs=0), key
    assert row["status"] == "ok" and row["stable"]
    assert np.isnan(row["sampled_radius"])


@pytest.mark.parametrize("design, condition, seed", [
    ("frozen_lqr", "ideal", None),  # a schedule that moves the trolley within 3 s
    ("frozen_lqr", "saturation", None),
    ("theorem1", "sampled_slow", None),
    ("frozen_lqr", "all", SEEDS[1]),  # sampled, noisy, quantized, saturated, current loop
])
def test_a_row_is_the_direct_run_of_its_condition(frame, controllers, profile, conds, design,
                                                   condition, seed):
    _, want = _direct(controllers[design], profile, noise_seed=seed or 0, **conds[condition])
    row = _row(frame, design, condition, seed)
    for key, value in want.items():
        assert row[key] == pytest.approx(value, rel=1e-12, abs=0), key


def test_noisy_row_is_the_run_with_its_seed(frame, controllers, profile, conds):
    """The seed reaches the scenario: each seed's row is its own direct run, and they differ."""
    ctrl = controllers["frozen_lqr"]
    rms = {}
    for seed in SEEDS:
        _, want = _direct(ctrl, profile, noise_seed=seed, **conds["noise"])
        row = _row(frame, "frozen_lqr", "noise", seed)
        for key, value in want.items():
            assert row[key] == pytest.approx(value, rel=1e-12, abs=0), (seed, key)
        rms[seed] = row["rms_current"]
    assert rms[SEEDS[0]] != rms[SEEDS[1]]
    # and the noise costs current: far above the noiseless sampled run's
    assert min(rms.values()) > 2 * _row(frame, "frozen_lqr", "sampled")["rms_current"]


def test_saturated_conditions_never_exceed_the_current_limit(frame, controllers, profile):
    for design, ctrl in controllers.items():
        # the limit binds: the unsaturated run goes above it
        assert _row(frame, design, "ideal")["peak_current"] > 1.2 * I_MAX, design
        rows = frame[(frame["design"] == design) & frame["condition"].isin(["saturation", "all"])]
        assert len(rows) == 1 + len(SEEDS)
        assert (rows["peak_current"] <= I_MAX).all(), rows[["condition", "peak_current"]]
        assert (rows["peak_current"] >= 0.9 * I_MAX).all()  # and it is reached


def test_sampled_radius_is_the_closed_form_at_the_profiles_seven_lengths(frame, controllers,
                                                                         profile):
    lengths = profile.frozen_lengths(7)
    assert len(lengths) == 7 and lengths[0] == 0.1 and lengths[-1] == pytest.approx(0.6)
    for design, ctrl in controllers.items():
        want = {"sampled": sampled.sampled_spectral_radius(PARAMS, ctrl.gain_of_l, lengths, 1e-3),
                "sampled_slow": sampled.sampled_spectral_radius(PARAMS, ctrl.gain_of_l,
                                                                lengths, 5e-3),
                "noise": sampled.sampled_spectral_radius(PARAMS, ctrl.gain_of_l, lengths, 1e-3),
                "all": sampled.sampled_spectral_radius(PARAMS, ctrl.gain_of_l, lengths, 1e-3,
                                                       3000.0)}
        for cond in comparison.CONDITION_NAMES:
            got = frame.loc[(frame["design"] == design) & (frame["condition"] == cond),
                            "sampled_radius"]
            if cond in want:
                assert np.allclose(got, want[cond], rtol=1e-12, atol=0), (design, cond)
            else:
                assert got.isna().all(), (design, cond)
    # the frozen LQR's fast poles: stable at 1 kHz, not at 200 Hz (chapter 9's point)
    slow = _row(frame, "frozen_lqr", "sampled_slow")
    assert slow["sampled_radius"] > 1.0 and not slow["stable"]
    fast = _row(frame, "frozen_lqr", "sampled")
    assert fast["sampled_radius"] < 1.0 and fast["stable"] == (fast["status"] == "ok")
    assert _row(frame, "theorem1", "sampled_slow")["stable"]


def test_stable_is_an_ok_run_and_a_radius_below_one(frame):
    want = (frame["status"] == "ok") & ~(frame["sampled_radius"] >= 1.0)
    assert (frame["stable"] == want).all()
    bad = frame[frame["status"] != "ok"]
    assert bad["iae"].isna().all() and bad["rms_current"].isna().all()


def test_fastest_pole_is_the_frozen_loops_over_the_profile(frame, controllers, profile):
    for design, ctrl in controllers.items():
        poles = [np.linalg.eigvals(_frozen_matrix(ctrl.gain_of_l(l), l)).real.min()
                 for l in profile.frozen_lengths(7)]
        got = frame.loc[frame["design"] == design, "fastest_pole"]
        assert np.allclose(got, min(poles), rtol=1e-9, atol=0), design


def _frozen_matrix(K, l):
    A, B, _, _ = augmented_state_space(PARAMS, (l, 0.0, 0.0))
    return A - B @ np.atleast_2d(K)


def test_local_cluster_gives_the_same_frame(frame, controllers, conds, profile):
    from distributed import Client, LocalCluster

    ensure_event_loop()  # as the sweep tests: no jupyter_core loop leaks into the workers
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                      dashboard_address=":0") as cluster, Client(cluster) as client:
        on_cluster = comparison.design_comparison(PARAMS, BOX, controllers, conds, r=R_STEP,
                                                  t_final=T_FINAL, profile=profile,
                                                  seeds=SEEDS, client=client, progress=False)
    pd.testing.assert_frame_equal(on_cluster, frame)


@pytest.mark.parametrize("kwargs, match", [
    ({"condition_options": {"ideal": {}, "noisy": {}}}, r"condition_options .*'noisy'"),
    ({"seeds": ()}, r"^seeds must hold at least one seed"),
    ({"seeds": (0, -1)}, r"^seeds\[1\]"),
    ({"seeds": (0, 1.5)}, r"^seeds\[1\]"),
    ({"controllers": {}}, r"^controllers must not be empty"),
    ({"client": "tcp://localhost:8786"}, r"^client must be None or a dask"),
])
def test_bad_input_refused_before_any_run(no_heavy_work, controllers, conds, profile, kwargs,
                                          match):
    args = {"controllers": controllers, "condition_options": conds, "seeds": SEEDS, **kwargs}
    with pytest.raises(ValueError, match=match):
        comparison.design_comparison(PARAMS, BOX, args["controllers"],
                                     args["condition_options"], r=R_STEP, t_final=T_FINAL,
                                     profile=profile, seeds=args["seeds"],
                                     client=args.get("client"), progress=False)


# ---------------------------------------------------------------------------- summary

def _small_frame():
    """Two designs; ``noise`` with seeds 0 and 1 (b's seed 1 unstable), ``ideal`` once."""
    rows = []
    values = {("a", "ideal", None): (2.0, True), ("a", "noise", 0): (3.0, True),
              ("a", "noise", 1): (5.0, True), ("b", "ideal", None): (1.0, True),
              ("b", "noise", 0): (4.0, True), ("b", "noise", 1): (8.0, False)}
    for k, ((d, c, s), (iae, ok)) in enumerate(values.items()):
        rows.append({"design": d, "condition": c, "seed": s, "iae": iae,
                     **{m: iae * (k + 1) for m in comparison.ROW_METRICS
                        if m not in ("iae", "stable")},
                     "stable": ok, "status": "ok", "sampled_radius": 0.1 * (d == "b"),
                     "fastest_pole": -3.0 - (d == "b"), "n_steps": 10 * k})
    return pd.DataFrame(rows)


def test_summary_averages_the_seeds_and_stable_needs_every_seed():
    small = _small_frame()
    got = comparison.summary(small).set_index(["design", "condition"])
    metrics = [m for m in comparison.ROW_METRICS if m != "stable"]
    want = small.groupby(["design", "condition"])[metrics].mean()
    pd.testing.assert_frame_equal(got[metrics].sort_index(), want.sort_index())
    assert got.loc[("a", "noise"), "iae"] == 4.0 and got.loc[("b", "noise"), "iae"] == 6.0
    assert got["stable"].to_dict() == {("a", "ideal"): True, ("a", "noise"): True,
                                       ("b", "ideal"): True, ("b", "noise"): False}
    assert got["iae_spread"].to_dict() == {("a", "ideal"): 0.0, ("a", "noise"): 2.0,
                                           ("b", "ideal"): 0.0, ("b", "noise"): 4.0}
    assert got["n_seeds"].to_dict() == {("a", "ideal"): 1, ("a", "noise"): 2,
                                        ("b", "ideal"): 1, ("b", "noise"): 2}
    assert (got.loc["b", "fastest_pole"] == -4.0).all()
    assert (got.loc["b", "sampled_radius"] == 0.1).all()


def test_summary_of_the_study_has_one_row_per_design_and_condition(frame, controllers):
    table = comparison.summary(frame)
    assert len(table) == len(controllers) * len(comparison.CONDITION_NAMES)
    noise = table[(table["design"] == "theorem1") & (table["condition"] == "noise")].iloc[0]
    rows = frame[(frame["design"] == "theorem1") & (frame["condition"] == "noise")]
    assert noise["iae"] == pytest.approx(rows["iae"].mean(), rel=1e-15)
    assert noise["n_seeds"] == len(SEEDS) and noise["stable"] == rows["stable"].all()


# --------------------------------------------------------------------- recommendation

def _table():
    """Designs under ``all`` (and one ``ideal`` row that must not count). By hand: among the
    stable rows with a finite IAE (theorem1, A, B, F) A has the lowest IAE; B beats it on RMS
    current only (Pareto); F is beaten by B on both but not by A (not Pareto, not dominated by
    the best); theorem1 is beaten by A on both (dominated); D (lower IAE, unstable) and E (NaN
    IAE) are unstable."""
    rows = [("theorem1", "all", 4.0, 0.30, 0.5, True), ("A", "all", 2.0, 0.20, 0.4, True),
            ("B", "all", 3.0, 0.10, 0.2, True), ("D", "all", 1.0, 0.05, 0.1, False),
            ("E", "all", np.nan, np.nan, np.nan, True), ("F", "all", 3.5, 0.15, 0.3, True),
            ("D", "ideal", 0.5, 0.01, 0.1, True)]
    return pd.DataFrame(rows, columns=["design", "condition", "iae", "rms_current",
                                       "peak_current", "stable"])


def test_recommendation_on_a_table_worked_by_hand():
    got = comparison.recommendation(_table(), "all")
    assert got == {"condition": "all", "best": "A", "iae": 2.0, "rms_current": 0.20,
                   "peak_current": 0.4, "baseline_iae": 4.0, "dominated": ["theorem1"],
                   "unstable": ["D", "E"], "pareto": ["A", "B"]}
    ideal = comparison.recommendation(_table(), "ideal")
    assert ideal["best"] == "D" and ideal["pareto"] == ["D"] and ideal["unstable"] == []
    assert ideal["baseline_iae"] is None  # theorem1 has no ideal row


def test_recommendation_with_no_stable_design():
    table = _table().assign(stable=False)
    assert comparison.recommendation(table, "all") == {
        "condition": "all", "best": None, "unstable": ["theorem1", "A", "B", "D", "E", "F"],
        "pareto": [], "dominated": []}


def test_an_unknown_option_of_a_condition_is_refused_before_any_run(controllers, profile,
                                                                     monkeypatch):
    monkeypatch.setattr(comparison.sim, "simulate_batch", lambda *a, **k: pytest.fail("ran"))
    with pytest.raises(ValueError, match="sample_tim"):
        comparison.design_comparison(PARAMS, BOX, controllers, {"sampled": {"sample_tim": 1e-3}},
                                     r=0.5, t_final=1.0, profile=profile, progress=False)


def test_summary_does_not_average_over_a_seed_that_left_the_region():
    rows = [{"design": "A", "condition": "noise", "seed": s, "iae": v, "stable": ok,
             "fastest_pole": -1.0, "sampled_radius": 0.5,
             **{m: 1.0 for m in comparison.ROW_METRICS if m not in ("iae", "stable")}}
            for s, v, ok in ((0, 4.0, True), (1, np.nan, False))]
    out = comparison.summary(pd.DataFrame(rows)).iloc[0]
    assert np.isnan(out["iae"]) and np.isnan(out["iae_spread"]) and not out["stable"]


def test_tables_of_a_summary_follow_its_rows_and_the_stability_verdict():
    rows = [{"design": d, "condition": c, "iae": v, "rms_current": 0.1, "stable": ok,
             "sampled_radius": rho, **{m: 1e-3 for m in comparison.ROW_METRICS
                                       if m not in ("iae", "rms_current", "stable")}}
            for d, c, v, ok, rho in (("A", "ideal", 2.0, True, np.nan),
                                     ("A", "sampled", 3.0, False, 1.5),
                                     ("B", "ideal", 4.0, False, np.nan),
                                     ("B", "sampled", 5.0, True, 0.9))]
    table = pd.DataFrame(rows)
    pivot = comparison.pivot_frame(table, "iae", "{:.1f}", {"A": "a", "B": "b"})
    assert pivot.loc["a", "ideal"] == "2.0" and pivot.loc["b", "sampled"] == "5.0"
    assert pivot.loc["a", "sampled"] == "unstable (ρ = 1.50)"
    assert pivot.loc["b", "ideal"] == "unstable (left the region)"
    metrics = comparison.metrics_frame(table, "ideal", {"A": "a", "B": "b"})
    assert metrics.loc["a", "final error [mm]"] == 1.0 and metrics.loc["b", "stable"] == "no"


def test_results_of_another_chapter_are_used_only_with_the_same_parameters(tmp_path):
    from jibcrane_core.book.results import results_with_parameters, write_results
    path = tmp_path / "x.json"
    write_results(path, {"parameters": {"R": 1.0, "Q_diag": [1.0, 2.0], "designs": ["common"]},
                         "value": 3})
    same = {"R": 1.0 + 1e-12, "Q_diag": [1.0, 2.0], "designs": ["common"]}
    assert results_with_parameters(path, same, ("R", "Q_diag"))["value"] == 3
    assert results_with_parameters(path, same | {"R": 2.0}, ("R",)) is None
    assert results_with_parameters(path, same, ("designs",))["value"] == 3
    assert results_with_parameters(path, same | {"designs": ["pdlf"]}, ("designs",)) is None
    assert results_with_parameters(tmp_path / "missing.json", same, ("R",)) is None
