"""The studies of chapter 6 as in-process loops over core calls, optionally on a Dask cluster.

Each function answers one question the book asks and returns a pandas DataFrame, one row per
point (or per scenario):

* :func:`qr_scaling` -- Theorem 1 (:func:`jibcrane_core.mathematics.theorem1.robust_lq_gain`) over weights
  ``Q_diag`` x ``R`` of eq. (31);
* :func:`closed_loop_performance` -- chapter 5's LQ and LQ + MRAC runs for a gain synthesised
  at each ``(Q_diag, R)``;
* :func:`mrac_gains` -- LQ + MRAC over ``gamma_s`` x ``sigma`` x error model of eq. (14);
* :func:`friction_level` -- LQ and LQ + MRAC with every coefficient of eq. (36) scaled;
* :func:`friction_monte_carlo` -- seeded draws of the friction, the rope profile, its
  direction and the simulated crane;
* :func:`design_comparison` -- chapter 9's designs x sensor/actuator conditions x noise
  seeds (its home is :mod:`jibcrane_core.book.comparison`, re-exported here with the other
  studies).

Summaries of the frames (:func:`claim_counts`, :func:`monte_carlo_breakdown`,
:func:`mrac_gains_summary`, ...) live in :mod:`jibcrane_core.book.study_summaries` and are
re-exported here with the studies.

The closed-loop studies take chapter 5's parameters by their book-wide names
(:data:`CHAPTER5_DEFAULTS`; a name a study varies is given as a list argument instead) and
build chapter 5's design once with :func:`chapter5_point`, i.e.
:func:`jibcrane_core.book.chapter5.design` for the chapter's gain: the gain (Theorem 1,
eq. (32) or given), ``P`` of eq. (15) per error model, the friction of eq. (36) and the rope
profile. Every run is :func:`jibcrane_core.mathematics.simulate.simulate_batch` with chapter
5's step and sampling; the comparison LQ + MRAC / LQ only is
:func:`jibcrane_core.book.chapter5.claim` (:func:`jibcrane_core.mathematics.simulate.claim_support`).

Execution: in-process by default (one ``simulate_batch`` per chunk: a lone chunk on all numba
threads, several at once on one thread each); on a ``dask.distributed`` ``Client`` the chunks
are Dask tasks (one numba thread each). Every random draw is made before any chunk runs, so a
study gives the same DataFrame in-process and on any cluster, and a worker lost during a study
costs only the chunks it held, which the scheduler runs again.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable

import numba
import numpy as np
import pandas as pd

from ..mathematics import simulate as sim, theorem1
from ..mathematics.certify import LMICertificationError
from . import chapter5
from .chapter import chapter_setup
from .chapter5 import CHAPTER5_DEFAULTS, DT_OUT, STEP, hoist_profile
from .chapter5 import merged as _merged
from .comparison import design_comparison
from .executor import progress_bar, run_tasks
from .study_summaries import (claim_counts, friction_curve, iae_change_percent, mismatch_bins,
                              monte_carlo_breakdown, monte_carlo_sentence, mrac_gains_sentence,
                              mrac_gains_summary, rate_list)
from ..mathematics.friction import FrictionParameters
from ..mathematics.model import CraneParameters
from ..mathematics.checks import (ERROR_MODEL_CHOICES, check_choice, check_count, check_flag,
                                  check_nonnegative, check_positive, check_vector,
                                  list_from_text)

__all__ = [
    "CHAPTER5_DEFAULTS",
    "PLANT_AND_BOX",
    "PAPER_Q_VARIANTS",
    "q_variants",
    "R_DECADES",
    "STEP",
    "DT_OUT",
    "chapter5_point",
    "hoist_profile",
    "qr_scaling",
    "closed_loop_performance",
    "mrac_gains",
    "friction_level",
    "friction_monte_carlo",
    "CRANE_DRAWN",
    "mismatch_bins",
    "monte_carlo_breakdown",
    "monte_carlo_sentence",
    "design_comparison",
    "iae_change_percent",
    "rate_list",
    "claim_counts",
    "mrac_gains_summary",
    "mrac_gains_sentence",
    "friction_curve",
]

PLANT_AND_BOX = ("m_j", "m_p", "k_t", "g", "l_bounds", "ld_bounds", "ldd_bounds")


def q_variants(Q_diag):
    """``Q_diag`` and six variants: its weight on xi, gamma or z multiplied by 0.1 or 10."""
    Q_diag = check_vector("Q_diag", Q_diag, 7, nonnegative=True)
    return tuple(tuple(float(q) * (f if i == j else 1.0) for i, q in enumerate(Q_diag))
                 for j, f in [(0, 1.0), (0, 0.1), (0, 10.0), (1, 0.1), (1, 10.0), (4, 0.1),
                              (4, 10.0)])


#: Eq. (31)'s Q and its six variants (:func:`q_variants`).
PAPER_Q_VARIANTS = q_variants(CHAPTER5_DEFAULTS["Q_diag"])
R_DECADES = (0.01, 0.1, 1.0, 10.0, 100.0)
METRICS = sim.METRIC_NAMES


def chapter5_point(**parameters):
    """Chapter 5's design for its gain (eqs. 15, 29, 32, 36): ``chapter5.design(all_gains=False)``.

    ``parameters``: any of :data:`CHAPTER5_DEFAULTS` (others keep their defaults). Raises
    ``ValueError`` naming the parameter at fault before any synthesis, or
    ``LMICertificationError`` when Theorem 1 or eq. (15) has no certified solution.
    """
    return chapter5.design(all_gains=False, **parameters)


# ------------------------------------------------------------------------------ execution

def _map(fn, chunks, *, client, progress, desc, sizes, threads=1):
    """``[fn(*chunk) for chunk in chunks]`` in order, here (``threads`` at once) or on Dask."""
    with progress_bar(sum(sizes), desc, progress) as bar:
        return run_tasks(fn, chunks, client=client, name=desc, threads=threads,
                         on_result=lambda i, _: bar.update(sizes[i]))


def _at_least_one(name, value):
    return check_count(name, value, minimum=1)


def _execution(client, chunk_size, progress=True):
    """Check a study's ``client`` (None, or a ``dask.distributed`` Client: it has ``submit``),
    ``chunk_size`` (an integer >= 1) and ``progress`` (a bool) before any work; return
    ``chunk_size``."""
    if client is not None and not callable(getattr(client, "submit", None)):
        raise ValueError(f"client must be None (run in this process) or a dask.distributed "
                         f"Client, got {client!r}")
    check_flag("progress", progress)
    return _at_least_one("chunk_size", chunk_size)


def _relative_half_width(name, value):
    """A relative half-width in [0, 1) (ValueError naming ``name``)."""
    value = check_nonnegative(name, value)
    if value >= 1:
        raise ValueError(f"{name} must be < 1 (a relative half-width), got {value!r}")
    return value


def _chunks(items, chunk_size):  # chunk_size checked by _execution, where it entered
    return [items[i:i + chunk_size] for i in range(0, len(items), chunk_size)]


def _frame(rows):
    return pd.DataFrame(rows)


# ------------------------------------------------------------------------------ Theorem 1

def _synthesise(plant, box, cases):
    rows = []
    for labels, Q_diag, R in cases:
        row = dict(labels, certified=False, cost_bound=np.nan, worst_margin=np.nan,
                   **{f"K_{j + 1}": np.nan for j in range(5)}, status="", error_name="",
                   error="", solve_time_s=np.nan)
        try:
            res = theorem1.robust_lq_gain(plant, box, Q_diag, R)
        except LMICertificationError as err:
            row.update(status=getattr(err, "status", ""), error_name=type(err).__name__,
                       error=str(err))
        else:
            row.update(certified=True, cost_bound=res.cost_bound, status=res.info.status,
                       worst_margin=res.info.worst_margin, solve_time_s=res.info.solve_time_s,
                       **{f"K_{j + 1}": float(k) for j, k in enumerate(res.K)})
        rows.append(row)
    return rows


def _weight_cases(Q_variants, R_values):
    Q_variants = list(PAPER_Q_VARIANTS) if Q_variants is None else _values(
        "Q_variants", Q_variants, lambda n, v: tuple(check_vector(n, v, 7)), of="7-vectors")
    # each R is checked (and named R) with its Q_diag below
    R_values = list(R_DECADES) if R_values is None else _values("R_values", R_values,
                                                                lambda n, v: v)
    checked = [chapter_setup(Q_diag=list(Q), R=R).params for Q, R in
               itertools.product(Q_variants, R_values)]
    return [({"Q_xi": c["Q_diag"][0], "Q_gamma": c["Q_diag"][1], "Q_z": c["Q_diag"][4],
              "Q_diag": " ".join(f"{q:g}" for q in c["Q_diag"]), "R": c["R"]},
             c["Q_diag"], c["R"]) for c in checked]


def qr_scaling(Q_variants=None, R_values=None, *, client=None, chunk_size=5, progress=True,
               **parameters):
    """Theorem 1 (eqs. 5-8) for every ``(Q_diag, R)``: gain, cost bound, certification.

    Parameters
    ----------
    Q_variants : sequence of 7-vectors, optional
        Diagonals of ``Q`` (default :data:`PAPER_Q_VARIANTS`).
    R_values : sequence of float, optional
        Default :data:`R_DECADES`.
    client : distributed.Client, optional
    chunk_size : int
        Syntheses per task.
    progress : bool
    **parameters
        Plant and box (``m_j``, ``m_p``, ``k_t``, ``g``, ``l_bounds``, ``ld_bounds``,
        ``ldd_bounds``); the others default to chapter 5's.

    Returns
    -------
    pandas.DataFrame
        One row per point: ``Q_xi``, ``Q_gamma``, ``Q_z``, ``Q_diag`` (text), ``R``,
        ``certified``, ``cost_bound``, ``worst_margin`` (positive = satisfied), ``K_1`` ... ``K_5`` (``u = -K x~``),
        ``status``, ``error_name``, ``error`` (a refused point keeps its reason).
    """
    extra = sorted(set(parameters) - set(PLANT_AND_BOX))
    if extra:
        raise ValueError(f"{extra[0]} is not a parameter of qr_scaling (plant and box only)")
    chunk_size = _execution(client, chunk_size, progress)
    _, plant, box = chapter_setup(**{n: v for n, v in _merged(parameters).items()
                                     if n in PLANT_AND_BOX})
    cases = _weight_cases(Q_variants, R_values)
    chunks = [(plant, box, c) for c in _chunks(cases, chunk_size)]
    parts = _map(_synthesise, chunks, client=client, progress=progress, desc="qr_scaling",
                 sizes=[len(c[2]) for c in chunks])
    return _frame([row for part in parts for row in part])


# ------------------------------------------------------------------------------ closed loop

def _simulate_per_crane(point, scenarios, cranes, n_threads, h, rtol, atol):
    """The step metrics, finish flags, statuses and box exits of ``scenarios``, each simulated
    on its crane (``None``: the design's), one ``simulate_batch`` per crane, in order.

    The controller and the MRAC of each scenario are whatever it was built with (the
    design's): only the simulated plant differs.
    """
    n = len(scenarios)
    met = {m: np.full(n, np.nan) for m in METRICS}
    ok, status = np.zeros(n, dtype=bool), [""] * n
    left, t_exit = np.zeros(n, dtype=bool), np.full(n, np.nan)
    p = point.parameters
    for crane in dict.fromkeys(cranes):
        idx = [i for i, c in enumerate(cranes) if c == crane]
        batch = sim.simulate_batch(point.plant if crane is None else crane,
                                   [scenarios[i] for i in idx], p["t_final"], h=h, rtol=rtol,
                                   atol=atol, dt_out=DT_OUT, box=point.box, n_threads=n_threads)
        bm = batch.metrics()
        ex = sim.region_exit(batch.t, batch.channel("xi"), batch.channel("xi_d"),
                             p["phi1_bounds"], p["phi3_bounds"])
        for j, i in enumerate(idx):
            for m in METRICS:
                met[m][i] = bm[m][j]
            ok[i], status[i] = bool(batch.ok[j]), batch.status_names[j]
            left[i], t_exit[i] = bool(ex["left"][j]), ex["t_exit"][j]
    return met, ok, status, {"left": left, "t_exit": t_exit}


def _pair_rows(point, groups, n_threads, h=STEP, rtol=None, atol=None):
    """Simulate every group (LQ only + its MRAC runs); one row per MRAC run.

    A group is ``(labels, scenario overrides, [(labels, MRACSetup), ...])``; the overrides
    may hold ``crane``, the :class:`~jibcrane_core.mathematics.model.CraneParameters`
    simulated in place of the design's (the gain and the MRAC stay the design's). Groups on
    the design's crane run in one batch.
    """
    scenarios, cranes, layout = [], [], []
    for labels, overrides, mracs in groups:
        overrides = dict(overrides)
        crane = overrides.pop("crane", None)
        scenarios.append(point.scenario(None, **overrides))
        cranes.append(crane)
        layout.append((labels, len(scenarios) - 1, []))
        for run_labels, setup in mracs:
            scenarios.append(point.scenario(setup, **overrides))
            cranes.append(crane)
            layout[-1][2].append((run_labels, len(scenarios) - 1))
    met, ok, status, all_exits = _simulate_per_crane(point, scenarios, cranes, n_threads, h,
                                                     rtol, atol)
    pairs = [(labels, run_labels, i_lq, i) for labels, i_lq, runs in layout
             for run_labels, i in runs]
    i_lq, i_mrac = (np.array([pair[k] for pair in pairs], dtype=int) for k in (2, 3))
    # the region exit of the MRAC runs, the claim of every pair at once (element-wise rules)
    exits = {k: v[i_mrac] for k, v in all_exits.items()}
    c = chapter5.claim({m: met[m][i_mrac] for m in METRICS}, {m: met[m][i_lq] for m in METRICS},
                       ok=ok[i_mrac] & ok[i_lq])
    inside = sim.supported_inside_box(c["supported"], exits["left"])
    values = {m: met[m].tolist() for m in METRICS}  # Python floats, as float() of each
    claims = {k: np.asarray(c[k]).tolist() for k in ("iae_ratio", "ess_ratio", "swing_ratio",
                                                     "supported", "inert")}
    left, t_exit, inside = exits["left"].tolist(), exits["t_exit"].tolist(), inside.tolist()
    rows = []
    for j, (labels, run_labels, a, b) in enumerate(pairs):
        row = {**labels, **run_labels, "lq_status": status[a], "mrac_status": status[b]}
        row.update({f"lq_{m}": values[m][a] for m in METRICS})
        row.update({f"mrac_{m}": values[m][b] for m in METRICS})
        row.update({k: v[j] for k, v in claims.items()})
        row.update(left_box=left[j], t_exit=t_exit[j], supported_inside_box=inside[j])
        rows.append(row)
    return rows


def _closed_loop(point, groups, *, client, chunk_size, progress, desc, h=STEP, rtol=None,
                 atol=None):
    chunks = _chunks(groups, chunk_size)
    # here: a lone chunk on every numba thread, else chunks at once on one thread each (the
    # driver releases the GIL: one chunk's Python overlaps another's integration)
    threads = numba.config.NUMBA_NUM_THREADS if client is None and len(chunks) > 1 else 1
    n_threads = None if client is None and threads == 1 else 1
    parts = _map(_pair_rows, [(point, c, n_threads, h, rtol, atol) for c in chunks],
                 client=client, progress=progress, desc=desc, sizes=[len(c) for c in chunks],
                 threads=threads)
    return _frame([row for part in parts for row in part])


def _values(name, values, rule, of="numbers"):
    """A study's list argument of ``of``, each value checked by ``rule`` (ValueError naming it).

    Text is parsed as a list of numbers or names (``of`` ``"numbers"`` or ``"names"``,
    :func:`~jibcrane_core.mathematics.checks.list_from_text`); a lone value or other text is
    refused, before any work.
    """
    if of in ("numbers", "names"):
        values = list_from_text(name, values, of=of)
    if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
        raise ValueError(f"{name} must be a non-empty list of {of}, got {values!r}")
    values = list(values)
    if not values:
        raise ValueError(f"{name} must not be empty: give a list of {of}")
    return [rule(f"{name}[{i}]", v) for i, v in enumerate(values)]


def mrac_gains(gamma_s_values, sigma_values, error_models=ERROR_MODEL_CHOICES, *,
               client=None, chunk_size=20, progress=True, **parameters):
    """LQ + MRAC (eq. 14) against LQ only over ``gamma_s`` x ``sigma`` x error model.

    One LQ-only run (chapter 5's design) and one LQ + MRAC run per point. Other parameters
    as chapter 5 (:data:`CHAPTER5_DEFAULTS`). An error model for which the gain has no
    certified ``P`` of eq. (15) is left out, with the reason in ``frame.attrs["refused"]``.

    Returns
    -------
    pandas.DataFrame
        Columns ``error_model``, ``gamma_s``, ``sigma``, ``lq_<metric>``, ``mrac_<metric>``
        (:data:`jibcrane_core.mathematics.simulate.METRIC_NAMES`), ``iae_ratio``, ``ess_ratio``,
        ``swing_ratio`` (MRAC / LQ, absolute values), ``supported``, ``inert``
        (:func:`~jibcrane_core.mathematics.simulate.claim_support`), ``left_box``, ``t_exit`` (the
        MRAC run left the box of eq. (34) where Theorem 2 holds), ``supported_inside_box``
        (:func:`~jibcrane_core.mathematics.simulate.supported_inside_box`: what the book counts
        as support), run statuses.
    """
    gammas = _values("gamma_s_values", gamma_s_values, check_positive)
    sigmas = _values("sigma_values", sigma_values, check_nonnegative)
    models = _values("error_models", error_models,
                     lambda n, v: check_choice(n, v, ERROR_MODEL_CHOICES), of="names")
    chunk_size = _execution(client, chunk_size, progress)
    point = chapter5_point(**_merged(parameters, ("gamma_s", "sigma", "error_model")))
    models = [em for em in models if em in point.mrac]  # the others: frame.attrs["refused"]
    mracs = [({"error_model": em, "gamma_s": gs, "sigma": s},
              point.mrac[em].with_rates(gs, s))
             for em, gs, s in itertools.product(models, gammas, sigmas)]
    groups = [({}, {}, mracs[i:i + chunk_size]) for i in range(0, len(mracs), chunk_size)]
    frame = _closed_loop(point, groups, client=client, chunk_size=1, progress=progress,
                         desc="mrac_gains")
    frame.attrs["refused"] = point.refused_models
    return frame


def friction_level(scales, plants=("nonlinear",), gamma_s_values=None, *, client=None,
                   chunk_size=4, progress=True, **parameters):
    """LQ and LQ + MRAC with every coefficient of eq. (36) multiplied by each of ``scales``.

    Parameters
    ----------
    scales : sequence of float >= 0
    plants : sequence of {"linear", "nonlinear"}
    gamma_s_values : sequence of float, optional
        Adaptation rates (default: chapter 5's ``gamma_s``).
    **parameters
        Chapter 5's others (``friction_scale`` is what this study varies).

    Returns
    -------
    pandas.DataFrame
        Columns ``friction_scale``, ``plant``, ``gamma_s`` and those of :func:`mrac_gains`.
    """
    scales = _values("scales", scales, check_nonnegative)
    plants = _values("plants", plants, lambda n, v: check_choice(n, v, sim.PLANTS), of="names")
    chunk_size = _execution(client, chunk_size, progress)
    if gamma_s_values is not None:
        gamma_s_values = _values("gamma_s_values", gamma_s_values, check_positive)
    point = chapter5_point(**_merged(parameters, ("friction_scale",)))
    gammas = gamma_s_values or [point.parameters["gamma_s"]]  # each checked where it entered
    setup = point.mrac[point.parameters["error_model"]]
    groups = [({"friction_scale": s, "plant": pl},
               {"friction_params": point.friction_params.scaled(s), "plant": pl},
               [({"gamma_s": gs}, setup.with_rates(gs)) for gs in gammas])
              for s, pl in itertools.product(scales, plants)]
    return _closed_loop(point, groups, client=client, chunk_size=chunk_size,
                        progress=progress, desc="friction_level")


#: The crane's parameters a Monte Carlo draws around the design's.
CRANE_DRAWN = ("m_j", "m_p", "k_t")
#: Attempts at redrawing a crane with ``m_j <= m_p`` before the study gives up.
MAX_CRANE_REDRAWS = 1000


def _draw_cranes(rng, nominal, n, plant_spread):
    """``(n, 3)`` draws of ``m_j, m_p, k_t`` uniform within ``+-plant_spread`` of ``nominal``,
    each crane with ``m_j <= m_p`` drawn again (in order, from the same generator)."""
    cranes = nominal * rng.uniform(1 - plant_spread, 1 + plant_spread, size=(n, 3))
    for _ in range(MAX_CRANE_REDRAWS):
        bad = cranes[:, 0] <= cranes[:, 1]
        if not bad.any():
            return cranes
        cranes[bad] = nominal * rng.uniform(1 - plant_spread, 1 + plant_spread,
                                            size=(int(bad.sum()), 3))
    raise ValueError(f"plant_spread={plant_spread!r}: no crane with m_j > m_p drawn in "
                     f"{MAX_CRANE_REDRAWS} attempts; give a smaller plant_spread")


def _draws(point, n, seed, spread, ranges, plant_spread=0.0):
    """The Monte Carlo scenarios: ``(labels, friction, profile or None, crane, error)`` per draw.

    Drawn in this order from one generator: the friction coefficients, the far rope length
    and the hoisting time (so that these do not depend on the draws after them), then the
    directions (exactly ``n // 2`` hauling up, shuffled) and the
    cranes (:func:`_draw_cranes`).
    """
    p, base = point.parameters, point.friction_params
    rng = np.random.default_rng(int(seed))
    nominal = np.array([base.f_v, base.f_s, *base.f_c_levels])
    coeffs = nominal * rng.uniform(1 - spread, 1 + spread, size=(n, 5))
    l_end = rng.uniform(*ranges["hoist_l_end_range"], size=n)
    duration = rng.uniform(*ranges["hoist_duration_range"], size=n)
    hauling = rng.permutation(n) < n // 2
    design_crane = np.array([getattr(point.plant, c) for c in CRANE_DRAWN])
    cranes = _draw_cranes(rng, design_crane, n, plant_spread)
    out = []
    for k in range(n):
        near, far = sorted((p["hoist_l_start"], float(l_end[k])))
        l_from, l_to = (far, near) if hauling[k] else (near, far)
        crane = CraneParameters(*cranes[k], point.plant.g)
        labels = {"scenario": k, "f_v": coeffs[k, 0], "f_s": coeffs[k, 1],
                  **{f"f_c_{j}": coeffs[k, 2 + j] for j in range(3)},
                  "hoist_l_end": l_end[k], "hoist_duration": duration[k],
                  "direction": "hauling_up" if hauling[k] else "lowering",
                  "l_start": l_from, "l_end": l_to,
                  **{c: float(cranes[k, j]) for j, c in enumerate(CRANE_DRAWN)},
                  "mismatch": float(np.max(np.abs(cranes[k] / design_crane - 1.0)))}
        friction = FrictionParameters(coeffs[k, 0], coeffs[k, 1], tuple(coeffs[k, 2:]),
                                      base.f_c_breaks)
        try:
            profile = hoist_profile(l_from, l_to, p["hoist_t_start"], duration[k], point.box)
        except ValueError as err:
            out.append((labels, friction, None, crane, str(err)))
        else:
            out.append((labels, friction, profile, crane, ""))
    return out


def friction_monte_carlo(n, seed, client=None, *, gamma_s_values=None, spread=0.3,
                         plant_spread=0.3, hoist_l_end_range=(0.3, 0.7),
                         hoist_duration_range=(4.5, 8.0),
                         chunk_size=50, progress=True, h=None, rtol=None, atol=None,
                         **parameters):
    """Monte Carlo over the friction of eq. (36), the rope profile, its direction and the crane:
    LQ vs LQ + MRAC per draw.

    Each scenario draws ``f_v``, ``f_s`` and each of the three Coulomb levels independently,
    uniform within ``+-spread`` (relative) of chapter 5's values, the far rope length
    uniform in ``hoist_l_end_range``, the hoisting time uniform in ``hoist_duration_range``
    (starting at ``hoist_t_start``), the direction (half the scenarios lower the load from
    the shorter of ``hoist_l_start`` and the far length to the longer, half haul it up the
    other way) and the simulated crane: ``m_j``, ``m_p``, ``k_t`` each uniform within
    ``+-plant_spread`` of the design's, ``m_j > m_p`` kept. The controller and the MRAC stay
    designed for the design's crane (the mismatch the adaptive layer is meant to absorb);
    a nominal gain that does not stabilise a drawn crane's frozen loop is flagged
    ``"unstable_gain"`` (a failed run). All draws come from
    ``numpy.random.default_rng(seed)`` before anything runs. A drawn profile outside the box of
    eq. (29) is reported (``status = "outside box"``) and not simulated.

    Parameters
    ----------
    n : int
        Number of scenarios.
    seed : int
    client : distributed.Client, optional
        Run the chunks as Dask tasks (identical DataFrame).
    gamma_s_values : sequence of float, optional
        Adaptation rates compared with LQ only in every scenario (default chapter 5's
        ``gamma_s``); one row per scenario and rate.
    spread, plant_spread : float in [0, 1)
        Relative half-widths of the friction and of the crane draws (0: the design's).
    chunk_size : int
        Scenarios per chunk (per Dask task).
    h, rtol, atol : float, optional
        Integration (:func:`jibcrane_core.mathematics.simulate.integration`): by default
        error-controlled at its default tolerances (the other studies of this module run
        chapter 5's fixed step :data:`STEP`, as chapter 5 does); ``h`` a fixed RK4 step that
        divides :data:`DT_OUT` and ``t_final`` (``h=STEP`` reproduces chapter 5's step).
    **parameters
        Chapter 5's parameters (:data:`CHAPTER5_DEFAULTS`).

    Returns
    -------
    pandas.DataFrame
        ``scenario``, the drawn ``f_v``, ``f_s``, ``f_c_0`` ... ``f_c_2``, ``hoist_l_end``,
        ``hoist_duration``, ``direction`` ("lowering" or "hauling_up"), ``l_start`` and
        ``l_end`` of the run's profile, the simulated crane's ``m_j``, ``m_p``, ``k_t`` and
        ``mismatch`` (its largest relative deviation from the design's), ``gamma_s``,
        ``status`` and the columns of :func:`mrac_gains`.
    """
    n = _at_least_one("n", n)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    chunk_size = _execution(client, chunk_size, progress)
    if gamma_s_values is not None:
        gamma_s_values = _values("gamma_s_values", gamma_s_values, check_positive)
    spread, plant_spread = (_relative_half_width(name, v) for name, v in
                            (("spread", spread), ("plant_spread", plant_spread)))
    ranges = {"hoist_l_end_range": _range("hoist_l_end_range", hoist_l_end_range),
              "hoist_duration_range": _range("hoist_duration_range", hoist_duration_range)}
    point = chapter5_point(**_merged(parameters))
    sim.integration(point.parameters["t_final"], DT_OUT, h, rtol, atol)
    gammas = gamma_s_values or [point.parameters["gamma_s"]]  # each checked where it entered
    draws = list(_draws(point, n, seed, spread, ranges, plant_spread))
    groups, outside = _monte_carlo_groups(point, gammas, draws)
    frame = _closed_loop(point, groups, client=client, chunk_size=chunk_size,
                         progress=progress, desc="friction_monte_carlo", h=h, rtol=rtol,
                         atol=atol) if groups else None
    if outside:
        frame = pd.concat([f for f in (frame, _frame(outside)) if f is not None])
    return frame.sort_values(["scenario", "gamma_s"], kind="stable").reset_index(drop=True)


def _range(name, pair):
    """A Monte Carlo range ``[low, high]`` of positive numbers, ``low <= high``, as a tuple."""
    pair = _values(name, pair, check_positive)
    if len(pair) != 2 or pair[0] > pair[1]:
        order = "" if len(pair) != 2 else " with low <= high"
        raise ValueError(f"{name} must be [low, high]{order}, got {pair}")
    return tuple(pair)


def _monte_carlo_groups(point, gammas, draws):
    """The simulated groups of :func:`friction_monte_carlo` (one per draw inside the box, with
    every rate's MRAC) and the rows of the draws outside it (not simulated)."""
    setup = point.mrac[point.parameters["error_model"]]
    mracs = [({"gamma_s": gs}, setup.with_rates(gs)) for gs in gammas]  # shared by every draw
    groups = [(dict(labels, status="simulated"),
               {"friction_params": friction, "profile": profile, "crane": crane}, mracs)
              for labels, friction, profile, crane, _ in draws if profile is not None]
    outside = [dict(labels, gamma_s=gs, status="outside box", error=error)
               for labels, _, profile, _, error in draws if profile is None for gs in gammas]
    return groups, outside


def closed_loop_performance(Q_variants=None, R_values=None, gamma_s_values=None, *,
                            client=None, chunk_size=1, progress=True, **parameters):
    """Chapter 5's LQ and LQ + MRAC runs for a gain synthesised (Theorem 1) at each ``(Q, R)``.

    A point whose Theorem 1 or eq. (15) has no certified solution is a row with its error.

    Returns
    -------
    pandas.DataFrame
        ``Q_xi``, ``Q_gamma``, ``Q_z``, ``Q_diag``, ``R``, ``gamma_s``, ``status``,
        ``error_name``, ``error`` and the columns of :func:`mrac_gains`.
    """
    chunk_size = _execution(client, chunk_size, progress)
    checked = chapter5.validate(parameters, ("Q_diag", "R", "gain")).parameters
    cases = _weight_cases(Q_variants, R_values)
    gammas = _values("gamma_s_values", [checked["gamma_s"]] if gamma_s_values is None
                     else gamma_s_values, check_positive)
    chunks = _chunks(cases, chunk_size)
    n_threads = None if client is None else 1
    parts = _map(_performance, [(dict(parameters), c, gammas, n_threads) for c in chunks],
                 client=client, progress=progress, desc="closed_loop_performance",
                 sizes=[len(c) for c in chunks])
    return _frame([row for part in parts for row in part])


def _performance(parameters, cases, gammas, n_threads):
    rows = []
    for labels, Q_diag, R in cases:
        try:
            point = chapter5_point(**parameters, Q_diag=list(Q_diag), R=R)
        except (LMICertificationError, ValueError) as err:
            rows += [dict(labels, gamma_s=gs, status="no design", error_name=type(err).__name__,
                          error=str(err)) for gs in gammas]
            continue
        setup = point.mrac[point.parameters["error_model"]]
        group = (dict(labels, status="simulated", error_name="", error=""), {},
                 [({"gamma_s": gs}, setup.with_rates(gs)) for gs in gammas])
        rows += _pair_rows(point, [group], n_threads)
    return rows
