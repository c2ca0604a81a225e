"""Benchmark: the error-controlled integration's default tolerances, chosen by measurement.

On ``BENCH_TOL_SCENARIOS`` (default 50) random scenarios of the friction Monte Carlo
(chapter 5's defaults, LQ and LQ + MRAC at the rates ``GAMMAS`` up to 55, 30 s each), every
step metric of chapter 5 (IAE, settling time, e_ss, overshoot, peak and residual swing, peak
current) of the error-controlled run is compared with fixed-step RK4 at h = 0.1 ms (the
reference), for each candidate ``(rtol, atol)``, and with fixed h = 1 ms (chapter 5's step)
for scale. Printed per candidate: the largest relative change of each metric (a metric whose
reference is below ``FLOOR`` of its column's largest value is compared relative to that
floor), the supported/inert verdicts that changed, and the mean accepted steps and
right-hand-side evaluations per run; for a metric that misses the target, its worst row's
reference value and absolute change (so a near-zero metric is told from an integration
error, which shrinks with ``rtol``). The loosest candidate meeting 1e-4 with
no verdict changed is printed beside the defaults in use (``simulate.DEFAULT_RTOL``,
``DEFAULT_ATOL``).

``--smoke`` (or ``BENCH_SMOKE=1``): 4 scenarios, 5 s runs.
"""

import os
import sys
import time

import numpy as np

from jibcrane_core.book import studies
from jibcrane_core.mathematics import simulate as sim

SMOKE = "--smoke" in sys.argv[1:] or os.environ.get("BENCH_SMOKE") == "1"
N = int(os.environ.get("BENCH_TOL_SCENARIOS", "4" if SMOKE else "50"))
T_FINAL = 5.0 if SMOKE else 30.0
SEED = 20261216
GAMMAS = [5.5e-5, 5.5, 55.0]
CANDIDATES = [(1e-4, 1e-6), (1e-5, 1e-7), (1e-6, 1e-8), (1e-7, 1e-9)]
METRICS = ("iae", "settling_time", "steady_state_error", "overshoot", "peak_gamma",
           "residual_swing", "peak_u")
FLOOR = 1e-6
TARGET = 1e-4


def worst_change(frame, ref):
    """Largest relative change per metric (both runs of every row), the worst row's reference
    value and absolute change per metric, and the verdict flips."""
    out, rows = {}, {}
    for m in METRICS:
        a = frame[[f"lq_{m}", f"mrac_{m}"]].to_numpy(float).ravel()
        b = ref[[f"lq_{m}", f"mrac_{m}"]].to_numpy(float).ravel()
        scale = np.maximum(np.abs(b), FLOOR * np.nanmax(np.abs(b)))
        with np.errstate(invalid="ignore", divide="ignore"):
            rel = np.where(scale > 0, np.abs(a - b) / scale, 0.0)
        if np.isnan(rel).all():  # e.g. never settled in a short run
            out[m], rows[m] = float("nan"), (float("nan"), float("nan"))
            continue
        k = int(np.nanargmax(rel))
        out[m] = float(rel[k])
        rows[m] = (float(b[k]), float(abs(a[k] - b[k])))
    flips = int((frame.supported != ref.supported).sum() + (frame.inert != ref.inert).sum())
    return out, rows, flips


def run(**integration):
    t0 = time.perf_counter()
    frame = studies.friction_monte_carlo(N, SEED, gamma_s_values=GAMMAS, progress=False,
                                         t_final=T_FINAL, **integration)
    return frame, time.perf_counter() - t0


def counts(**integration):
    """Mean accepted steps and RHS evaluations per run on the first scenarios' LQ + MRAC runs."""
    point = studies.chapter5_point(t_final=T_FINAL)
    scen = [point.scenario(None), point.scenario(point.mrac["paper"].with_rates(55.0))]
    b = sim.simulate_batch(point.plant, scen, T_FINAL, **integration)
    return float(np.mean(b.info["n_steps"])), float(np.mean(b.info["n_rhs"]))


def main():
    studies.friction_monte_carlo(2, 1, progress=False, t_final=1.0)  # compile, not counted
    studies.friction_monte_carlo(2, 1, progress=False, t_final=1.0, h=1e-3)
    ref, t_ref = run(h=1e-4)
    ok = ((ref.lq_status == "ok") & (ref.mrac_status == "ok")).sum()
    print(f"{N} Monte Carlo scenarios x gamma_s in {GAMMAS} ({len(ref)} rows, {ok} ran "
          f"without failure), {T_FINAL:g} s runs; reference fixed RK4 h = 0.1 ms "
          f"({t_ref:.1f} s); supported {int(ref.supported.sum())}, inert {int(ref.inert.sum())}")
    rows = [("fixed RK4 h = 1 ms", {"h": 1e-3})]
    rows += [(f"rtol = {r:.0e}, atol = {a:.0e}", {"rtol": r, "atol": a}) for r, a in CANDIDATES]
    chosen = None
    for label, integ in rows:
        frame, t = run(**integ)
        change, rows_at, flips = worst_change(frame, ref)
        steps, n_rhs = counts(**integ)
        meets = max(change.values()) <= TARGET and flips == 0
        print(f"  {label}: {t:.1f} s, {steps:.0f} steps and {n_rhs:.0f} RHS evaluations per run; "
              f"verdicts changed {flips}; largest relative change: "
              + ", ".join(f"{m} {v:.1e}" for m, v in change.items())
              + f" -> {'meets' if meets else 'misses'} {TARGET:g}")
        for m, v in change.items():
            if v > TARGET:
                value, diff = rows_at[m]
                print(f"    {m}: worst row's reference {value:.3e}, absolute change {diff:.1e}")
        if "rtol" in integ and meets and chosen is None:
            chosen = (integ["rtol"], integ["atol"])
    print(f"  loosest candidate meeting {TARGET:g}: {chosen}; defaults in use: rtol = "
          f"{sim.DEFAULT_RTOL:g}, atol = {sim.DEFAULT_ATOL:g}")


if __name__ == "__main__":
    main()
