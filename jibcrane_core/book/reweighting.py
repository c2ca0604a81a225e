"""Theorem 1 re-weighted to a given effort: the ``theorem1_reweighted`` design of chapters 8 and 9.

Theorem 1 (eqs. 4-8) with the integral weight of eq. (31) multiplied by ``c``, ``c`` searched
on a grid and by bisection so that the peak current of the step run with stick-slip friction
(eqs. 24, 36) equals a target (the effort reference design's,
:func:`jibcrane_core.book.designs.build_controllers`): :func:`reweighted_theorem1`, its
weights :func:`reweighted_q`, its rule :func:`check_integral_weight` and the runs that measure
the effort (:func:`friction_runs`).
"""

from __future__ import annotations

import numpy as np

from ..mathematics import lq, theorem1
from ..mathematics import simulate as sim
from ..mathematics.certify import LMICertificationError
from ..mathematics.checks import check_count, check_positive
from ..mathematics.model import N_AUG
from .chapter5 import DT_OUT

__all__ = ["INTEGRAL_WEIGHT_INDEX", "EFFORT_TOLERANCE", "MAX_REWEIGHT_SOLVES", "REWEIGHT_GRID",
           "EFFORT_MEASURE", "friction_runs", "reweighted_theorem1", "check_integral_weight",
           "reweighted_q"]

#: Entry of the 7 ``Q_diag`` entries of eq. (31) that weights the integral state ``z``
#: (descriptor state ``[xi, gamma, xi', gamma', z, xi'', gamma'']``).
INTEGRAL_WEIGHT_INDEX = N_AUG - 1
#: Relative tolerance on the peak current of the re-weighted design against its reference.
EFFORT_TOLERANCE = 0.02
#: Theorem 1 solves allowed to the bisection of the re-weighting search (after its grid).
MAX_REWEIGHT_SOLVES = 8
#: Factors ``c`` of the integral weight solved first (half decades from 0.1 to 1000).
REWEIGHT_GRID = tuple(float(c) for c in 10.0 ** np.arange(-1.0, 3.001, 0.5))
#: The effort the re-weighted design matches (its RMS current is reported beside it).
EFFORT_MEASURE = "peak_current"
_RUN_KEYS = ("peak_current", "rms_current", "iae", "overshoot", "final_error",
             "settling_time")


def friction_runs(params, scenarios, t_final, box):
    """Peak and RMS current, IAE, overshoot, final error, settling and status of each run of
    ``scenarios`` (the step with stick-slip friction), in one batch sampled at chapter 5's
    ``DT_OUT``."""
    runs = sim.simulate_batch(params, scenarios, t_final, dt_out=DT_OUT, box=box)
    met = runs.metrics()
    rms = sim.rms_current(runs.channel("u"))
    return [{"peak_current": float(met["peak_u"][i]), "rms_current": float(rms[i]),
             "iae": float(met["iae"][i]), "overshoot": float(met["overshoot"][i]),
             "final_error": float(met["steady_state_error"][i]),
             "settling_time": float(met["settling_time"][i]),
             "status": runs.status_names[i]} for i in range(len(scenarios))]


def reweighted_theorem1(params, box, Q_diag, R, target_peak, r, t_final, profile, *,
                        theorem1_result=None, tolerance=EFFORT_TOLERANCE,
                        max_solves=MAX_REWEIGHT_SOLVES, grid=REWEIGHT_GRID):
    """Theorem 1 (eqs. 4-8) with the integral weight of eq. (31) times ``c``, at a given peak current.

    What is matched (:data:`EFFORT_MEASURE`): the peak motor current ``max |I_j|`` of the
    step run with stick-slip friction (eqs. 24, 36; LQ only, the nonlinear plant, ``r``,
    ``profile``, ``t_final``, the default error-controlled integration) equals
    ``target_peak`` within ``tolerance`` (relative); the RMS current of every run is
    recorded beside it. ``Q_diag[INTEGRAL_WEIGHT_INDEX]`` (the weight of ``z``) is
    multiplied by ``c``; the other weights and ``R`` are kept. ``c = 1`` is Theorem 1 itself
    (``theorem1_result`` if given, not counted as a solve).

    The search solves Theorem 1 at every ``c`` of ``grid`` (so the reader sees how peak and
    RMS current, IAE, overshoot and final error move with ``c``), then bisects ``log10 c``
    in the grid interval nearest ``c = 1`` where the peak current crosses the target, at most
    ``max_solves`` further solves, each certified by
    :func:`jibcrane_core.mathematics.theorem1.robust_lq_gain`. A solve that fails, or a run
    that is not ``"ok"``, is recorded and bounds no interval.

    Returns
    -------
    result : RobustLQResult or None
        The design whose peak current matches (``None`` if none did).
    record : dict
        ``target_peak_current``, ``tolerance``, ``effort_measure``, ``tries`` (each ``c`` in
        order with its ``status``, ``peak_current``, ``rms_current``, ``iae``,
        ``overshoot``, ``final_error``, ``settling_time``, ``cost_bound``, ``counted``,
        ``stage`` "grid" or "bisection"), ``c`` (chosen, or ``None``), ``matched``,
        ``n_solves``, ``n_grid``, ``n_bisection``.
    """
    q, R = lq.validate_weights(Q_diag, R)
    target = check_positive("target_peak", target_peak)
    tolerance = check_positive("tolerance", tolerance)
    max_solves = check_count("max_solves", max_solves, 0)
    grid = np.asarray(grid, dtype=float)
    if grid.ndim != 1 or grid.size == 0 or not np.all(np.isfinite(grid) & (grid > 0)):
        raise ValueError(f"grid must be a non-empty list of factors c > 0, got {grid!r}")
    check_integral_weight(q, "to re-weight it")
    return _Reweighting(params, box, q, R, target, tolerance, r, t_final, profile,
                        theorem1_result).search(grid, max_solves)


def check_integral_weight(q, purpose):
    """The re-weighting's rule: ``q`` weights the integral state ``z`` (else raise, for ``purpose``)."""
    if q[INTEGRAL_WEIGHT_INDEX] == 0:
        raise ValueError("Q_diag must weight the integral state z (entry "
                         f"{INTEGRAL_WEIGHT_INDEX}) {purpose}, got 0")


class _Reweighting:
    """The search of :func:`reweighted_theorem1` on its checked arguments: the tries so far,
    the designs whose run is ok (by ``log10 c``), and its steps."""

    def __init__(self, params, box, q, R, target, tolerance, r, t_final, profile,
                 theorem1_result):
        self.params, self.box, self.q, self.R = params, box, q, R
        self.target, self.tolerance = target, tolerance
        self.run = (r, t_final, profile)
        self.theorem1_result = theorem1_result
        self.tries, self.results = [], {}

    def _solve(self, log_c, stage):
        """Theorem 1 at ``c = 10^log_c`` (``theorem1_result`` at ``c = 1``, not counted) and
        its row of the tries; ``None`` for a solve that failed (recorded, never hidden)."""
        c = 10.0 ** log_c
        counted = not (log_c == 0.0 and self.theorem1_result is not None)
        row = {"c": float(c), "log10_c": float(log_c),
               "Q_diag": reweighted_q(self.q, c).tolist(), "counted": counted, "stage": stage}
        self.tries.append(row)
        try:
            th = self.theorem1_result if not counted else theorem1.robust_lq_gain(
                self.params, self.box, reweighted_q(self.q, c), self.R)
        except LMICertificationError as exc:
            row.update(status=f"not solved ({exc.status}; not a proof of infeasibility)",
                       cost_bound=float("nan"), **dict.fromkeys(_RUN_KEYS, float("nan")))
            return None
        row.update(cost_bound=float(th.cost_bound), K=th.K.tolist())
        return th

    def evaluate(self, log_cs, stage):
        """Solve at each ``log10 c``, run the solved designs in one batch; the relative
        errors of their peak currents against the target (ok runs only)."""
        solved = []
        for log_c in log_cs:
            th = self._solve(log_c, stage)
            if th is not None:
                solved.append((log_c, th, self.tries[-1]))
        r, t_final, profile = self.run
        runs = friction_runs(self.params, [sim.Scenario(th.K, r=r, friction="stick-slip",
                                                        profile=profile)
                                           for _, th, _ in solved],
                             t_final, self.box) if solved else []
        errors = {}
        for (log_c, th, row), run in zip(solved, runs):
            row.update(status=f"solved ({th.info.status}); run {run['status']}",
                       **{k: run[k] for k in _RUN_KEYS})
            if run["status"] == "ok":
                self.results[log_c] = th
                errors[log_c] = run["peak_current"] / self.target - 1.0
        return errors

    def done(self, log_c):
        """``(design, record)`` of the search ended at ``log_c`` (``None``: not matched)."""
        tries = self.tries
        return (None if log_c is None else self.results[log_c]), {
            "target_peak_current": self.target, "tolerance": self.tolerance,
            "effort_measure": EFFORT_MEASURE, "tries": tries,
            "c": None if log_c is None else float(10.0 ** log_c),
            "matched": log_c is not None, "n_solves": sum(t["counted"] for t in tries),
            "n_grid": sum(t["stage"] == "grid" and t["counted"] for t in tries),
            "n_bisection": sum(t["stage"] == "bisection" for t in tries),
            "integral_weight_index": INTEGRAL_WEIGHT_INDEX}

    def search(self, grid, max_solves):
        """The grid (with ``c = 1``), then at most ``max_solves`` bisection steps of
        ``log10 c`` in the crossing interval nearest ``c = 1``."""
        log_grid = sorted(set(np.round(np.log10(grid), 12).tolist()) | {0.0})
        errors = self.evaluate(log_grid, "grid")
        good = sorted(errors)
        matched = [lc for lc in good if abs(errors[lc]) <= self.tolerance]
        if matched:
            return self.done(min(matched, key=abs))
        brackets = [(a, b) for a, b in zip(good, good[1:]) if errors[a] * errors[b] < 0]
        if not brackets:
            return self.done(None)
        lo, hi = min(brackets, key=lambda ab: min(abs(ab[0]), abs(ab[1])))
        for _ in range(max_solves):
            mid = 0.5 * (lo + hi)
            err = self.evaluate([mid], "bisection").get(mid)
            if err is None:
                break
            if abs(err) <= self.tolerance:
                return self.done(mid)
            lo, hi = (mid, hi) if err * errors[lo] > 0 else (lo, mid)
            errors[mid] = err
        return self.done(None)


def reweighted_q(Q_diag, c):
    """``Q_diag`` of eq. (31) with the integral weight (entry :data:`INTEGRAL_WEIGHT_INDEX`) times ``c``."""
    q = np.array(Q_diag, dtype=float)
    q[INTEGRAL_WEIGHT_INDEX] *= check_positive("c", c)
    return q
