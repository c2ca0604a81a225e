"""The plant-recovery study of chapter 7: the cached search, its checks and its command line.

:func:`run_plant_recovery_study` runs the fits and diagnostics of
:mod:`jibcrane_core.mathematics.plant_fit` and writes their JSON record, the cache
``notebooks/data/07_plant_fit_cache.json`` that notebook 07 reads (``rerun_search=False``);
:func:`check_study_matches` refuses a cache computed for another problem. Command line::

    python -m jibcrane_core.book.plant_recovery --out notebooks/data/07_plant_fit_cache.json
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from ..mathematics.gain_fit import CONVENTIONS, PARAM_NAMES
from ..mathematics.lq import validate_weights
from ..mathematics.model import CraneParameters, UncertaintyBox
from ..mathematics.plant_fit import (fit_plant, gain_sensitivity, joint_scaling_check,
                                     tie_break_spread)
from ..mathematics.printed import PAPER_K, PAPER_Q_DIAG
from .results import to_jsonable, write_results
from .wording import margin_phrase, number, quantity

__all__ = [
    "confirmation_sentence",
    "identifiability_paragraph",
    "COMMAND",
    "STUDY_BOUNDS",
    "run_plant_recovery_study",
    "check_study_matches",
    "READING_LABELS",
    "diagnostics_summary",
    "reading_gain_error",
    "GAIN_MATCH_TOLERANCE",
]

#: Relative error within which a fitted gain counts as matching eq. (32).
GAIN_MATCH_TOLERANCE = 0.10

#: Words for the readings of eqs. (31)-(32) of the study (keys of its ``conventions``).
READING_LABELS = {"SI": "SI units, as printed", "Q_is_sqrt": "eq. (31) lists √Q",
                  "gamma_in_degrees": "γ in degrees", "gamma_sign_flipped": "γ of opposite sign"}

#: The command line that writes notebook 07's cache (recorded in it).
COMMAND = "python -m jibcrane_core.book.plant_recovery --out notebooks/data/07_plant_fit_cache.json"

#: Search box of notebook 07's study with ``m_j`` held at the package default 2.5 kg:
#: ``m_p / m_j`` from 0.01 to 0.98 and ``k_t / (m_j - m_p)`` from ~0.8 to ~8000 1/s^2.
STUDY_BOUNDS = {"m_j": (2.5, 2.5), "m_p": (0.025, 2.45), "k_t": (2.0, 200.0)}


def run_plant_recovery_study(cache_path=None, *, box=None, Q_diag=PAPER_Q_DIAG, R=1.0,
                             fixed_m_j=2.5, bounds=None, n_sobol=24, n_local=2,
                             local_max_evaluations=25, convention_n_sobol=8,
                             convention_local_max_evaluations=15, seed=0):
    """Run the plant-recovery study of notebook 07 and optionally write its cache (JSON).

    Steps: (1) the fit of all five gains in SI
    (:func:`jibcrane_core.mathematics.plant_fit.fit_plant`, Sobol + least squares, ``m_j``
    fixed); (2) the same fit without ``K_gamma`` from the best point (which gains can be
    matched together); (3) one cheaper fit per alternative
    :data:`jibcrane_core.mathematics.gain_fit.CONVENTIONS` reading; (4)
    :func:`~jibcrane_core.mathematics.plant_fit.gain_sensitivity` and (5)
    :func:`~jibcrane_core.mathematics.plant_fit.joint_scaling_check` and (6)
    :func:`~jibcrane_core.mathematics.plant_fit.tie_break_spread` (how sharply Theorem 1
    itself determines ``K``) at the best plant and at the package default plant.
    Syntheses are shared between steps with the same SI weights.

    Returns
    -------
    dict
        JSON-ready record of every step with evaluation counts and wall times.
    """
    t0 = time.perf_counter()
    box = UncertaintyBox() if box is None else box
    bounds = dict(STUDY_BOUNDS if bounds is None else bounds)
    shared = {}
    common = dict(box=box, Q_diag=Q_diag, R=R, bounds=bounds, fixed_m_j=fixed_m_j,
                  seed=seed, shared_cache=shared)
    main = fit_plant(PAPER_K, n_sobol=n_sobol, n_local=n_local,
                     local_max_evaluations=local_max_evaluations, **common)
    four = fit_plant(PAPER_K, gain_weights=[1.0, 0.0, 1.0, 1.0, 1.0], n_sobol=0, n_local=0,
                     x0={"m_p": main.params_fit["m_p"], "k_t": main.params_fit["k_t"]},
                     local_max_evaluations=local_max_evaluations, **common)
    conventions = {}
    for name, conv in CONVENTIONS.items():
        if name == "SI":
            continue
        try:
            fit = fit_plant(PAPER_K, convention=conv, n_sobol=convention_n_sobol, n_local=1,
                            local_max_evaluations=convention_local_max_evaluations, **common)
            conventions[name] = fit.as_dict()
        except RuntimeError as exc:  # no certified K anywhere under this reading
            conventions[name] = {"settings": {"convention": conv.as_dict()},
                                 "error": str(exc), "evaluations": 0}
    best = CraneParameters(**{k: main.params_fit[k] for k in PARAM_NAMES})
    reference = CraneParameters()  # the package default: solves there are well behaved
    diagnostics = {}
    for label, plant in (("best", best), ("default", reference)):
        d = {"params": plant.as_dict()}
        for what, fn in (("sensitivity", lambda: gain_sensitivity(plant, box, Q_diag, R)),
                         ("joint_scaling",
                          lambda: joint_scaling_check(plant, (0.1, 10.0), box, Q_diag, R)),
                         ("tie_break", lambda: tie_break_spread(plant, box=box, Q_diag=Q_diag,
                                                                R=R))):
            try:
                d[what] = fn()
            except RuntimeError as exc:  # reported in the record, the rest is kept
                d[what] = {"error": str(exc), "evaluations": 0}
        diagnostics[label] = d
    record = {
        "study": "plant recovery from eq. (32) (notebook 07)",
        "command": COMMAND,
        "main_fit": main.as_dict(with_history=True),
        "four_gain_fit": four.as_dict(),
        "conventions": conventions,
        "diagnostics": diagnostics,
        "total_evaluations": int(main.evaluations + four.evaluations
                                 + sum(c.get("evaluations", 0) for c in conventions.values())
                                 + sum(v["evaluations"] for d in diagnostics.values()
                                       for k, v in d.items() if k != "params")),
        "total_wall_time_s": time.perf_counter() - t0,
    }
    record = to_jsonable(record)
    if cache_path is not None:
        write_results(cache_path, record)
    return record


def check_study_matches(study, Q_diag, R, box, fixed_m_j):
    """Raise ``ValueError`` if a cached study was computed for other weights, box or m_j.

    A cache is only valid for the problem it solved; the message says to rerun the
    search (``rerun_search=True``).
    """
    s = study["main_fit"]["settings"]
    q, r = validate_weights(Q_diag, R)
    problems = []
    if not np.allclose(s["Q_diag"], q, rtol=1e-12, atol=0):
        problems.append(f"Q_diag {s['Q_diag']} != {q.tolist()}")
    if not math.isclose(s["R"], r, rel_tol=1e-12):
        problems.append(f"R {s['R']} != {r}")
    for name, pair in box.as_dict().items():
        if not np.allclose(s["box"][name], pair, rtol=1e-12, atol=0):
            problems.append(f"{name} {s['box'][name]} != {list(pair)}")
    if s["fixed_m_j"] is None or not math.isclose(s["fixed_m_j"], fixed_m_j, rel_tol=1e-12):
        problems.append(f"fixed_m_j {s['fixed_m_j']} != {fixed_m_j}")
    if problems:
        raise ValueError("the cached plant-fit study was computed for a different problem ("
                         + "; ".join(problems) + "): rerun it with rerun_search=True")


def diagnostics_summary(study, label):
    """Joint-scaling and sensitivity numbers of one plant of the study (``"default"``, ``"best"``).

    Returns
    -------
    dict
        ``max_rel_diff`` (largest relative change of ``K`` under joint scaling, NaN if that
        check failed), ``singular_values`` (3, of the Jacobian of the residuals in
        ``log(m_j, m_p, k_t)``; NaN if it failed), ``sv13 = s1/s3`` (inf if ``s3 = 0``) and
        ``sv12 = s1/s2``.
    """
    d = study["diagnostics"][label]
    js, sens = d["joint_scaling"], d["sensitivity"]
    sv = np.array(sens.get("singular_values", [np.nan] * 3), dtype=float)
    return {"max_rel_diff": float(js.get("max_rel_diff", np.nan)), "singular_values": sv,
            "sv13": float(sv[0] / sv[2]) if sv[2] > 0 else float("inf"),
            "sv12": float(sv[0] / sv[1])}


def reading_gain_error(reading, gain):
    """``|r_i|`` [%] of ``gain`` (a :data:`GAIN_NAMES` name) for one reading's fit; NaN if it
    has no certified ``K``."""
    if "error" in reading:
        return float("nan")
    return abs(100.0 * float(reading["rel_error"][gain]))


def _main(argv=None):
    ap = argparse.ArgumentParser(description="Run the plant-recovery study of notebook 07 "
                                 "and write its cache.")
    ap.add_argument("--out", required=True, help="cache JSON path")
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    rec = run_plant_recovery_study(a.out, seed=a.seed)
    print(json.dumps({k: rec["main_fit"][k] for k in ("params_fit", "K_fit", "rel_error",
                                                      "evaluations")}, indent=1))
    print(f"total evaluations {rec['total_evaluations']}, "
          f"wall time {rec['total_wall_time_s']:.1f} s")


if __name__ == "__main__":
    _main()



def confirmation_sentence(worst_margin, K_check, K_cached):
    """Chapter 7's sentence on re-synthesising the cached best plant.

    ``worst_margin`` is the smallest LMI margin of the re-synthesis re-evaluated in numpy
    (positive = strictly satisfied): certified only when positive
    (:func:`jibcrane_core.book.wording.margin_phrase`). Cases for the agreement with the cached
    gain: identical, equal to a relative difference, or not finite.
    """
    K_check, K_cached = np.asarray(K_check, float), np.asarray(K_cached, float)
    rel = float(np.abs(K_check - K_cached).max() / np.abs(K_cached).max())
    if rel == 0.0:
        agree = "reproduces the cached $K$ exactly"
    elif math.isfinite(rel):
        agree = f"reproduces the cached $K$ to a relative {number(rel, 2)}"
    else:
        agree = "does not give a finite $K$ to compare with the cached one"
    return f"At the re-synthesis {margin_phrase(worst_margin)}; it {agree}."


#: A direction this many times weaker than the strongest is one ``K`` "barely depends on".
WEAK_DIRECTION_RATIO = 10.0


def identifiability_paragraph(summaries, m_j, mu, scale_factors):
    """Chapter 7's paragraph on what ``K`` identifies, from :func:`diagnostics_summary`.

    ``summaries``: ``{"default": ..., "best": ...}``; ``m_j`` the held trolley mass [kg],
    ``mu`` the best plant's ``m_p/m_j``, ``scale_factors`` the joint-scaling factors (words).
    Cases per plant: a check that did not run to the end (NaN: no certified ``K`` at a scaled
    or perturbed plant), said so instead of quoting a number; a third singular value of zero
    (an exactly unidentifiable direction); the mass ratio weak (more than
    :data:`WEAK_DIRECTION_RATIO` times below the actuator gain) or not.
    """
    d, b = summaries["default"], summaries["best"]

    def js(x, where):
        return (f"change by at most {number(x, 2)} (relative)" if math.isfinite(x) else
                f"could not be compared (the joint-scaling check found no certified $K$ at a "
                f"scaled {where})")

    def below(ratio):
        return ("one singular value zero, i.e. infinitely far below the largest"
                if math.isinf(ratio) else
                f"one singular value {number(ratio, 3)} times below the largest")

    sv_ok = all(math.isfinite(v) for v in d["singular_values"])
    s = (f"At the default plant the gains {js(d['max_rel_diff'], 'default plant')} when all "
         f"three parameters are scaled together by {scale_factors}")
    if sv_ok:
        s += (f", and the Jacobian of the residuals in log-parameters has {below(d['sv13'])}, "
              "with right singular vector $(1, 1, 1)/\\sqrt3$: **only two combinations are "
              "identifiable**, e.g. $m_p/m_j$ and $k_t/(m_j - m_p)$ — the same two that define "
              "the reduced model (33). The joint scale of the plant is not identifiable from $K$, "
              f"and $m_j$ can be held (here at {quantity(m_j, 'kg')}) without loss. Of the two "
              "remaining directions the actuator gain (largest singular value) is sharply "
              "determined — it sets the size of all five gains — and the mass ratio "
              f"{number(d['sv12'], 3)} times less.")
    else:
        s += (". The sensitivity of the residuals could not be computed at the default plant "
              "(no certified $K$ at a perturbed plant), so the identifiable combinations are "
              f"not measured here; $m_j$ is held at {quantity(m_j, 'kg')}.")
    s += f"\n\nAt the best plant joint scaling {js(b['max_rel_diff'], 'best plant')}".replace(
        "joint scaling change by", "joint scaling changes the gains by").replace(
        "joint scaling could", "the gains could")
    if all(math.isfinite(v) for v in b["singular_values"]):
        sv = b["singular_values"]
        s += (f", and the Jacobian has singular values {number(sv[0], 3)}, {number(sv[1], 2)} "
              f"and {number(sv[2], 1)}, the smallest again along $(1, 1, 1)/\\sqrt3$. Its "
              f"mass-ratio direction is {number(b['sv12'], 3)} times weaker than the actuator "
              f"gain: with $m_p/m_j$ = {number(mu, 3)}, ")
        s += ("$K$ barely depends on the load any more." if b["sv12"] > WEAK_DIRECTION_RATIO
              else "$K$ still depends on the load.")
    else:
        s += ("; the sensitivity of the residuals could not be computed there (no certified "
              "$K$ at a perturbed plant).")
    return s
