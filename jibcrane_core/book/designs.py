"""The controllers the book compares (chapters 8 and 9), built once: gains, schedules, MRAC.

Nine designs, each a :class:`Controller` (``u = -K(l) x~`` of eq. (11), package convention):

* ``theorem1``: the robust LQ gain of Theorem 1 (eqs. 4-8) on the box (29) with the weights
  of eq. (31) (:func:`jibcrane_core.mathematics.theorem1.robust_lq_gain`);
* ``theorem1_mrac_printed``: the same gain with the paper's MRAC (eqs. 12-15, error model as
  printed) at the given ``gamma_s``, ``sigma``; ``P`` of eq. (15) from
  :func:`jibcrane_core.mathematics.lyapunov.lyapunov_P` on the rope range;
* ``theorem1_mrac_best``: the same MRAC at the best supported rate of chapter 5's study
  (:data:`jibcrane_core.book.chapter5_runs.GAMMA_GRID`, rule
  :func:`jibcrane_core.mathematics.simulate.best_supported_rate`);
* ``scheduled_common``, ``scheduled_pdlf``: chapter 8's gains scheduled on ``l``
  (:func:`jibcrane_core.mathematics.scheduled.scheduled_lq_gain`), tabulated for the
  simulator;
* ``frozen_lqr``: the Riccati LQR of the frozen plant at 61 lengths, interpolated in ``l``
  (no proof while ``l`` moves);
* ``theorem1_dob``: Theorem 1's gain with a momentum observer of the lumped trolley force and
  the compensation ``I = u_nom - d^/k_t`` (:mod:`jibcrane_core.mathematics.disturbance_observer`,
  bandwidth ``dob_bandwidth``);
* ``theorem1_coulomb_ff``: Theorem 1's gain with a Coulomb feed-forward of one nominal level
  ``I = u_nom + f^_c sgn(xi')/k_t``;
* ``theorem1_reweighted``: Theorem 1 with the integral weight of eq. (31) multiplied by ``c``,
  ``c`` searched on a grid and by bisection so that the peak current under stick-slip
  friction equals the effort reference design's (:func:`reweighted_theorem1`).

:func:`build_controllers` builds the requested ones and a :class:`DesignRecord` of how (solver
results, what was not solved, the MRAC rate scan, the re-weighting search);
:func:`comparison_profile` is the rope profile of the step experiment of chapters 8 and 9
(lowering the load), :func:`comparison_profiles` both hoist directions of it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from ..mathematics import disturbance_observer as dob, lq, lyapunov, scheduled, theorem1
from ..mathematics import simulate as sim
from ..mathematics.certify import LMICertificationError
from ..mathematics.checks import check_choice, check_count, check_nonnegative, check_positive, \
    check_reference_step
from ..mathematics.model import N_AUG, CraneParameters, UncertaintyBox
from .chapter5 import DT_OUT
from .chapter5_runs import GAMMA_GRID

__all__ = [
    "DESIGN_NAMES", "LABELS", "TEX_LABELS", "N_FROZEN_LENGTHS", "INTEGRAL_WEIGHT_INDEX",
    "EFFORT_TOLERANCE", "MAX_REWEIGHT_SOLVES", "REWEIGHT_GRID", "EFFORT_MEASURE",
    "DOB_BANDWIDTH", "COULOMB_FF_LEVEL", "UNCERTIFIED_BECAUSE", "Controller", "DesignRecord",
    "comparison_profile", "comparison_profiles", "build_controllers", "reweighted_theorem1", "reweighted_q",
    "with_pointwise_mrac", "PLAIN_LABELS", "label_list", "COLOURS", "MARKERS",
]

DESIGN_NAMES = ("theorem1", "theorem1_mrac_printed", "theorem1_mrac_best",
                "scheduled_common", "scheduled_pdlf", "frozen_lqr", "theorem1_reweighted",
                "theorem1_dob", "theorem1_coulomb_ff")

#: Book labels of the scheduled designs of chapter 8, by their ``scheduled`` name.
TEX_LABELS = {"common": r"$K(l)$, common $X$", "pdlf": r"$K(l)$, $X(l)$"}
#: Book label of every design (math in ``$...$``).
LABELS = {
    "theorem1": "Theorem 1",
    "theorem1_mrac_printed": r"Theorem 1 + MRAC, printed $\gamma_s$",
    "theorem1_mrac_best": r"Theorem 1 + MRAC, best $\gamma_s$",
    "scheduled_common": TEX_LABELS["common"],
    "scheduled_pdlf": TEX_LABELS["pdlf"],
    "frozen_lqr": "frozen LQR",
    "theorem1_reweighted": r"Theorem 1, integral weight $\times c$",
    "theorem1_dob": "Theorem 1 + DOB",
    "theorem1_coulomb_ff": "Theorem 1 + Coulomb feed-forward",
}
#: The one colour of every design in every figure of the book (matplotlib's tab10 cycle; black
#: stays free for references and zero lines).
COLOURS = dict(zip(DESIGN_NAMES, ("C0", "C1", "C2", "C3", "C4", "C5", "C6", "C7", "C9")))
#: The one marker of every design, for scatter plots where colours alone would stack.
MARKERS = dict(zip(DESIGN_NAMES, "osD^vP*XH"))
#: The labels as plain text (glue:text is not parsed as Markdown), a subscript in Unicode: "γₛ".
PLAIN_LABELS = {n: label.replace("$", "").replace(r"\gamma_s", "γₛ").replace(r"\times", "×")
                for n, label in LABELS.items()}


def label_list(names, plain=False):
    """The labels of ``names`` joined by "; " (a label may hold a comma), "none" if empty."""
    labels = PLAIN_LABELS if plain else LABELS
    return "; ".join(labels[n] for n in names) if len(names) else "none"

#: Rope lengths of the frozen LQR table (uniform on the ``l`` range).
N_FROZEN_LENGTHS = 61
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
#: Default observer bandwidth [rad/s] of ``theorem1_dob`` (chapter 9's study, dob_study).
DOB_BANDWIDTH = 20.0
#: ``theorem1_coulomb_ff``'s one level [N]: eq. (36)'s last, wrong on its other two.
COULOMB_FF_LEVEL = 3.2
#: Why a design is not certified for the moving rope (the recommendation's words).
UNCERTIFIED_BECAUSE = {"frozen_lqr": "its gain is only stable at each frozen length"} | {
    n: f"Theorem 1's certificate covers its gain, not the {what}"
    for n, what in (("theorem1_dob", "observer's loop"), ("theorem1_coulomb_ff", "feed-forward"))}
#: How a frozen LQR design is obtained (table "obtained by").
_RICCATI = "Riccati at each $l$"


@dataclass(frozen=True, eq=False)
class Controller:
    """One design of the comparison: the gain ``K(l)`` of ``u = -K(l) x~`` (eq. 11), its table and MRAC.

    Attributes
    ----------
    name, label : str
        Its name in :data:`DESIGN_NAMES` and its book label.
    K : (5,) ndarray
        The constant gain, or ``K`` at the first node for a schedule (what
        :class:`jibcrane_core.mathematics.simulate.Scenario` is given).
    schedule : GainSchedule or None
        ``K(l)`` tabulated for the simulator (``None``: constant gain).
    mrac : MRACSetup or None
        The MRAC of eqs. (12)-(14) run on top (``None``: LQ only).
    certified : bool
        Whether an LMI certificate covers the box (29) (frozen LQR: no).
    how : str
        How it was obtained (solver status, or ``"Riccati at each $l$"``).
    gain_of_l : callable
        ``l -> K(l)`` (5,), the design's own gain (not the table).
    options : dict
        Scenario options of the design's friction compensation (``dob_bandwidth``,
        ``coulomb_ff_level``); empty for none.
    """

    name: str
    label: str
    K: np.ndarray = field(repr=False)
    schedule: sim.GainSchedule | None = field(repr=False)
    mrac: sim.MRACSetup | None = field(repr=False)
    certified: bool
    how: str
    gain_of_l: Callable = field(repr=False)
    options: dict = field(default_factory=dict)

    def scenario(self, r, friction, profile, **options):
        """The closed-loop run of this design (eq. 11, with eqs. 12-14 if it has an MRAC, and
        its friction compensation if it has one).

        ``options`` go to :class:`jibcrane_core.mathematics.simulate.Scenario` unchanged
        (``i_max``, ``sample_time``, ...), beside the design's own :attr:`options`.
        """
        return sim.Scenario(self.K, r=r, friction=friction, profile=profile,
                            schedule=self.schedule, mrac=self.mrac, **self.options, **options)


@dataclass(frozen=True, eq=False)
class DesignRecord:
    """How :func:`build_controllers` obtained its controllers.

    Attributes
    ----------
    theorem1 : RobustLQResult
        Theorem 1 on the box and weights.
    scheduled : dict
        ``"common"``/``"pdlf"`` -> ScheduledLQResult, or ``"not solved (status; not a proof
        of infeasibility)"``.
    frozen_lqr : dict or None
        ``l`` (lengths), ``K`` (gains, one row per length), ``J`` (``trace P(l)``).
    mrac_scan : dict or None
        Theorem 1 + MRAC over ``gamma_grid`` with stick-slip friction: ``metrics`` (per rate),
        ``lq_metrics`` (LQ only), ``supported``, ``inside``, ``ok``, ``gamma_best`` (chapter
        5's rule, NaN if no run is ok), ``best_metrics`` (``None`` if NaN).
    reweighting : dict or None
        The search of :func:`reweighted_theorem1`.
    left_out : dict
        Requested design -> why it is not among the controllers.
    times_s : dict
        Wall time of each step [s].
    """

    theorem1: theorem1.RobustLQResult
    scheduled: dict
    frozen_lqr: dict | None
    mrac_scan: dict | None
    reweighting: dict | None
    left_out: dict
    times_s: dict


def comparison_profile(box):
    """Rope profile of the step experiment: lower the load over 5/6 of the ``l`` range of eq. (29).

    A minimum-jerk change from ``l_min`` to ``l_min + 5/6 (l_max - l_min)`` starting at 0.5 s,
    lasting ``max(4 s, 1.01 x`` the shortest duration within the rate bounds ``)`` rounded up
    to 0.1 s; a constant mean length when a rate bound is 0. Checked inside ``box``.
    """
    if not isinstance(box, UncertaintyBox):
        raise ValueError(f"box must be an UncertaintyBox, got {box!r}")
    dl = box.l_bounds[1] - box.l_bounds[0]
    l_end = box.l_bounds[0] + 5 / 6 * dl
    v_max = min(abs(b) for b in box.ld_bounds)
    a_max = min(abs(b) for b in box.ldd_bounds)
    if v_max > 0 and a_max > 0:  # 1 % inside the rate bounds, and not faster than 4 s
        T_h = max(4.0, 1.01 * sim.HoistProfile.shortest_duration(box.l_bounds[0], l_end,
                                                                  v_max, a_max))
        profile = sim.HoistProfile(box.l_bounds[0], l_end, 0.5, float(np.ceil(T_h * 10) / 10))
    else:
        profile = sim.HoistProfile.constant(float(np.mean(box.l_bounds)))
    return profile.check_in_box(box)


def comparison_profiles(box):
    """Both hoist directions of the step experiment: ``"lowering"``
    (:func:`comparison_profile`) and ``"hauling_up"``, the same change reversed with the same
    timing (``l`` from the end length back to ``l_min``); a constant rope has one entry,
    ``"constant"``."""
    lowering = comparison_profile(box)
    if lowering.l_start == lowering.l_end:
        return {"constant": lowering}
    hauling = sim.HoistProfile(lowering.l_end, lowering.l_start, lowering.t_start,
                               lowering.duration).check_in_box(box)
    return {"lowering": lowering, "hauling_up": hauling}


def with_pointwise_mrac(params, controller, gamma_s, sigma):
    """The controller with the paper's MRAC (eqs. 12-14) on a pointwise ``P(l)`` of eq. (15).

    Chapter 8's rule for a scheduled gain: ``A_m(l) = A_s(l) - B_s(l) K_x(l)`` and ``P(l)``
    solving ``A_m^T P + P A_m = -I`` at each length
    (:func:`jibcrane_core.mathematics.scheduled.pointwise_lyapunov_P`), tabulated on the
    schedule's nodes. The controller must have a schedule and no MRAC.
    """
    if not isinstance(controller, Controller) or controller.schedule is None:
        raise ValueError("controller must be a scheduled Controller (with a GainSchedule)")
    if controller.mrac is not None:
        raise ValueError(f"controller {controller.name!r} already has an MRAC")
    mrac = sim.scheduled_mrac_setup(params, controller.schedule,
                                    scheduled.pointwise_lyapunov_P(params,
                                                                   controller.gain_of_l),
                                    gamma_s, sigma, error_model="paper")
    return replace(controller, mrac=mrac)


def _constant(name, K, how, mrac=None, certified=True):
    K = np.array(K, dtype=float)
    return Controller(name, LABELS[name], K, None, mrac, certified, how, lambda l: K.copy())


def _batch(params, scenarios, t_final, box):
    """Chapter 8's runs: error-controlled integration sampled at chapter 5's ``DT_OUT``."""
    return sim.simulate_batch(params, scenarios, t_final, dt_out=DT_OUT, box=box)


def _mrac_scan(params, box, th1, mrac_printed, sigma, r, t_final, profile, gamma_grid):
    """Theorem 1 + MRAC at every rate of ``gamma_grid`` and its best run by chapter 5's rule."""
    runs = _batch(params, [sim.Scenario(th1.K, r=r, friction="stick-slip", profile=profile)]
                  + [sim.Scenario(th1.K, r=r, friction="stick-slip", profile=profile,
                                  mrac=mrac_printed.with_rates(gs, sigma)) for gs in gamma_grid],
                  t_final, box)
    met_all = runs.metrics()
    lq_met = {k: float(v[0]) for k, v in met_all.items()}
    met = {k: np.asarray(v[1:]) for k, v in met_all.items()}
    ok = np.asarray(runs.ok)[1:]
    supported, _ = sim.claim_support(*sim.claim_ratios(lq_met, met), ok=ok)
    inside = ~sim.region_exit(runs.t, runs.channel("xi"), runs.channel("xi_d"))["left"][1:]
    gamma_best = sim.best_supported_rate(gamma_grid, met["iae"], supported, inside, ok)
    i_best = (int(np.flatnonzero(gamma_grid == gamma_best)[0]) if np.isfinite(gamma_best)
              else None)
    return {"gamma_grid": np.asarray(gamma_grid, dtype=float), "metrics": met,
            "lq_metrics": lq_met, "supported": np.asarray(supported, dtype=bool),
            "inside": inside, "ok": ok, "gamma_best": gamma_best,
            "any_supported": bool(np.any(supported)),
            "best_metrics": (None if i_best is None else
                             {k: float(v[i_best]) for k, v in met.items()})}


def _friction_runs(params, controllers, r, t_final, profile, box):
    """Peak and RMS current, IAE, overshoot, final error, settling and status of each
    controller's run with stick-slip friction (LQ only), in one batch."""
    runs = _batch(params, [c.scenario(r, "stick-slip", profile) for c in controllers],
                  t_final, box)
    met = runs.metrics()
    rms = sim.rms_current(runs.channel("u"))
    return [{"peak_current": float(met["peak_u"][i]), "rms_current": float(rms[i]),
             "iae": float(met["iae"][i]), "overshoot": float(met["overshoot"][i]),
             "final_error": float(met["steady_state_error"][i]),
             "settling_time": float(met["settling_time"][i]),
             "status": runs.status_names[i]} for i in range(len(controllers))]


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
    if q[INTEGRAL_WEIGHT_INDEX] == 0:
        raise ValueError("Q_diag must weight the integral state z (entry "
                         f"{INTEGRAL_WEIGHT_INDEX}) to re-weight it, got 0")
    tries, results = [], {}

    def evaluate(log_cs, stage):
        """Solve at each log10 c, run the solved designs in one batch; the errors."""
        solved = []
        for log_c in log_cs:
            c = 10.0 ** log_c
            counted = not (log_c == 0.0 and theorem1_result is not None)
            row = {"c": float(c), "log10_c": float(log_c), "Q_diag": reweighted_q(q, c).tolist(),
                   "counted": counted, "stage": stage}
            try:
                th = theorem1_result if not counted else theorem1.robust_lq_gain(
                    params, box, reweighted_q(q, c), R)
            except LMICertificationError as exc:  # recorded, never hidden
                row.update(status=f"not solved ({exc.status}; not a proof of infeasibility)",
                           cost_bound=float("nan"),
                           **dict.fromkeys(_RUN_KEYS, float("nan")))
                tries.append(row)
                continue
            row.update(cost_bound=float(th.cost_bound), K=th.K.tolist())
            tries.append(row)
            solved.append((log_c, th, row))
        runs = _friction_runs(params, [_constant("theorem1", th.K, "") for _, th, _ in solved],
                              r, t_final, profile, box) if solved else []
        errors = {}
        for (log_c, th, row), run in zip(solved, runs):
            row.update(status=f"solved ({th.info.status}); run {run['status']}",
                       **{k: run[k] for k in _RUN_KEYS})
            if run["status"] == "ok":
                results[log_c] = th
                errors[log_c] = run["peak_current"] / target - 1.0
        return errors

    def done(log_c):
        return {"target_peak_current": target, "tolerance": tolerance,
                "effort_measure": EFFORT_MEASURE, "tries": tries,
                "c": None if log_c is None else float(10.0 ** log_c),
                "matched": log_c is not None, "n_solves": sum(t["counted"] for t in tries),
                "n_grid": sum(t["stage"] == "grid" and t["counted"] for t in tries),
                "n_bisection": sum(t["stage"] == "bisection" for t in tries),
                "integral_weight_index": INTEGRAL_WEIGHT_INDEX}

    log_grid = sorted(set(np.round(np.log10(grid), 12).tolist()) | {0.0})
    errors = evaluate(log_grid, "grid")
    good = sorted(errors)
    matched = [lc for lc in good if abs(errors[lc]) <= tolerance]
    if matched:
        return results[min(matched, key=abs)], done(min(matched, key=abs))
    brackets = [(a, b) for a, b in zip(good, good[1:]) if errors[a] * errors[b] < 0]
    if not brackets:
        return None, done(None)
    lo, hi = min(brackets, key=lambda ab: min(abs(ab[0]), abs(ab[1])))
    for _ in range(max_solves):
        mid = 0.5 * (lo + hi)
        err = evaluate([mid], "bisection").get(mid)
        if err is None:
            break
        if abs(err) <= tolerance:
            return results[mid], done(mid)
        lo, hi = (mid, hi) if err * errors[lo] > 0 else (lo, mid)
        errors[mid] = err
    return None, done(None)


def _check_names(names, effort_reference):
    if isinstance(names, str):
        raise ValueError(f"names must be a sequence of design names, got the string {names!r}")
    names = tuple(names)
    if not names:
        raise ValueError("names must not be empty")
    for n in names:
        check_choice("names", n, DESIGN_NAMES)
    if len(set(names)) != len(names):
        raise ValueError(f"names must not repeat a design, got {names}")
    check_choice("effort_reference", effort_reference,
                 [n for n in DESIGN_NAMES if n != "theorem1_reweighted"])
    if "theorem1_reweighted" in names and effort_reference not in names:
        raise ValueError(f"effort_reference must be one of the designs built (names), got "
                         f"{effort_reference!r}")
    return names


def build_controllers(params, box, Q_diag, R, gamma_s, sigma, r, t_final, names=DESIGN_NAMES,
                      effort_reference="scheduled_common", theorem1_result=None, n_table=129,
                      gamma_grid=GAMMA_GRID, dob_bandwidth=DOB_BANDWIDTH,
                      coulomb_ff_level=COULOMB_FF_LEVEL):
    """Build the designs of :data:`DESIGN_NAMES` (module notes) on one box and weights (eqs. 29, 31).

    Parameters
    ----------
    params : CraneParameters
    box : UncertaintyBox
        The box (29); its ``l`` range must not be degenerate.
    Q_diag, R : weights of eq. (31).
    gamma_s, sigma : float
        The MRAC's rates of eq. (14) for ``theorem1_mrac_printed``.
    r, t_final : float
        Step reference [m] (non-zero) and horizon [s] of the runs that choose a design (the
        MRAC rate scan, the re-weighting search), on :func:`comparison_profile`.
    names : sequence of str
        Designs to build, in the order of the returned dict.
    effort_reference : str
        The design whose peak current ``theorem1_reweighted`` matches (one of ``names``).
    theorem1_result : RobustLQResult, optional
        Theorem 1 already solved on this box and these weights (else solved here).
    n_table : int
        Nodes of the ``K(l)`` tables given to the simulator.
    gamma_grid : array_like
        Rates of the MRAC scan (chapter 5's study).
    dob_bandwidth : float
        Bandwidth [rad/s] of ``theorem1_dob``'s momentum observer
        (:mod:`jibcrane_core.mathematics.disturbance_observer`).
    coulomb_ff_level : float
        The single Coulomb level [N] of ``theorem1_coulomb_ff`` (eq. (36) has three).

    Returns
    -------
    controllers : dict
        Name -> :class:`Controller`, for each built design. A design not built is in
        ``record.left_out`` with the reason: a scheduled design the solver did not solve,
        ``theorem1_mrac_best`` when no rate of the scan supports the claim (chapter 5's
        rule; ``record.mrac_scan["gamma_best"]`` then falls back to the best ``ok`` run, as
        chapter 5 and chapter 8 report it), ``theorem1_reweighted`` when its reference was
        not built or no weight matched within the solves.
    record : DesignRecord
    """
    names = _check_names(names, effort_reference)
    if not isinstance(params, CraneParameters):
        raise ValueError(f"params must be a CraneParameters, got {params!r}")
    if not isinstance(box, UncertaintyBox):
        raise ValueError(f"box must be an UncertaintyBox, got {box!r}")
    if not box.l_bounds[1] > box.l_bounds[0]:
        raise ValueError("box.l_bounds must span a range (a frozen l has nothing to schedule)")
    q, R = lq.validate_weights(Q_diag, R)
    gamma_s, sigma = check_positive("gamma_s", gamma_s), check_nonnegative("sigma", sigma)
    dob_bandwidth = dob.check_dob_bandwidth("dob_bandwidth", dob_bandwidth)
    coulomb_ff_level = dob.check_coulomb_ff_level("coulomb_ff_level", coulomb_ff_level)
    check_reference_step("r", r)
    t_final = check_positive("t_final", t_final)
    n_table = check_count("n_table", n_table, 2)
    gamma_grid = np.asarray(gamma_grid, dtype=float)
    if gamma_grid.ndim != 1 or gamma_grid.size == 0 or not np.all(gamma_grid > 0):
        raise ValueError("gamma_grid must be a non-empty list of rates > 0")
    if "theorem1_reweighted" in names and q[INTEGRAL_WEIGHT_INDEX] == 0:
        raise ValueError("Q_diag must weight the integral state z (entry "
                         f"{INTEGRAL_WEIGHT_INDEX}) for theorem1_reweighted, got 0")
    if theorem1_result is not None and not isinstance(theorem1_result, theorem1.RobustLQResult):
        raise ValueError("theorem1_result must be a RobustLQResult or None")
    profile = comparison_profile(box)

    times, built, left_out = {}, {}, {}
    t0 = time.perf_counter()
    th1 = (theorem1_result if theorem1_result is not None
           else theorem1.robust_lq_gain(params, box, q, R))
    times["theorem1"] = time.perf_counter() - t0
    built["theorem1"] = _constant("theorem1", th1.K, f"solved ({th1.info.status})")

    res = {}
    for d in (n[len("scheduled_"):] for n in names if n.startswith("scheduled_")):
        t0 = time.perf_counter()
        try:
            r_ = scheduled.scheduled_lq_gain(params, box, q, R, d, theorem1=th1)
        except LMICertificationError as exc:  # a row of the tables, never hidden
            res[d] = f"not solved ({exc.status}; not a proof of infeasibility)"
            left_out[f"scheduled_{d}"] = res[d]
        else:
            res[d] = r_
            how = ("Theorem 1's point, not improved" if r_.info.step == "theorem1 fallback"
                   else f"solved ({r_.info.status})")
            sched = sim.GainSchedule.from_function(r_.K, box.l_bounds, n_table)
            built[f"scheduled_{d}"] = Controller(f"scheduled_{d}", LABELS[f"scheduled_{d}"],
                                                 r_.K(box.l_bounds[0]), sched, None, True, how,
                                                 r_.K)
        times[f"scheduled_{d}"] = time.perf_counter() - t0

    frozen = None
    if "frozen_lqr" in names:
        t0 = time.perf_counter()
        l_fine = np.linspace(*box.l_bounds, N_FROZEN_LENGTHS)
        K_lqr, J_lqr = scheduled.frozen_lqr_schedule(params, l_fine, q, R)
        frozen = {"l": l_fine, "K": K_lqr, "J": J_lqr}

        def K_frozen(l):
            return np.array([np.interp(l, l_fine, c) for c in K_lqr.T])

        built["frozen_lqr"] = Controller(
            "frozen_lqr", LABELS["frozen_lqr"], K_frozen(box.l_bounds[0]),
            sim.GainSchedule.from_function(K_frozen, box.l_bounds, n_table), None, False,
            _RICCATI, K_frozen)
        times["frozen_lqr"] = time.perf_counter() - t0

    scan = None
    if "theorem1_mrac_printed" in names or "theorem1_mrac_best" in names:
        t0 = time.perf_counter()
        P = lyapunov.lyapunov_P(params, th1.K[:4], th1.K[4], l_bounds=box.l_bounds).P
        mrac = sim.mrac_setup(params, th1.K, P, gamma_s, sigma, error_model="paper")
        built["theorem1_mrac_printed"] = _constant(
            "theorem1_mrac_printed", th1.K, f"solved ({th1.info.status}); MRAC at "
            f"$\\gamma_s$ = {gamma_s:.3g}", mrac)
        if "theorem1_mrac_best" in names:
            scan = _mrac_scan(params, box, th1, mrac, sigma, r, t_final, profile, gamma_grid)
            if scan["any_supported"]:
                gb = scan["gamma_best"]
                built["theorem1_mrac_best"] = _constant(
                    "theorem1_mrac_best", th1.K, f"solved ({th1.info.status}); MRAC at the "
                    f"best supported $\\gamma_s$ = {gb:.3g}", mrac.with_rates(gb, sigma))
            else:
                left_out["theorem1_mrac_best"] = (
                    "no rate of the scan supports the claim (chapter 5's rule)")
        times["theorem1_mrac"] = time.perf_counter() - t0

    reweighting = None
    if "theorem1_reweighted" in names:
        t0 = time.perf_counter()
        if effort_reference not in built:
            left_out["theorem1_reweighted"] = (f"its effort reference {effort_reference} was "
                                               f"not built ({left_out[effort_reference]})")
        else:
            ref = _friction_runs(params, [built[effort_reference]], r, t_final, profile,
                                 box)[0]
            if ref["status"] != "ok":
                left_out["theorem1_reweighted"] = (f"the friction run of {effort_reference} "
                                                   f"is {ref['status']}")
            else:
                th_c, reweighting = reweighted_theorem1(params, box, q, R, ref["peak_current"],
                                                        r, t_final, profile,
                                                        theorem1_result=th1)
                reweighting = reweighting | {"effort_reference": effort_reference,
                                             "reference_iae": ref["iae"],
                                             "reference_rms_current": ref["rms_current"],
                                             "reference_peak_current": ref["peak_current"]}
                if th_c is None:
                    left_out["theorem1_reweighted"] = (
                        f"no integral weight within {100 * EFFORT_TOLERANCE:g} % of "
                        f"{effort_reference}'s peak current in {reweighting['n_solves']} "
                        "solves")
                else:
                    reweighting["result"] = th_c
                    built["theorem1_reweighted"] = _constant(
                        "theorem1_reweighted", th_c.K, f"solved ({th_c.info.status}); "
                        f"integral weight × {reweighting['c']:.3g}")
        times["theorem1_reweighted"] = time.perf_counter() - t0

    for name, how, opts in (  # Theorem 1's K unchanged; its certificate does not cover these
            ("theorem1_dob", f"momentum observer at {dob_bandwidth:.3g} rad/s; the observer's "
             "loop is not covered by Theorem 1's certificate", {"dob_bandwidth": dob_bandwidth}),
            ("theorem1_coulomb_ff", f"Coulomb feed-forward of one level, {coulomb_ff_level:.3g} "
             "N", {"coulomb_ff_level": coulomb_ff_level})):
        if name in names:
            built[name] = replace(_constant(name, th1.K, f"Theorem 1's K ({th1.info.status}) + "
                                            + how, certified=False), options=opts)

    controllers = {n: built[n] for n in names if n in built}
    record = DesignRecord(th1, res, frozen, scan, reweighting,
                          {n: v for n, v in left_out.items() if n in names}, times)
    return controllers, record


def reweighted_q(Q_diag, c):
    """``Q_diag`` of eq. (31) with the integral weight (entry :data:`INTEGRAL_WEIGHT_INDEX`) times ``c``."""
    q = np.array(Q_diag, dtype=float)
    q[INTEGRAL_WEIGHT_INDEX] *= check_positive("c", c)
    return q

