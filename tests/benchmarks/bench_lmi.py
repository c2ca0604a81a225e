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

import cvxpy  # noqa: F401  (import cost not part of the measurement)

from jibcrane_core.lmi import LMICertificationError, robust_lq_gain
from jibcrane_core.model import CraneParameters, UncertaintyBox

N_WARM = 5


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def main():
    params, box = CraneParameters(), UncertaintyBox()
    cold, res = _timed(lambda: robust_lq_gain(params, box))
    warm = [_timed(lambda: robust_lq_gain(params, box))[0] for _ in range(N_WARM)]
    t_clar = statistics.median(warm)
    print(f"[bench_lmi] Clarabel warm synthesis: median {t_clar:.3f} s (target <= 0.3 s), "
          f"lmi_margin {res.info.lmi_margin:.3e}, K = {res.K.round(4).tolist()}")

    t_scs, scs = _timed(lambda: _try(lambda: robust_lq_gain(params, box, solver="SCS")))
    if isinstance(scs, LMICertificationError):
        print(f"[bench_lmi] SCS: {t_scs:.3f} s, NOT certified: {str(scs)[:160]}")
    else:
        print(f"[bench_lmi] SCS: {t_scs:.3f} s, status {scs.info.status}, "
              f"lmi_margin {scs.info.lmi_margin:.3e}")
    print(f"[bench_lmi] ratio SCS/Clarabel = {t_scs / t_clar:.1f}x (target >= 20x at an equal "
          f"or better margin)")

    q_new, r_new = (1000.0, 800.0, 50.0, 100.0, 200.0, 0.0, 0.0), 2.0
    resolve = [_timed(lambda: robust_lq_gain(params, box, q_new, r_new))[0]
               for _ in range(N_WARM)]
    t_re = statistics.median(resolve)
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
