"""Recovering the unpublished plant ``(m_j, m_p, k_t)`` from the gain of eq. (32).

:func:`fit_plant` minimises the relative gain error of
:class:`jibcrane_core.mathematics.gain_fit.GainFitObjective` (Theorem 1's ``K`` for a plant
against eq. (32)) by a scrambled-Sobol global stage followed by bounded trust-region least
squares from the best few samples. :func:`gain_sensitivity`, :func:`joint_scaling_check` and
:func:`tie_break_spread` measure what the gain can identify.

Identifiability
---------------
Scaling ``(m_j, m_p, k_t)`` jointly by ``s`` scales the algebraic rows 6-7 of eq. (28)
(and ``B~_d``) by ``s``; the congruence ``T = diag(I_5, s^-1 I_2)`` on the rows with
``X_d -> X_d T^T`` maps feasible points onto feasible points with the same ``Y`` and
``X11``, so ``K`` is unchanged. Only two combinations are identifiable, e.g. the mass
ratio ``m_p / m_j`` and the actuator gain ``k_t / (m_j - m_p)``; the fit can therefore
fix ``m_j`` (``fixed_m_j``) and search the other two, which
:func:`joint_scaling_check` and :func:`gain_sensitivity` verify numerically.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares
from scipy.stats import qmc

from .gain_fit import (FAILURE_RESIDUAL, FIT_REFINE_REL, GAIN_NAMES, EvaluationBudgetExhausted,
                       GainFitObjective)
from .printed import PAPER_K, PAPER_Q_DIAG
from .model import CraneParameters
from .checks import check_bounds, check_count, check_nonnegative, check_positive, check_vector

__all__ = [
    "DEFAULT_BOUNDS",
    "DiagnosticError",
    "PlantFitResult",
    "fit_plant",
    "gain_sensitivity",
    "joint_scaling_check",
    "tie_break_spread",
]

#: Search box of the plant parameters [kg, kg, N/A] (log-uniform inside).
DEFAULT_BOUNDS = {"m_j": (0.5, 10.0), "m_p": (0.01, 9.0), "k_t": (0.5, 500.0)}


class DiagnosticError(RuntimeError):
    """A diagnostic of the fit stopped at a synthesis without the gain it needs; ``status``
    is that synthesis's (an LMI certification status, or ``"unrefined"``: certified, but
    without the tie-break point the diagnostic compares)."""

    def __init__(self, message, status):
        super().__init__(message)
        self.status = status


# --------------------------------------------------------------------------------------
# The fit
# --------------------------------------------------------------------------------------
@dataclass
class PlantFitResult:
    """Outcome of :func:`fit_plant`.

    ``params_fit`` is the best certified plant, ``K_fit`` its gain (paper units),
    ``rel_error`` the unweighted relative error per gain; ``evaluations`` the number of
    syntheses attempted, with ``failures`` (uncertified), ``rejected`` (``m_j <= m_p``,
    no solve) and ``unrefined`` (certified, but only the step-1 point was available); ``samples`` the global-stage points and their cost; ``local_runs`` one
    record per local start.
    """

    params_fit: dict
    K_fit: np.ndarray
    K_target: np.ndarray
    rel_error: np.ndarray
    cost: float
    evaluations: int
    failures: int
    rejected: int
    wall_time_s: float
    synthesis_time_s: float
    budget_exhausted: bool
    free_names: tuple
    z_fit: np.ndarray
    settings: dict
    unrefined: int = 0
    samples: list = field(default_factory=list)
    local_runs: list = field(default_factory=list)
    history: list = field(default_factory=list)

    def as_dict(self, with_history=False):
        d = {
            "params_fit": self.params_fit,
            "K_fit": np.asarray(self.K_fit).tolist(),
            "K_target": np.asarray(self.K_target).tolist(),
            "rel_error": dict(zip(GAIN_NAMES, np.asarray(self.rel_error).tolist())),
            "cost": self.cost,
            "evaluations": self.evaluations,
            "failures": self.failures,
            "rejected": self.rejected,
            "unrefined": self.unrefined,
            "wall_time_s": self.wall_time_s,
            "synthesis_time_s": self.synthesis_time_s,
            "budget_exhausted": self.budget_exhausted,
            "free_names": list(self.free_names),
            "z_fit": np.asarray(self.z_fit).tolist(),
            "settings": self.settings,
            "samples": self.samples,
            "local_runs": self.local_runs,
        }
        if with_history:
            d["history"] = self.history
        return d


def _log_bounds(bounds, names):
    lo, hi = [], []
    for name in names:
        if name not in bounds:
            raise ValueError(f"bounds must give a (lower, upper) pair for {name!r}")
        b = check_bounds(f"bounds[{name!r}]", bounds[name], allow_degenerate=False,
                         lower_min=0.0, strict_lower=True)
        lo.append(math.log(b[0]))
        hi.append(math.log(b[1]))
    return np.array(lo), np.array(hi)


def fit_plant(K_target=PAPER_K, box=None, Q_diag=PAPER_Q_DIAG, R=1.0, *, bounds=None,
              fixed_m_j=None, convention="SI", gain_weights=None, n_sobol=32, n_local=2,
              local_max_evaluations=40, max_evaluations=None, x0=None, seed=0,
              failure_residual=FAILURE_RESIDUAL, diff_step=1e-2, refine_rel=FIT_REFINE_REL,
              shared_cache=None):
    """Fit ``(m_j, m_p, k_t)`` so that Theorem 1's ``K`` matches ``K_target`` (eq. 32).

    Minimises ``sum_i r_i^2`` with ``r_i`` the weighted relative gain error (see
    :class:`GainFitObjective`) over the natural logs of the free parameters, inside
    ``bounds``: a scrambled Sobol sample of ``n_sobol`` points (global stage), then
    ``scipy.optimize.least_squares`` (``trf``, bounded, 2-point differences with
    ``diff_step``) from the ``n_local`` best distinct samples and from ``x0``.

    Parameters
    ----------
    K_target, box, Q_diag, R, convention, gain_weights, failure_residual :
        See :class:`GainFitObjective` (also ``refine_rel``, ``shared_cache``).
    bounds : dict, optional
        ``{"m_j": (lo, hi), "m_p": (lo, hi), "k_t": (lo, hi)}`` (default
        :data:`DEFAULT_BOUNDS`); ``m_j`` is ignored when ``fixed_m_j`` is set.
    fixed_m_j : float, optional
        Hold ``m_j`` (the joint scale is not identifiable, see module notes).
    n_sobol : int
        Global-stage samples (0 allowed with ``x0``).
    n_local : int
        Local runs started from the best samples.
    local_max_evaluations : int
        Syntheses allowed to each local run (including its finite differences).
    max_evaluations : int, optional
        Hard budget of syntheses for the whole fit.
    x0 : dict, optional
        Extra local start ``{"m_p": .., "k_t": ..}`` (and ``"m_j"`` unless fixed).
    seed : int
        Seed of the Sobol scrambling.

    Returns
    -------
    PlantFitResult

    Raises
    ------
    ValueError
        Bad inputs (before any synthesis).
    RuntimeError
        No evaluated plant produced a certified ``K``.
    """
    n_sobol = check_count("n_sobol", n_sobol)
    n_local = check_count("n_local", n_local)
    local_max_evaluations = check_count("local_max_evaluations", local_max_evaluations)
    diff_step = check_positive("diff_step", diff_step)
    seed = check_count("seed", seed)
    obj = GainFitObjective(K_target, box, Q_diag, R, convention=convention,
                           fixed_m_j=fixed_m_j, gain_weights=gain_weights,
                           failure_residual=failure_residual,
                           max_evaluations=max_evaluations, refine_rel=refine_rel,
                           shared_cache=shared_cache)
    bounds = _search_bounds(obj, DEFAULT_BOUNDS if bounds is None else bounds)
    names = obj.free_names
    lo, hi = _log_bounds(bounds, names)
    z_starts_extra = [] if x0 is None else [_start_from(x0, names, lo, hi)]
    if n_sobol == 0 and not z_starts_extra:
        raise ValueError("n_sobol must be > 0 unless x0 is given")

    t_start = time.perf_counter()
    samples, local_runs, exhausted = _search(obj, lo, hi, z_starts_extra, n_sobol, seed,
                                             n_local, local_max_evaluations, diff_step)
    return _fit_result(obj, samples, local_runs, exhausted, t_start, _settings(
        obj, bounds, n_sobol=n_sobol, n_local=n_local,
        local_max_evaluations=local_max_evaluations, max_evaluations=max_evaluations,
        seed=seed, diff_step=diff_step))


def _search(obj, lo, hi, z_starts_extra, n_sobol, seed, n_local, local_max_evaluations,
            diff_step):
    """The fit's two stages: the Sobol sample, then the local runs from its best points and
    the extra starts, until the budget is exhausted. ``(samples, local_runs, exhausted)``."""
    samples, exhausted = _global_stage(obj, lo, hi, n_sobol, seed)
    starts = _local_starts(samples, z_starts_extra, n_local, lo, hi)
    local_runs = []
    for z0 in starts:
        if exhausted:
            break
        run, exhausted = _local_run(obj, z0, lo, hi, local_max_evaluations, diff_step)
        local_runs.append(run)
    return samples, local_runs, exhausted


def _fit_result(obj, samples, local_runs, exhausted, t_start, settings):
    """The :class:`PlantFitResult` of the best certified plant the objective evaluated."""
    cost, rec = _best_certified(obj)
    m_j, m_p, k_t = rec["params"]
    K_fit = np.asarray(rec["K"])
    z_fit = np.log([m_p, k_t] if obj.fixed_m_j is not None else [m_j, m_p, k_t])
    return PlantFitResult(
        params_fit={"m_j": m_j, "m_p": m_p, "k_t": k_t, "g": CraneParameters().g},
        K_fit=K_fit, K_target=obj.K_target.copy(),
        rel_error=(K_fit - obj.K_target) / np.abs(obj.K_target), cost=cost,
        evaluations=obj.n_syntheses, failures=obj.n_failures, rejected=obj.n_rejected,
        wall_time_s=time.perf_counter() - t_start, synthesis_time_s=obj.synthesis_time_s,
        budget_exhausted=exhausted, free_names=tuple(obj.free_names), z_fit=z_fit,
        settings=settings, unrefined=obj.n_unrefined, samples=samples,
        local_runs=local_runs, history=obj.history,
    )


def _settings(obj, bounds, **stages):
    """The record of what the fit was asked (search box, objective, stages)."""
    return {
        "bounds": {k: list(v) for k, v in bounds.items()},
        "fixed_m_j": obj.fixed_m_j,
        "convention": obj.convention.as_dict(),
        "gain_weights": obj.gain_weights.tolist(),
        "Q_diag": list(obj.Q_diag),
        "Q_design": list(obj.Q_design),
        "R": obj.R,
        "box": obj.box.as_dict(),
        **stages,
        "failure_residual": obj.failure_residual,
        "refine_rel": obj.refine_rel,
    }


def _search_bounds(obj, bounds):
    """The search box: ``bounds`` with ``m_p`` kept below a held ``m_j`` (there ``m_p <
    m_j`` is a bound, not a rejection)."""
    bounds = dict(bounds)
    if obj.fixed_m_j is not None and "m_p" in bounds:
        b = check_bounds("bounds['m_p']", bounds["m_p"], allow_degenerate=False)
        if b[0] >= obj.fixed_m_j:
            raise ValueError(f"bounds['m_p'] lower {b[0]!r} must be < fixed_m_j "
                             f"{obj.fixed_m_j!r} (m_p < m_j)")
        bounds["m_p"] = (b[0], min(b[1], (1.0 - 1e-3) * obj.fixed_m_j))
    return bounds


def _start_from(x0, names, lo, hi):
    """The log-parameter point of the extra start ``x0``, checked against the box."""
    missing = [n for n in names if n not in x0]
    if missing:
        raise ValueError(f"x0 must give {', '.join(names)}; missing {missing}")
    z = np.array([math.log(check_positive(f"x0[{n!r}]", x0[n])) for n in names])
    if np.any(z < lo) or np.any(z > hi):
        raise ValueError(f"x0 must lie inside bounds, got {x0!r}")
    return z


def _global_stage(obj, lo, hi, n_sobol, seed):
    """The scrambled-Sobol samples (records with point, plant, cost, status, gain) and
    whether the evaluation budget ran out on the way."""
    samples = []
    if n_sobol == 0:
        return samples, False
    sobol = qmc.Sobol(d=len(lo), scramble=True, seed=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # balance warning for non-powers of 2
        u = sobol.random(n_sobol)
    try:
        for z in lo + u * (hi - lo):
            cost = obj.cost(z)
            _, rec = obj.gains(*obj.plant_values(z))
            samples.append({"z": z.tolist(), "params": rec["params"], "cost": cost,
                            "status": rec["status"], "K": rec["K"]})
    except EvaluationBudgetExhausted:
        return samples, True
    return samples, False


def _local_starts(samples, extra, n_local, lo, hi):
    """``extra`` first, then the best certified samples at least 5 % of the box apart in
    every direction (so that two starts do not repeat the same descent)."""
    starts = list(extra)
    for s in sorted(samples, key=lambda s: s["cost"]):
        if len(starts) >= n_local + len(extra):
            break
        z = np.array(s["z"])
        if s["status"] != "ok":
            continue  # a failed or rejected sample is no start
        if all(np.max(np.abs(z - z0) / (hi - lo)) > 0.05 for z0 in starts):
            starts.append(z)
    return starts


def _local_run(obj, z0, lo, hi, local_max_evaluations, diff_step):
    """One bounded trust-region least-squares run from ``z0`` within its own budget of
    syntheses; its record, and whether the whole fit's budget is used up."""
    n_before = obj.n_syntheses
    budget = obj.n_syntheses + local_max_evaluations
    saved_budget = obj.max_evaluations
    obj.max_evaluations = budget if saved_budget is None else min(budget, saved_budget)
    run, exhausted = {"z0": np.asarray(z0).tolist()}, False
    try:
        sol = least_squares(obj.residuals, z0, bounds=(lo, hi), method="trf",
                            diff_step=diff_step, x_scale=1.0, xtol=1e-5, ftol=1e-8,
                            gtol=1e-8, max_nfev=10 * local_max_evaluations)
        run.update(z=sol.x.tolist(), cost=float(2 * sol.cost), status=int(sol.status),
                   message=str(sol.message))
    except EvaluationBudgetExhausted:
        run.update(status="budget", message="local evaluation budget used up")
        exhausted = saved_budget is not None and obj.n_syntheses >= saved_budget
    obj.max_evaluations = saved_budget
    run["evaluations"] = obj.n_syntheses - n_before
    return run, exhausted


def _best_certified(obj):
    """(cost, record) of the best certified point of everything evaluated (global samples
    and local iterates)."""
    best = None
    for rec in obj.history:
        if rec["K"] is None:
            continue
        r = obj.gain_weights * (np.asarray(rec["K"]) - obj.K_target) / np.abs(obj.K_target)
        c = float(r @ r)
        if best is None or c < best[0]:
            best = (c, rec)
    if best is None:
        raise RuntimeError(f"fit_plant: none of the {obj.n_syntheses} syntheses produced a "
                           f"certified K ({obj.n_failures} failures, {obj.n_rejected} "
                           "rejected samples); widen the bounds or check the box")
    return best


# --------------------------------------------------------------------------------------
# Identifiability
# --------------------------------------------------------------------------------------
def gain_sensitivity(params, box=None, Q_diag=PAPER_Q_DIAG, R=1.0, *, convention="SI",
                     K_ref=PAPER_K, log_step=0.05, refine_rel=FIT_REFINE_REL):
    """Jacobian of the relative gains w.r.t. ``(log m_j, log m_p, log k_t)`` and its SVD.

    (Identifiability of the fit of eq. (32).)

    ``J_ij = d K_i / d log p_j / |K_ref_i|`` by central differences (6 syntheses), so
    ``J`` is the sensitivity of the fit's residuals. A (near-)zero singular value is a
    direction along which the gains do not change: the parameters are identifiable only
    up to it.

    Returns
    -------
    dict
        ``J`` (5x3), ``singular_values`` (3, descending), ``right_singular_vectors``
        (rows, in ``(log m_j, log m_p, log k_t)``), ``log_step``, ``evaluations``.

    Raises
    ------
    DiagnosticError
        If a perturbed synthesis is not certified, or has no tie-break point (no Jacobian
        without all six points).
    """
    if not isinstance(params, CraneParameters):
        raise ValueError(f"params must be CraneParameters, got {type(params).__name__}")
    log_step = check_positive("log_step", log_step)
    K_ref = check_vector("K_ref", K_ref, 5)
    # Only tie-break points: a step-1 fallback would jump by a few per cent.
    obj = GainFitObjective(K_ref, box, Q_diag, R, convention=convention,
                           refine_rel=refine_rel, require_refined=refine_rel > 0)
    z0 = np.log([params.m_j, params.m_p, params.k_t])
    J = np.empty((5, 3))
    steps = []
    # A perturbed plant can miss certification (or the tie-break): retry the column with
    # the step doubled, then halved, before giving up.
    for j in range(3):
        for h in (log_step, 2 * log_step, log_step / 2):
            cols, failed = [], None
            for sgn in (1.0, -1.0):
                z = z0.copy()
                z[j] += sgn * h
                K, rec = obj.gains(*np.exp(z))
                if K is None:
                    failed = rec
                    break
                cols.append(K)
            if failed is None:
                break
        if failed is not None:
            raise DiagnosticError(f"gain_sensitivity: synthesis at {failed['params']} not "
                                  f"certified (status {failed['status']!r}) for any step",
                                  failed["status"])
        J[:, j] = (cols[0] - cols[1]) / (2 * h) / np.abs(K_ref)
        steps.append(h)
    _, s, Vt = np.linalg.svd(J)
    return {"J": J, "singular_values": s, "right_singular_vectors": Vt,
            "log_step": steps, "evaluations": obj.n_syntheses}


def joint_scaling_check(params, factors=(0.1, 10.0), box=None, Q_diag=PAPER_Q_DIAG, R=1.0,
                        *, refine_rel=FIT_REFINE_REL):
    """``K`` for ``(s m_j, s m_p, s k_t)`` at each factor ``s`` against ``s = 1``.

    Tests the congruence argument of the module notes (the optimal ``K`` is invariant
    under joint scaling of the algebraic rows).

    Returns
    -------
    dict
        ``factors`` (including 1), ``K`` per factor (rows), ``max_rel_diff`` (largest
        ``|K_i(s) - K_i(1)| / |K_i(1)|`` over factors and gains), ``refined`` per factor
        (whether that ``K`` is the tie-break point), ``evaluations``.
    """
    if not isinstance(params, CraneParameters):
        raise ValueError(f"params must be CraneParameters, got {type(params).__name__}")
    factors = [1.0] + [check_positive("factors[i]", f) for f in factors]
    obj = GainFitObjective(PAPER_K, box, Q_diag, R, refine_rel=refine_rel)
    Ks, refined = [], []
    for s in factors:
        K, rec = obj.gains(s * params.m_j, s * params.m_p, s * params.k_t)
        refined.append(rec.get("refined"))
        if K is None:
            raise DiagnosticError(f"joint_scaling_check: synthesis at factor {s} not "
                                  f"certified (status {rec['status']!r})", rec["status"])
        Ks.append(K)
    Ks = np.array(Ks)
    rel = np.abs(Ks[1:] - Ks[0]) / np.abs(Ks[0])
    return {"factors": factors, "K": Ks, "max_rel_diff": float(rel.max()),
            "refined": refined, "evaluations": obj.n_syntheses}


# --------------------------------------------------------------------------------------
# How flat Theorem 1's optimum is in K
# --------------------------------------------------------------------------------------
def tie_break_spread(params, slacks=(0.0, 1e-4, 1e-3), box=None, Q_diag=PAPER_Q_DIAG, R=1.0):
    """``K`` of Theorem 1 for several tie-break slacks ``rho`` (how flat the optimum is in K).

    Returns
    -------
    dict
        ``slacks``, ``K`` (rows; ``None`` if not certified), ``refined`` flags,
        ``cost_bound`` per slack, ``spread`` (``ptp`` of each gain over the certified rows
        relative to the ``rho = 1e-4`` gain), ``evaluations``.
    """
    if not isinstance(params, CraneParameters):
        raise ValueError(f"params must be CraneParameters, got {type(params).__name__}")
    rows, refined, bounds = [], [], []
    n = 0
    for rho in slacks:
        obj = GainFitObjective(PAPER_K, box, Q_diag, R, refine_rel=check_nonnegative(
            "slacks[i]", rho))
        K, rec = obj.gains(params.m_j, params.m_p, params.k_t)
        n += obj.n_syntheses
        rows.append(rec["K"])
        refined.append(rec.get("refined"))
        bounds.append(rec.get("cost_bound"))
    good = np.array([r for r in rows if r is not None])
    ref = np.abs(good[min(1, len(good) - 1)]) if len(good) else None
    spread = (np.ptp(good, axis=0) / ref).tolist() if len(good) > 1 else None
    return {"slacks": list(slacks), "K": rows, "refined": refined, "cost_bound": bounds,
            "spread": spread, "evaluations": n}

