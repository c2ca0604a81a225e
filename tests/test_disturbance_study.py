"""Chapter 9's bandwidth study of the disturbance observer (:mod:`jibcrane_core.book.
disturbance_study`): its rows against direct runs, its rule on a constructed table."""

import numpy as np
import pandas as pd
import pytest

from jibcrane_core.book import comparison, designs, disturbance_study as ds
from jibcrane_core.mathematics import simulate as sim
from jibcrane_core.mathematics.model import CraneParameters, UncertaintyBox
from jibcrane_core.mathematics.printed import PAPER_K
from jibcrane_core.mathematics.sampled import sampled_spectral_radius


@pytest.fixture(scope="module")
def setup():
    params, box = CraneParameters(), UncertaintyBox()
    conditions = comparison.conditions([5e-6, 1e-4], [2.5e-5, 3.835e-4], 0.18, 3000.0, 1e-3,
                                       5e-3)
    return params, box, designs.comparison_profile(box), conditions


def test_rows_are_the_direct_runs(setup):
    params, box, profile, conditions = setup
    K = np.asarray(PAPER_K, dtype=float)
    opts = {c: conditions[c] for c in ("ideal", "noise")}
    frame = ds.bandwidth_study(params, box, K, opts, r=0.5, t_final=8.0, profile=profile,
                               bandwidths=(5.0, 50.0), coulomb_ff_levels=(3.2,), seeds=(0, 4))
    # 4 designs once (ideal) and twice (noise: two seeds)
    assert len(frame) == 5 * 3 and set(frame["design"]) == {
        "theorem1", "theorem1_no_friction", "theorem1_dob", "theorem1_coulomb_ff"}
    row = frame[(frame["design"] == "theorem1_dob") & (frame["dob_bandwidth"] == 50.0)
                & (frame["seed"] == 4)].iloc[0]
    run = sim.simulate(params, sim.Scenario(K, r=0.5, profile=profile, dob_bandwidth=50.0,
                                            noise_seed=4, **conditions["noise"]), 8.0,
                       dt_out=0.01, box=box)
    assert row["iae"] == run.metrics()["iae"]
    assert row["rms_current"] == sim.rms_current(run["u"][None])[0]
    assert row["sampled_radius"] == sampled_spectral_radius(
        params, K, profile.frozen_lengths(7), 1e-3, None, 50.0)
    summary = ds.study_summary(frame)
    assert len(summary) == 5 * 2
    mean = frame[(frame["design"] == "theorem1") & (frame["condition"] == "noise")]["iae"].mean()
    assert summary[(summary["design"] == "theorem1")
                   & (summary["condition"] == "noise")]["iae"].iloc[0] == pytest.approx(mean)


def test_rule_picks_the_smallest_bandwidth_near_the_best_iae():
    table = pd.DataFrame({"design": ["theorem1_dob"] * 5 + ["theorem1"],
                          "dob_bandwidth": [1.0, 5.0, 20.0, 50.0, 200.0, np.nan],
                          "condition": ["all"] * 6,
                          "iae": [6.0, 4.05, 4.0, 3.9, 3.0, 1.0],
                          "rms_current": [0.1] * 6,
                          "stable": [True, True, True, True, False, True]})
    w, record = ds.suggested_bandwidth(table, "all", 0.05)
    assert w == 5.0 and record["best_bandwidth"] == 50.0  # 200 rad/s is unstable: not a candidate
    assert np.isnan(ds.suggested_bandwidth(table, "ideal")[0])


def test_bad_study_input_is_refused_by_name(setup):
    params, box, profile, conditions = setup
    K = np.asarray(PAPER_K, dtype=float)
    with pytest.raises(ValueError, match=r"bandwidths\[1\]"):
        ds.bandwidth_study(params, box, K, {"ideal": {}}, r=0.5, t_final=5.0, profile=profile,
                           bandwidths=(5.0, -1.0))
    with pytest.raises(ValueError, match="condition_options"):
        ds.bandwidth_study(params, box, K, {"windy": {}}, r=0.5, t_final=5.0, profile=profile)
