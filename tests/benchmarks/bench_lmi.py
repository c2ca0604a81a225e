"""Benchmark: Theorem 1 (robust LQ synthesis, eqs. 5-7) for the default problem.

Figures, each printed as a ratio against a baseline measured in this process:
1. median warm synthesis with Clarabel (both steps + numpy certification), target <= 0.3 s;
   baseline: the same problem with SCS (its status and certified margin are printed, or its
   certification failure), target Clarabel >= 20x faster at an equal or better margin.
2. re-solve with new Q/R through the cvxpy Parameters (no recompilation), target <= 0.05 s;
   baseline: the cold first synthesis (compile + pilot solve).
"""

import statistics
import time
import warnings

import cvxpy  # noqa: F401  (import cost not part of the measurement)

from jibcrane_core.lmi import LMICertificationError, robust_lq_gain
from jibcrane_core.model import CraneParameters, UncertaintyBox

N_WARM = 5


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def main():
    warnings.simplefilter("ignore", UserWarning)  # cvxpy "may be inaccurate": status is printed
    params, box = CraneParameters(), UncertaintyBox()
    cold, res = _timed(lambda: robust_lq_gain(params, box))
    warm = [_timed(lambda: robust_lq_gain(params, box))[0] for _ in range(N_WARM)]
    t_clar = statistics.median(warm)
    print(f"[bench_lmi] Clarabel warm synthesis: median {t_clar:.3f} s (target <= 0.3 s), "
          f"lmi_margin {res.info.lmi_margin:.3e}, K = {res.K.round(4).tolist()}")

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
        t_scs, scs = _timed(lambda: _try(lambda: robust_lq_gain(params, box, solver="SCS",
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

    q_new, r_new = (1000.0, 800.0, 50.0, 100.0, 200.0, 0.0, 0.0), 2.0
    resolve = [_timed(lambda: robust_lq_gain(params, box, q_new, r_new))[0]
               for _ in range(N_WARM)]
    t_re = statistics.median(resolve)
    re = robust_lq_gain(params, box, q_new, r_new)
    print(f"[bench_lmi] re-solve: status {re.info.status}, refined {re.info.refined}, "
          f"Clarabel iterations {re.info.iterations}")
    print(f"[bench_lmi] re-solve with new Q/R via Parameters: median {t_re:.3f} s "
          f"(target <= 0.05 s); cold first synthesis {cold:.3f} s, ratio cold/re-solve = "
          f"{cold / t_re:.1f}x")


def _try(fn):
    try:
        return fn()
    except LMICertificationError as exc:
        return exc


if __name__ == "__main__":
    main()
