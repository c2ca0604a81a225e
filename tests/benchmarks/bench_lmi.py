"""Benchmark: Theorem 1 (robust LQ synthesis, eqs. 5-7) for the default problem.

Figures, each printed as a ratio against a baseline measured in this process:
1. median warm synthesis with Clarabel (both steps + numpy certification), target <= 0.3 s;
   baselines: (a) the same problem through the previous path (literal 15x15 LMI (5),
   Clarabel through cvxpy's ``Problem.solve``), (b) SCS (its status and certified margin
   are printed, or its certification failure), target Clarabel >= 20x faster at an equal
   or better margin.
2. re-solve with new Q/R through the cvxpy Parameters (no recompilation), target <= 0.05 s;
   baselines: the previous path on the same re-solve, and the cold first synthesis.

Current and previous path are interleaved run by run (the machine is shared, so load
drifts); wall-clock and process CPU medians are both printed, CPU being the steadier one.
Per-phase medians come from ``info.phase_times_s`` (conic-data refill, Clarabel setup,
Clarabel iterations, unpacking, numpy certification).
"""

import statistics
import time
import warnings

import cvxpy  # noqa: F401  (import cost not part of the measurement)

from jibcrane_core import lmi
from jibcrane_core.lmi import LMICertificationError, robust_lq_gain
from jibcrane_core.model import CraneParameters, UncertaintyBox

N_WARM = 11
Q_NEW, R_NEW = (1000.0, 800.0, 50.0, 100.0, 200.0, 0.0, 0.0), 2.0


def _timed(fn):
    t0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return time.perf_counter() - t0, time.process_time() - c0, out


class _Path:
    """Switch between the current and the previous solve path of ``jibcrane_core.lmi``."""

    def __init__(self, reduced_rows, direct_clarabel):
        self.flags = (reduced_rows, direct_clarabel)

    def __enter__(self):
        self.saved = (lmi._REDUCED_ROWS, lmi._DIRECT_CLARABEL)
        lmi._REDUCED_ROWS, lmi._DIRECT_CLARABEL = self.flags

    def __exit__(self, *exc):
        lmi._REDUCED_ROWS, lmi._DIRECT_CLARABEL = self.saved


PATHS = {"current": _Path(True, True), "previous": _Path(False, False)}


def _phases(results):
    """Median per phase over the runs, in ms, as text."""
    acc = {}
    for res in results:
        for step, t in res.info.phase_times_s.items():
            for name, val in (t.items() if isinstance(t, dict) else [("", t)]):
                acc.setdefault(f"{step}.{name}" if name else step, []).append(val)
    return ", ".join(f"{k} {1e3 * statistics.median(v):.1f}" for k, v in acc.items())


def _interleaved(jobs, n):
    """Run each job ``n`` times, interleaved; medians of wall and CPU time, last result."""
    runs = {key: [] for key in jobs}
    for _ in range(n):
        for key, (path, fn) in jobs.items():
            with PATHS[path]:
                runs[key].append(_timed(fn))
    return {key: (statistics.median(r[0] for r in v), statistics.median(r[1] for r in v),
                  [r[2] for r in v]) for key, v in runs.items()}


def main():
    warnings.simplefilter("ignore", UserWarning)  # cvxpy "may be inaccurate": status is printed
    params, box = CraneParameters(), UncertaintyBox()
    cold, _, res = _timed(lambda: robust_lq_gain(params, box))
    with PATHS["previous"]:
        prev = robust_lq_gain(params, box)  # compiles the previous path's program
        robust_lq_gain(params, box, Q_NEW, R_NEW)
    robust_lq_gain(params, box, Q_NEW, R_NEW)
    dK = abs(res.K - prev.K).max() / abs(prev.K).max()
    print(f"[bench_lmi] K = {res.K.round(5).tolist()}, lmi_margin {res.info.lmi_margin:.3e}; "
          f"max|K - K_previous|/max|K| = {dK:.1e} (rule <= 1e-3)")

    m = _interleaved({
        "synth": ("current", lambda: robust_lq_gain(params, box)),
        "synth_prev": ("previous", lambda: robust_lq_gain(params, box)),
        "resolve": ("current", lambda: robust_lq_gain(params, box, Q_NEW, R_NEW)),
        "resolve_prev": ("previous", lambda: robust_lq_gain(params, box, Q_NEW, R_NEW)),
        "resolve_1": ("current", lambda: robust_lq_gain(params, box, Q_NEW, R_NEW,
                                                        refine_rel=0.0)),
    }, N_WARM)

    t_clar, c_clar, runs = m["synth"]
    t_prev, c_prev, runs_prev = m["synth_prev"]
    print(f"[bench_lmi] Clarabel warm synthesis: median {t_clar:.3f} s wall, {c_clar:.3f} s "
          f"CPU over {N_WARM} runs (target <= 0.3 s); iterations {runs[-1].info.iterations}")
    print(f"[bench_lmi]   phases (ms): {_phases(runs)}")
    print(f"[bench_lmi]   previous path (15x15 LMI, cvxpy Problem.solve): {t_prev:.3f} s wall, "
          f"{c_prev:.3f} s CPU, iterations {runs_prev[-1].info.iterations}; ratio "
          f"previous/current = {t_prev / t_clar:.2f}x wall, {c_prev / c_clar:.2f}x CPU")
    print(f"[bench_lmi]   previous phases (ms): {_phases(runs_prev)}")

    # SCS, given a fair chance: the same scaled problem (the scaling is solver-independent),
    # its default accuracy request, then looser eps with a design margin the certification
    # can resolve (certify_tol = max(margin/10, 10 eps)); max_iters capped so the benchmark
    # stays well under a minute. Only a certified result counts.
    best_scs = None
    for label, opts in (("eps 1e-7", {"eps_abs": 1e-7, "eps_rel": 1e-7, "max_iters": 20_000}),
                        ("eps 1e-6, margin 1e-4", {"eps_abs": 1e-6, "eps_rel": 1e-6,
                                                   "max_iters": 20_000, "margin": 1e-4}),
                        ("eps 1e-5, margin 1e-3", {"eps_abs": 1e-5, "eps_rel": 1e-5,
                                                   "max_iters": 20_000, "margin": 1e-3})):
        t_scs, _, scs = _timed(lambda: _try(lambda: robust_lq_gain(params, box, solver="SCS",
                                                                   **opts)))
        if isinstance(scs, LMICertificationError):
            print(f"[bench_lmi] SCS ({label}): {t_scs:.3f} s, NOT certified: {str(scs)[:140]}")
        else:
            dK = abs(scs.K - res.K).max() / abs(res.K).max()
            print(f"[bench_lmi] SCS ({label}): {t_scs:.3f} s, status {scs.info.status}, "
                  f"lmi_margin {scs.info.lmi_margin:.3e} (Clarabel {res.info.lmi_margin:.3e}), "
                  f"bound/Clarabel - 1 = {scs.cost_bound / res.cost_bound - 1:.1e}, "
                  f"max|dK|/max|K| = {dK:.1e}")
            if best_scs is None:
                best_scs = (label, t_scs, scs)
    if best_scs is None:
        print(f"[bench_lmi] ratio SCS/Clarabel: no certified SCS result (last attempt "
              f"{t_scs:.1f} s = {t_scs / t_clar:.0f}x the Clarabel time); target >= 20x at "
              f"an equal or better margin")
    else:
        label, t_scs, scs = best_scs
        better = scs.info.lmi_margin >= res.info.lmi_margin
        print(f"[bench_lmi] ratio SCS ({label})/Clarabel = {t_scs / t_clar:.1f}x (target >= "
              f"20x); Clarabel margin {'better' if better else 'worse'} than SCS's")

    t_re, c_re, runs_re = m["resolve"]
    t_re_prev, c_re_prev, runs_re_prev = m["resolve_prev"]
    t_re1, c_re1, runs_re1 = m["resolve_1"]
    re, re_prev = runs_re[-1], runs_re_prev[-1]
    print(f"[bench_lmi] re-solve with new Q/R via Parameters: median {t_re:.3f} s wall, "
          f"{c_re:.3f} s CPU (target <= 0.05 s); status {re.info.status}, refined "
          f"{re.info.refined}, iterations {re.info.iterations}")
    print(f"[bench_lmi]   phases (ms): {_phases(runs_re)}")
    print(f"[bench_lmi]   previous path: {t_re_prev:.3f} s wall, {c_re_prev:.3f} s CPU, refined "
          f"{re_prev.info.refined}, iterations {re_prev.info.iterations}; ratio previous/"
          f"current = {t_re_prev / t_re:.2f}x wall, {c_re_prev / c_re:.2f}x CPU; cold first "
          f"synthesis {cold:.3f} s, ratio cold/re-solve = {cold / t_re:.1f}x")
    print(f"[bench_lmi]   one solve only (refine_rel=0, step-1 point, no tie-break): "
          f"{t_re1:.3f} s wall, {c_re1:.3f} s CPU, iterations "
          f"{runs_re1[-1].info.iterations} = {t_re1 / t_re:.2f}x the two-step re-solve")


def _try(fn):
    try:
        return fn()
    except LMICertificationError as exc:
        return exc


if __name__ == "__main__":
    main()
