"""Benchmark: Theorem 1 (robust LQ synthesis, eqs. 5-7) for the default problem.

Figures, each printed as a ratio against a baseline measured in this process:
1. median warm synthesis with Clarabel (solve + numpy certification), target <= 0.3 s;
   baselines: (a) the earlier paths: session 1's (13x13 per-vertex LMI (5), direct
   Clarabel call, tolerances 1e-9, Clarabel's default faer solver, bound + tie-break step
   with refine_rel = 1e-4) and the literal 15x15 LMI (5) through cvxpy's ``Problem.solve``
   with the same settings and steps; (b) SCS (status and certified margin printed, or its
   certification failure), target Clarabel >= 20x faster at an equal or better margin.
2. re-solve with new Q/R through the cvxpy Parameters (no recompilation), target <= 0.05 s;
   baselines: the earlier paths on the same re-solve, and the cold first synthesis; also
   the current path with the optional tie-break step (refine_rel = 1e-4).

Paths are interleaved run by run (the machine is shared, so load drifts); wall-clock and
process CPU medians are both printed, CPU being the steadier one. Per-phase medians come
from ``info.phase_times_s`` (conic-data refill, Clarabel setup, Clarabel iterations,
unpacking, numpy certification).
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
#: Session 1's Clarabel settings (the defaults then), for the earlier paths.
SESSION1_SETTINGS = {"tol_gap_abs": 1e-9, "tol_gap_rel": 1e-9, "tol_feas": 1e-9,
                     "direct_solve_method": "auto", "refine_rel": 1e-4}


def _timed(fn):
    t0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return time.perf_counter() - t0, time.process_time() - c0, out


class _Path:
    """Switch between solve paths of ``jibcrane_core.lmi`` (formulation flags + settings)."""

    def __init__(self, lifted, reduced_rows, direct_clarabel, settings):
        self.flags = (lifted, reduced_rows, direct_clarabel)
        self.settings = settings

    def __enter__(self):
        self.saved = (lmi._LIFTED, lmi._REDUCED_ROWS, lmi._DIRECT_CLARABEL)
        lmi._LIFTED, lmi._REDUCED_ROWS, lmi._DIRECT_CLARABEL = self.flags
        return self.settings

    def __exit__(self, *exc):
        lmi._LIFTED, lmi._REDUCED_ROWS, lmi._DIRECT_CLARABEL = self.saved


PATHS = {
    "current": _Path(True, True, True, {}),  # lifted LMI (5), package settings
    "session1": _Path(False, True, True, SESSION1_SETTINGS),  # 13x13 per vertex
    "literal": _Path(False, False, False, SESSION1_SETTINGS),  # 15x15, Problem.solve
}


def _phases(results):
    """Median per phase over the runs, in ms, as text."""
    acc = {}
    for res in results:
        for step, t in res.info.phase_times_s.items():
            for name, val in (t.items() if isinstance(t, dict) else [("", t)]):
                acc.setdefault(f"{step}.{name}" if name else step, []).append(val)
    return ", ".join(f"{k} {1e3 * statistics.median(v):.1f}" for k, v in acc.items())


def _interleaved(jobs, n):
    """Run each job ``n`` times, interleaved; medians of wall and CPU time, all results."""
    runs = {key: [] for key in jobs}
    for _ in range(n):
        for key, (path, fn) in jobs.items():
            with PATHS[path] as settings:
                runs[key].append(_timed(lambda: fn(settings)))
    return {key: (statistics.median(r[0] for r in v), statistics.median(r[1] for r in v),
                  [r[2] for r in v]) for key, v in runs.items()}


def _compare(m, key, base_keys):
    t, c, runs = m[key]
    for b in base_keys:
        tb, cb, rb = m[b]
        print(f"[bench_lmi]   {b} path: {tb:.3f} s wall, {cb:.3f} s CPU, iterations "
              f"{rb[-1].info.iterations}, refined {rb[-1].info.refined}; ratio {b}/current = "
              f"{tb / t:.2f}x wall, {cb / c:.2f}x CPU")
        print(f"[bench_lmi]     {b} phases (ms): {_phases(rb)}")


def main():
    warnings.simplefilter("ignore", UserWarning)  # cvxpy "may be inaccurate": status is printed
    params, box = CraneParameters(), UncertaintyBox()
    cold, _, res = _timed(lambda: robust_lq_gain(params, box))
    earlier = {}
    for path in ("session1", "literal"):
        with PATHS[path] as settings:  # compiles each earlier path's programs
            earlier[path] = robust_lq_gain(params, box, **settings)
            robust_lq_gain(params, box, Q_NEW, R_NEW, **settings)
    robust_lq_gain(params, box, Q_NEW, R_NEW)
    with PATHS["literal"]:  # same definition (no tie-break) through the literal program
        literal_step1 = robust_lq_gain(params, box, refine_rel=0.0, **{
            k: v for k, v in SESSION1_SETTINGS.items() if k != "refine_rel"})
    tiebreak = robust_lq_gain(params, box, refine_rel=1e-4)
    print(f"[bench_lmi] K = {res.K.round(5).tolist()}, bound {res.cost_bound:.6g}, lmi_margin "
          f"{res.info.lmi_margin:.3e}, refined {res.info.refined}")
    dK = abs(res.K - literal_step1.K).max() / abs(literal_step1.K).max()
    print(f"[bench_lmi]   same problem, literal 15x15 program: max|dK|/max|K| = {dK:.1e} (rule "
          f"<= 1e-3), bound ratio - 1 = {res.cost_bound / literal_step1.cost_bound - 1:.1e}")
    for path, prev in earlier.items():
        dK = abs(tiebreak.K - prev.K).max() / abs(prev.K).max()
        dK0 = abs(res.K - prev.K).max() / abs(prev.K).max()
        print(f"[bench_lmi]   {path} path (tie-break, refined {prev.info.refined}): vs current "
              f"with tie-break max|dK|/max|K| = {dK:.1e} (rule <= 1e-3); vs current default "
              f"{dK0:.1e} (the tie-break moves K); bound ratio - 1 = "
              f"{res.cost_bound / prev.cost_bound - 1:.1e}")

    def synth(settings):
        return robust_lq_gain(params, box, **settings)

    def resolve(settings):
        return robust_lq_gain(params, box, Q_NEW, R_NEW, **settings)

    m = _interleaved({
        "synth": ("current", synth),
        "synth_session1": ("session1", synth),
        "synth_literal": ("literal", synth),
        "resolve": ("current", resolve),
        "resolve_session1": ("session1", resolve),
        "resolve_literal": ("literal", resolve),
        "resolve_tb": ("current", lambda s: robust_lq_gain(params, box, Q_NEW, R_NEW,
                                                           refine_rel=1e-4, **s)),
    }, N_WARM)

    t_clar, c_clar, runs = m["synth"]
    print(f"[bench_lmi] Clarabel warm synthesis: median {t_clar:.3f} s wall, {c_clar:.3f} s "
          f"CPU over {N_WARM} runs (target <= 0.3 s); iterations {runs[-1].info.iterations}, "
          f"refined {runs[-1].info.refined}")
    print(f"[bench_lmi]   phases (ms): {_phases(runs)}")
    _compare(m, "synth", ("synth_session1", "synth_literal"))

    # SCS, given a fair chance: the same scaled problem (the scaling is solver-independent).
    # First the package's design margin (1e-5) with eps 1e-8, then a ten times larger design
    # margin with eps 1e-7 (certify_tol = max(margin/10, 10 eps)); at most 200k iterations
    # (~20-30k are used). Looser requests (eps 1e-5..1e-7 with 20k-100k iterations) were
    # measured with the earlier two-step default and ended optimal_inaccurate or failed the
    # scaled certification. Only a certified result counts.
    best_scs = None
    for label, opts in (("eps 1e-8, margin 1e-5", {"eps_abs": 1e-8, "eps_rel": 1e-8,
                                                   "max_iters": 200_000}),
                        ("eps 1e-7, margin 1e-4", {"eps_abs": 1e-7, "eps_rel": 1e-7,
                                                   "max_iters": 200_000, "margin": 1e-4})):
        t_scs, _, scs = _timed(lambda: _try(lambda: robust_lq_gain(params, box, solver="SCS",
                                                                   **opts)))
        if isinstance(scs, LMICertificationError):
            print(f"[bench_lmi] SCS ({label}): {t_scs:.3f} s, NOT certified: {str(scs)[:140]}")
        else:
            dK = abs(scs.K - res.K).max() / abs(res.K).max()
            print(f"[bench_lmi] SCS ({label}): {t_scs:.3f} s, status {scs.info.status}, "
                  f"refined {scs.info.refined}, iterations {scs.info.iterations}, "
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
        # lmi_margin is the largest eigenvalue over all LMIs (< 0): more negative is better.
        # Both are set by the same design margin, so "equal" means within 1 % of each other.
        label, t_scs, scs = best_scs
        rel = res.info.lmi_margin / scs.info.lmi_margin - 1
        verdict = "better" if rel > 0.01 else ("equal (within 1 %)" if rel >= -0.01 else "WORSE")
        print(f"[bench_lmi] ratio SCS ({label})/Clarabel = {t_scs / t_clar:.0f}x (target >= "
              f"20x at an equal or better margin); Clarabel's lmi_margin "
              f"{res.info.lmi_margin:.4e} vs SCS's {scs.info.lmi_margin:.4e}: {verdict}; "
              f"smallest scaled margin Clarabel "
              f"{min(res.info.scaled_margins.values()):.3e}, SCS "
              f"{min(scs.info.scaled_margins.values()):.3e}")

    t_re, c_re, runs_re = m["resolve"]
    t_re1, c_re1, runs_re1 = m["resolve_tb"]
    re = runs_re[-1]
    print(f"[bench_lmi] re-solve with new Q/R via Parameters: median {t_re:.3f} s wall, "
          f"{c_re:.3f} s CPU (target <= 0.05 s); status {re.info.status}, refined "
          f"{re.info.refined}, iterations {re.info.iterations}; cold first synthesis "
          f"{cold:.3f} s, ratio cold/re-solve = {cold / t_re:.1f}x")
    print(f"[bench_lmi]   phases (ms): {_phases(runs_re)}")
    _compare(m, "resolve", ("resolve_session1", "resolve_literal"))
    print(f"[bench_lmi]   with the optional tie-break step (refine_rel=1e-4): "
          f"{t_re1:.3f} s wall, {c_re1:.3f} s CPU, iterations "
          f"{runs_re1[-1].info.iterations}, refined {runs_re1[-1].info.refined} = "
          f"{t_re1 / t_re:.2f}x the default re-solve")


def _try(fn):
    try:
        return fn()
    except LMICertificationError as exc:
        return exc


if __name__ == "__main__":
    main()
