"""Running the closed loop: :func:`simulate` (one run, errors raised) and
:func:`simulate_batch` (many runs on numba threads, failures flagged), their results, and
two introspection routines that evaluate the compiled right-hand side at one point.

Integration: error-controlled by default (:mod:`.adaptive`, the Dormand–Prince 5(4) pair,
``rtol``/``atol``, defaults
:data:`DEFAULT_RTOL`, :data:`DEFAULT_ATOL`); given ``h``, fixed-step RK4 (:mod:`.kernel`).
:func:`integration` checks and describes the choice (:class:`Integration`).

Before integrating, each gain is checked on the frozen closed loop at 7 rope lengths of its
profile (:func:`jibcrane_core.mathematics.closed_loop.frozen_loop_is_hurwitz`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numba
import numpy as np

from .. import friction as fr
from ..checks import check_positive
from ..closed_loop import frozen_loop_is_hurwitz, frozen_loops_are_hurwitz
from ..model import CraneParameters, UncertaintyBox, load_position
from ..printed import PAPER_K
from . import adaptive, kernel, rhs
from .layout import CHANNEL_INDEX, CHANNELS, DIAG_FIELDS, N_STATE
from .metrics import step_metrics
from .scenario import HoistProfile, Scenario

__all__ = [
    "DEFAULT_RTOL", "DEFAULT_ATOL", "Integration", "integration", "STATUS_NAMES",
    "SimulationDivergedError", "UnstableGainError", "SimulationResult", "BatchResult",
    "simulate", "simulate_batch", "compile_kernels",
]

STATUS_NAMES = ("ok", "diverged", "non_finite", "unstable_gain", "step_limit")
if STATUS_NAMES[adaptive.STATUS_STEP_LIMIT] != "step_limit":
    raise RuntimeError("adaptive.STATUS_STEP_LIMIT must index 'step_limit'")

#: Default relative and absolute tolerances of the error-controlled integration, chosen by
#: measurement (``tests/benchmarks/bench_tolerances.py``: every step metric within 1e-4
#: relative of fixed-step RK4 at h = 0.1 ms, every claim verdict unchanged; the loosest
#: decade that does so with the Dormand–Prince 5(4) pair).
DEFAULT_RTOL = 1e-6
DEFAULT_ATOL = 1e-8


class SimulationDivergedError(RuntimeError):
    """A single run left the admissible region (or produced non-finite numbers).

    Attributes
    ----------
    status : str
        ``"diverged"`` or ``"non_finite"``.
    t_fail : float
        Time of the first offending step [s].
    """

    def __init__(self, status, t_fail, message):
        super().__init__(message)
        self.status = status
        self.t_fail = t_fail


class UnstableGainError(ValueError):
    """The gain does not stabilise the frozen linear closed loop at some rope length."""


def _tolerance(name, value):
    value = check_positive(name, value)
    if value >= 1.0:
        raise ValueError(f"{name} must be < 1, got {value!r}")
    return value


@dataclass(frozen=True)
class Integration:
    """How a run is integrated and sampled (made by :func:`integration`).

    ``method`` is ``"dp54"`` (error-controlled, ``rtol``/``atol``) or ``"rk4"`` (fixed
    step ``h``, ``n_steps`` steps, a sample every ``rec_every`` steps); ``t`` the sampling
    grid (``n_rec`` samples every ``dt_out`` from 0).
    """

    method: str
    t_final: float
    dt_out: float
    h: float | None
    rtol: float | None
    atol: float | None
    n_steps: int | None
    rec_every: int | None
    n_rec: int

    @property
    def t(self):
        return np.round(np.arange(self.n_rec) * (self.dt_out if self.rec_every is None
                                                 else self.rec_every * self.h), 12)

    @property
    def label(self):
        if self.method == "rk4":
            return "RK4 fixed step + stick-slip and Coulomb-break event location"
        return ("Dormand-Prince 5(4) error-controlled + stick-slip, Coulomb-break and "
                "hoist-corner events, 4th-order dense output")

    def run(self, sp, x0, rec, diag, mask, parallel):
        """Call the compiled driver on packed scenarios (see :func:`simulate_batch`)."""
        if self.method == "rk4":
            fn = kernel.run_batch if parallel else kernel.run_serial
            fn(sp, x0, self.h, self.n_steps, self.rec_every, rec, diag, mask)
        else:
            fn = adaptive.run_batch if parallel else adaptive.run_serial
            fn(sp, x0, self.t_final, self.dt_out, self.rtol, self.atol, rec, diag, mask)


def integration(t_final, dt_out, h=None, rtol=None, atol=None):
    """Check the integration arguments (each refused by name) and return an :class:`Integration`.

    ``h`` given: fixed-step RK4, ``t_final`` and ``dt_out`` multiples of ``h``; otherwise
    error-controlled with ``rtol``, ``atol`` in (0, 1) (defaults :data:`DEFAULT_RTOL`,
    :data:`DEFAULT_ATOL`). Giving ``h`` with ``rtol`` or ``atol`` is refused.
    """
    t_final = check_positive("t_final", t_final)
    dt_out = check_positive("dt_out", dt_out)
    if h is not None:
        h = check_positive("h", h)
        if rtol is not None or atol is not None:
            raise ValueError("give either h (fixed-step RK4) or rtol/atol (error-controlled), "
                             f"not both: h={h!r}, rtol={rtol!r}, atol={atol!r}")
        n_steps = int(round(t_final / h))
        if abs(n_steps * h - t_final) > 1e-9 * t_final:
            raise ValueError(f"t_final={t_final} must be a multiple of the step h={h}")
        rec_every = int(round(dt_out / h))
        if rec_every < 1 or abs(rec_every * h - dt_out) > 1e-9 * dt_out:
            raise ValueError(f"dt_out={dt_out} must be a positive multiple of the step h={h}")
        return Integration("rk4", t_final, dt_out, h, None, None, n_steps, rec_every,
                           n_steps // rec_every + 1)
    rtol = _tolerance("rtol", DEFAULT_RTOL if rtol is None else rtol)
    atol = _tolerance("atol", DEFAULT_ATOL if atol is None else atol)
    n_rec = int(math.floor(t_final / dt_out + 1e-9)) + 1
    return Integration("dp54", t_final, dt_out, None, rtol, atol, None, None, n_rec)


def _info(how, diag, elapsed, single):
    """The run's ``info``: the integration, counters of :data:`DIAG_FIELDS`, wall time."""
    col = {name: diag[:, i] for i, name in enumerate(DIAG_FIELDS)}
    info = {"integrator": how.label, "method": how.method, "h": how.h, "rtol": how.rtol,
            "atol": how.atol, "dt_out": how.dt_out}
    for name in ("n_steps", "n_rejected", "n_rhs", "n_events"):
        v = col[name].astype(int)
        info[name] = int(v[0]) if single else v
    info["event_cap_hits"] = int(col["event_cap_hits"].sum())
    info["elapsed_s"] = elapsed
    return info


@dataclass
class SimulationResult:
    """Trajectory of one run, recorded every ``dt_out``.

    ``data`` has one row per name in :data:`CHANNELS`; :meth:`__getitem__` picks a channel
    (``res["gamma"]``), ``res.x_p`` is the load position ``xi - l sin(gamma)`` of Fig. 3.
    """

    t: np.ndarray
    data: np.ndarray
    scenario: Scenario
    info: dict

    def __getitem__(self, name):
        return self.data[CHANNEL_INDEX[name]]

    @property
    def x_p(self):
        return load_position(self["xi"], self["gamma"], self["l"])

    def metrics(self, **kw):
        """:func:`step_metrics` of this run."""
        return step_metrics(self.t, self.x_p, self["gamma"], self["u"], self.scenario.r, **kw)


@dataclass
class BatchResult:
    """Trajectories of many runs: ``data`` is ``(n_scenarios, n_channels, n_samples)``.

    ``status[b]`` indexes :data:`STATUS_NAMES`; a flagged run's samples after ``t_fail`` hold
    its last valid sample and its metrics are NaN.
    """

    t: np.ndarray
    data: np.ndarray
    status: np.ndarray
    t_fail: np.ndarray
    scenarios: list
    info: dict

    def channel(self, name):
        return self.data[:, CHANNEL_INDEX[name], :]

    @property
    def ok(self):
        return self.status == 0

    @property
    def status_names(self):
        return [STATUS_NAMES[s] for s in self.status]

    @property
    def x_p(self):
        return load_position(self.channel("xi"), self.channel("gamma"), self.channel("l"))

    #: Runs whose metrics are computed together (their arrays stay in the cache).
    METRIC_ROWS = 32

    def metrics(self, **kw):
        """:func:`step_metrics` per scenario (dict of arrays); NaN for flagged runs.

        Computed on :attr:`METRIC_ROWS` runs at a time (the metrics of a run depend on its
        samples only).
        """
        r = np.array([sc.r for sc in self.scenarios])
        xi, gamma, l, u = (self.channel(c) for c in ("xi", "gamma", "l", "u"))
        parts = [step_metrics(self.t, load_position(xi[b], gamma[b], l[b]), gamma[b], u[b],
                              r[b], **kw)
                 for b in (slice(a, a + self.METRIC_ROWS)
                           for a in range(0, len(r), self.METRIC_ROWS))]
        return {k: np.where(self.ok, np.concatenate([p[k] for p in parts]), np.nan)
                for k in parts[0]}


#: Frozen checks of constant gains already made: ``(params, K, lengths) -> result``.
_FROZEN_CHECKS = {}
_FROZEN_CHECKS_MAX = 4096


def _frozen_checks(params, scenarios):
    """:func:`~jibcrane_core.mathematics.closed_loop.frozen_loop_is_hurwitz` of each scenario's
    gain (or schedule) on 7 lengths spanning its rope profile, as ``(stable, worst real part,
    l_worst)`` per scenario.

    Scenarios sharing gain and rope range are checked once; the constant gains not yet
    checked (for the same plant, gain and lengths: remembered) in one stacked call
    (:func:`~jibcrane_core.mathematics.closed_loop.frozen_loops_are_hurwitz`).
    """
    found, pending, keys = {}, {}, []
    for sc in scenarios:
        key = (np.asarray(sc.K, dtype=float).tobytes(), id(sc.schedule), sc.profile.l_start,
               sc.profile.l_end)
        keys.append(key)
        if key in found or key in pending:
            continue
        lengths = sc.profile.frozen_lengths(7)
        if sc.schedule is not None:
            found[key] = frozen_loop_is_hurwitz(params, sc.schedule, lengths)
            continue
        known = _FROZEN_CHECKS.get((params, key[0], lengths.tobytes()))
        if known is None:
            pending[key] = (sc.K, lengths)
        else:
            found[key] = known
    if pending:
        gains, lengths = (np.stack(v) for v in zip(*pending.values()))
        stable, worst, l_worst = frozen_loops_are_hurwitz(params, gains, lengths)
        if len(_FROZEN_CHECKS) + len(pending) > _FROZEN_CHECKS_MAX:
            _FROZEN_CHECKS.clear()
        for j, key in enumerate(pending):
            found[key] = (bool(stable[j]), float(worst[j]), float(l_worst[j]))
            _FROZEN_CHECKS[(params, key[0], lengths[j].tobytes())] = found[key]
    return [found[key] for key in keys]


def _prepare(params, scenarios, box, how, x_limit, gamma_limit):
    for i, sc in enumerate(scenarios):
        if not isinstance(sc, Scenario):
            raise ValueError(f"scenarios[{i}] must be a Scenario, got {type(sc).__name__}")
        sc.profile.check_in_box(box)
        if how.h is not None and sc.sample_time is not None:
            every = round(sc.sample_time / how.h)
            if every < 1 or abs(every * how.h - sc.sample_time) > 1e-9 * sc.sample_time:
                raise ValueError(f"sample_time={sc.sample_time} must be a positive multiple of "
                                 f"the integration step h={how.h}")
    packed = [sc.pack(params, x_limit, gamma_limit) for sc in scenarios]
    sp = np.zeros((len(packed), max(p.size for p in packed)))  # zero-padded to the longest
    for i, p in enumerate(packed):
        sp[i, :p.size] = p
    x0 = np.stack([sc.initial_state(params) for sc in scenarios])
    return sp, x0


def simulate(params, scenario, t_final=30.0, *, h=None, rtol=None, atol=None, dt_out=0.01,
             box=None, check_gain=True, x_limit=100.0, gamma_limit=0.5 * math.pi):
    """Simulate one closed-loop run (see the module docstring for what is integrated).

    Parameters
    ----------
    params : CraneParameters
    scenario : Scenario
    t_final : float
        Horizon [s] (a multiple of ``h`` if given).
    h : float, optional
        Fixed RK4 step [s]; default: error-controlled integration (:mod:`.adaptive`).
    rtol, atol : float, optional
        Tolerances of the error-controlled integration, in (0, 1) (default
        :data:`DEFAULT_RTOL`, :data:`DEFAULT_ATOL`); not with ``h``.
    dt_out : float
        Recording interval [s] (a multiple of ``h`` if given).
    box : UncertaintyBox, optional
        The rope profile must stay inside it (default: eq. (29)).
    check_gain : bool
        Refuse, before integrating, a gain that is not stabilising at some frozen rope
        length of the profile (:class:`UnstableGainError`).
    x_limit, gamma_limit : float
        The run is declared diverged when ``|xi| > x_limit`` [m] or ``|gamma| > gamma_limit``.

    Returns
    -------
    SimulationResult

    Raises
    ------
    ValueError
        Bad input, a profile outside ``box`` (message names the bound).
    UnstableGainError
        ``check_gain`` and the frozen closed loop is unstable.
    SimulationDivergedError
        The run diverged or produced non-finite numbers.
    """
    box = UncertaintyBox() if box is None else box
    if not isinstance(params, CraneParameters):
        raise ValueError("params must be a CraneParameters")
    how = integration(t_final, dt_out, h, rtol, atol)
    sp, x0 = _prepare(params, [scenario], box, how, x_limit, gamma_limit)
    if check_gain:
        stable, worst, l_worst = _frozen_checks(params, [scenario])[0]
        if not stable:
            raise UnstableGainError(
                f"K={np.round(scenario.K, 6).tolist() if scenario.schedule is None else 'K(l)'}"
                f" does not stabilise the linear closed "
                f"loop at l={l_worst:.3g} (max real part {worst:.4g})")
    rec = np.zeros((1, len(CHANNELS), how.n_rec))
    diag = np.zeros((1, len(DIAG_FIELDS)))
    t0 = time.perf_counter()
    how.run(sp, x0, rec, diag, np.ones(1, dtype=np.bool_), parallel=False)
    elapsed = time.perf_counter() - t0
    status = int(diag[0, 0])
    if status != 0:
        raise SimulationDivergedError(
            STATUS_NAMES[status], float(diag[0, 1]),
            f"simulation {STATUS_NAMES[status]} at t={diag[0, 1]:.4g} s "
            f"(|xi| > {x_limit} m or |gamma| > {gamma_limit:.3g} rad, non-finite state or "
            f"more than {adaptive.MAX_STEPS} steps); scenario {scenario.describe()}")
    return SimulationResult(how.t, rec[0], scenario, _info(how, diag, elapsed, True))


def simulate_batch(params, scenarios, t_final=30.0, *, h=None, rtol=None, atol=None,
                   dt_out=0.01, box=None, n_threads=None, check_gain=True, x_limit=100.0,
                   gamma_limit=0.5 * math.pi):
    """Simulate many scenarios, one per thread (numba ``prange``); flags instead of errors.

    Parameters as :func:`simulate`; ``scenarios`` is a sequence of :class:`Scenario` (any mix
    of gains, references, friction, plants, rope profiles, MRAC settings). ``n_threads``
    defaults to all numba threads. A scenario whose gain fails the frozen stability check
    is not integrated and is flagged ``"unstable_gain"``; one that diverges during the run is
    flagged ``"diverged"``/``"non_finite"``/``"step_limit"`` with its ``t_fail``.
    ``info`` holds per-run arrays ``n_steps``, ``n_rejected``, ``n_rhs`` and ``n_events``.

    Returns
    -------
    BatchResult

    Examples
    --------
    The printed gain of eq. (32) without and with the stick-slip friction of eq. (36):

    >>> from jibcrane_core.mathematics.model import CraneParameters
    >>> from jibcrane_core.mathematics.printed import PAPER_K
    >>> from jibcrane_core.mathematics.simulate import Scenario, simulate_batch
    >>> runs = simulate_batch(CraneParameters(), [Scenario(PAPER_K, r=0.5),
    ...                       Scenario(PAPER_K, r=0.5, friction="stick-slip")], t_final=5.0)
    >>> runs.status_names, float(runs.t[-1]), runs.channel("xi").shape
    (['ok', 'ok'], 5.0, (2, 501))
    """
    box = UncertaintyBox() if box is None else box
    scenarios = list(scenarios)
    if not scenarios:
        raise ValueError("scenarios must not be empty")
    how = integration(t_final, dt_out, h, rtol, atol)
    sp, x0 = _prepare(params, scenarios, box, how, x_limit, gamma_limit)
    B = len(scenarios)
    run = np.ones(B, dtype=np.bool_)
    diag = np.zeros((B, len(DIAG_FIELDS)))
    if check_gain:
        for b, (stable, _, _) in enumerate(_frozen_checks(params, scenarios)):
            if not stable:
                run[b] = False
                diag[b, 0] = 3
    rec = np.zeros((B, len(CHANNELS), how.n_rec))
    old = numba.get_num_threads()
    if n_threads is not None:
        numba.set_num_threads(int(min(max(1, n_threads), numba.config.NUMBA_NUM_THREADS)))
    t0 = time.perf_counter()
    try:
        # one thread: the serial driver (it releases the GIL, so study chunks can overlap)
        how.run(sp, x0, rec, diag, run, parallel=numba.get_num_threads() > 1)
    finally:
        used = numba.get_num_threads()
        numba.set_num_threads(old)
    elapsed = time.perf_counter() - t0
    info = _info(how, diag, elapsed, False) | {"threads": used}
    return BatchResult(how.t, rec, diag[:, 0].astype(int), diag[:, 1], scenarios, info)


def compile_kernels():
    """Compile every numba kernel of the simulator and the friction laws, or load it from cache.

    numba compiles a kernel at its first call and stores it (``cache=True``) beside the
    package's sources, so only the first process pays: about a minute of CPU on two cores.
    ``make venv`` calls this once, so no chapter, test or sweep pays it. A short run of each
    driver (error-controlled and fixed-step RK4, serial and batch) and a call of each
    evaluator that Python calls (the friction laws' numpy faces and scalars, the rope profile,
    the sensor model, the kernel's right-hand side and plant) reach every kernel; what a run
    does (law, plant, MRAC, sampling) is data of the compiled code, not another compilation.

    Returns
    -------
    list of str
        ``module.function`` of each kernel the calls reached from Python (the kernels they
        call are compiled into them).
    """
    params = CraneParameters()
    profile = HoistProfile(0.1, 0.6, 0.0, 4.0)
    scenario = Scenario(PAPER_K, r=0.5, friction="stick-slip", profile=profile)
    for h in (None, 1e-3):
        simulate(params, scenario, 0.02, h=h, check_gain=False)
        simulate_batch(params, [scenario, scenario], 0.02, h=h, n_threads=2, check_gain=False)
    law, x = fr.FrictionParameters(), np.array([0.1, 0.4])
    fr.coulomb_coefficient(law, x), fr.kinetic_friction(law, x, x)
    fr.paper_friction(law, x, x, x), fr.breakaway_threshold(law, x)
    fr.tanh_scalar(law.as_array(), fr.coulomb_scalar(law.as_array(), 0.1), 0.1, 1e-3)
    profile.evaluate(x)
    out = np.zeros(2)
    rhs.eval_measure(x, 0.0, 0.0, 0, 0, out)
    rhs.eval_normal(0, np.arange(2), 0, out)
    rhs.eval_rhs(0.0, np.zeros(N_STATE), scenario.pack(params), 1, np.zeros(N_STATE))
    rhs.eval_acc(True, params.m_j, params.m_p, params.g, x, x, x, x, x, x, np.zeros((2, 2)))
    return sorted(f"{obj.py_func.__module__.rsplit('.', 1)[-1]}.{name}"
                  for m in (adaptive, kernel, rhs, fr) for name, obj in vars(m).items()
                  if getattr(obj, "signatures", None) and obj.py_func.__module__ == m.__name__)
