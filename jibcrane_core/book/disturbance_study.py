"""Chapter 9's choice of the disturbance observer's bandwidth: Theorem 1's gain with the observer
(:mod:`jibcrane_core.mathematics.disturbance_observer`) at a grid of bandwidths, and with the
Coulomb feed-forward at given levels, under chapter 9's conditions with stick-slip friction.

:func:`bandwidth_study` returns one row per design, condition and seed: the IAE and RMS current
(what the chapter's Pareto figure plots), the peak current, whether the run stayed in the
region, the frozen loops' margins (continuous with the current loop when the condition has
one, and the sampled loop's spectral radius), beside two references run in the same batch:
Theorem 1 with friction (``"theorem1"``) and without (``"theorem1_no_friction"``, chapter 5's
``lq_no_friction``). :func:`suggested_bandwidth` applies the rule that picks the default.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..mathematics import closed_loop, sampled
from ..mathematics import disturbance_observer as dob
from ..mathematics import simulate as sim
from ..mathematics.checks import check_count, check_positive, check_vector
from .chapter5 import DT_OUT
from .comparison import CONDITION_NAMES

__all__ = ["BANDWIDTH_GRID", "IAE_TOLERANCE", "bandwidth_study", "study_summary",
           "suggested_bandwidth"]

#: Observer bandwidths of the study [rad/s] (a decade and a half either side of 20 rad/s).
BANDWIDTH_GRID = (1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0)
#: The rule's tolerance: the default is the smallest bandwidth whose IAE is within this
#: fraction of the best IAE over the grid (more bandwidth then buys little and costs current).
IAE_TOLERANCE = 0.05


def _noisy(options):
    return any(options.get("noise_std", (0.0, 0.0))) or any(options.get("quantization",
                                                                         (0.0, 0.0)))


def bandwidth_study(params, box, K, condition_options, *, r, t_final, profile,
                    bandwidths=BANDWIDTH_GRID, coulomb_ff_levels=(), seeds=(0,)):
    """Theorem 1's ``K`` with the observer at each bandwidth (and the feed-forward at each level)
    under each condition, stick-slip friction (eqs. 24, 36), one batch.

    Parameters
    ----------
    params : CraneParameters
    box : UncertaintyBox
    K : array_like (5,)
        Theorem 1's gain (unchanged by the compensation).
    condition_options : mapping condition -> Scenario options
        Chapter 9's :func:`jibcrane_core.book.comparison.conditions` (or a part of it).
    r, t_final : float
        Step of the load position [m] and horizon [s].
    profile : HoistProfile
    bandwidths : sequence of float
        Observer bandwidths [rad/s], each > 0.
    coulomb_ff_levels : sequence of float
        Feed-forward levels [N], each >= 0.
    seeds : sequence of int
        Noise seeds (a condition with noise runs once per seed).

    Returns
    -------
    pandas.DataFrame
        Columns ``design`` (``"theorem1"``, ``"theorem1_no_friction"``, ``"theorem1_dob"``,
        ``"theorem1_coulomb_ff"``), ``dob_bandwidth``, ``coulomb_ff_level``, ``condition``,
        ``seed``, ``iae``, ``rms_current``, ``peak_current``, ``steady_state_error``,
        ``status``, ``frozen_abscissa`` (continuous frozen loop with the observer and the
        condition's current loop, worst over 7 lengths of the profile [1/s]; Theorem 1's for
        the others), ``sampled_radius`` (NaN when continuous).
    """
    K = check_vector("K", K, 5)
    bandwidths = [dob.check_dob_bandwidth(f"bandwidths[{i}]", w) for i, w in enumerate(bandwidths)]
    levels = [dob.check_coulomb_ff_level(f"coulomb_ff_levels[{i}]", c)
              for i, c in enumerate(coulomb_ff_levels)]
    unknown = [c for c in condition_options if c not in CONDITION_NAMES]
    if unknown or not condition_options:
        raise ValueError(f"condition_options must hold conditions of {CONDITION_NAMES}, got "
                         f"{list(condition_options)}")
    seeds = [check_count(f"seeds[{i}]", s) for i, s in enumerate(seeds)]
    if not seeds:
        raise ValueError("seeds must hold at least one seed")
    check_positive("t_final", t_final)
    designs = ([("theorem1", None, None, "stick-slip"), ("theorem1_no_friction", None, None, "none")]
               + [("theorem1_dob", w, None, "stick-slip") for w in bandwidths]
               + [("theorem1_coulomb_ff", None, c, "stick-slip") for c in levels])
    cases, scenarios = [], []
    for condition, opts in condition_options.items():
        for seed in (seeds if _noisy(opts) else [None]):
            for design, w, c, friction in designs:
                cases.append((design, w, c, condition, seed, opts))
                scenarios.append(sim.Scenario(K, r=r, friction=friction, profile=profile,
                                              noise_seed=seed or 0, dob_bandwidth=w,
                                              coulomb_ff_level=c, **opts))
    runs = sim.simulate_batch(params, scenarios, t_final, dt_out=DT_OUT, box=box)
    met = runs.metrics()
    rms = sim.rms_current(runs.channel("u"))
    lengths = profile.frozen_lengths(7)
    margins = {}
    rows = []
    for i, (design, w, c, condition, seed, opts) in enumerate(cases):
        key = (w, condition)
        if key not in margins:
            cb, ts = opts.get("current_bandwidth"), opts.get("sample_time")
            margins[key] = (
                dob.frozen_dob_spectral_abscissa(params, K, lengths, w, cb)[0] if w else
                closed_loop.frozen_loop_is_hurwitz(params, K, lengths)[1],
                float("nan") if ts is None else sampled.sampled_spectral_radius(
                    params, K, lengths, ts, cb, w))
        ok = bool(runs.ok[i])
        rows.append({"design": design, "dob_bandwidth": w, "coulomb_ff_level": c,
                     "condition": condition, "seed": seed, "iae": float(met["iae"][i]),
                     "rms_current": float(rms[i]) if ok else float("nan"),
                     "peak_current": float(met["peak_u"][i]),
                     "steady_state_error": float(met["steady_state_error"][i]),
                     "status": runs.status_names[i], "frozen_abscissa": margins[key][0],
                     "sampled_radius": margins[key][1]})
    return pd.DataFrame(rows)


def study_summary(frame):
    """The study's rows averaged over the seeds, one per design, bandwidth, level and condition
    (NaN if any seed's run left the region); ``stable``: every run ``"ok"`` and the sampled
    radius below 1."""
    keys = ["design", "dob_bandwidth", "coulomb_ff_level", "condition"]
    frame = frame.assign(stable=(frame["status"] == "ok")
                         & ~(frame["sampled_radius"] >= 1.0))
    grouped = frame.groupby(keys, sort=False, dropna=False)
    out = grouped[["iae", "rms_current", "peak_current", "steady_state_error"]].agg(
        lambda v: v.mean(skipna=False))
    out["stable"] = grouped["stable"].all()
    out["frozen_abscissa"] = grouped["frozen_abscissa"].first()
    out["sampled_radius"] = grouped["sampled_radius"].first()
    return out.reset_index()


def suggested_bandwidth(summary, condition="all", tolerance=IAE_TOLERANCE):
    """The smallest bandwidth whose IAE under ``condition`` is within ``tolerance`` of the best
    IAE of the observer's stable runs there (NaN if none is stable).

    Returns ``(bandwidth, record)``: ``record`` holds ``best_iae``, ``best_bandwidth`` and the
    IAE and RMS current at the chosen bandwidth.
    """
    tolerance = check_positive("tolerance", tolerance)
    rows = summary[(summary["design"] == "theorem1_dob") & (summary["condition"] == condition)
                   & summary["stable"] & np.isfinite(summary["iae"])]
    if rows.empty:
        return float("nan"), {"condition": condition, "best_iae": float("nan")}
    best = rows.loc[rows["iae"].idxmin()]
    good = rows[rows["iae"] <= (1.0 + tolerance) * best["iae"]]
    pick = good.loc[good["dob_bandwidth"].idxmin()]
    return float(pick["dob_bandwidth"]), {
        "condition": condition, "tolerance": tolerance, "best_iae": float(best["iae"]),
        "best_bandwidth": float(best["dob_bandwidth"]), "iae": float(pick["iae"]),
        "rms_current": float(pick["rms_current"])}
