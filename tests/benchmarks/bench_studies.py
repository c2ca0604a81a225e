"""Benchmark: the friction Monte Carlo of chapter 6 at full size, in-process and on Dask.

Figures (``BENCH_MC_SCENARIOS`` scenarios, default 10,000, chapter 5's defaults: one LQ-only
and one LQ + MRAC run of 30 s per scenario), all with the default error-controlled
integration unless said:
1. one 30 s run (LQ + MRAC, stick-slip), median of 31 after a first run: wall time (target <= 5 ms), accepted
   and rejected steps and right-hand-side evaluations against fixed-step RK4 at h = 1 ms
   (30,000 steps, 120,000 evaluations);
2. baseline, measured in the same process: the study with fixed h = 1 ms on the first
   ``BASELINE_SCENARIOS`` scenarios, and the default on the same scenarios: the ratio
   (target >= 5x), with the largest relative change of the IAE and the verdicts changed;
3. in-process on all cores (chunks at once on one numba thread each), target <= 40 s for
   10,000 on 2 cores;
4. on a 2-worker ``LocalCluster`` (one thread each), target <= 40 s; the DataFrame must be
   identical to the in-process one (seeded draws made before any task).

The load of the machine (1-minute load average, ``nproc``) is printed with every figure:
the targets assume the 2 cores are free. ``BENCH_MC_BASELINE`` sets the baseline's size. ``--smoke`` (or ``BENCH_SMOKE=1``): 40 scenarios in
chunks of 10 and a 10-scenario baseline, the same figures (10,000-scenario times then
extrapolated, targets not judged).
"""

import os
import statistics
import sys
import time

import numba
import numpy as np
import pandas as pd

from jibcrane_core.book import studies
from jibcrane_core.mathematics import simulate as sim

SMOKE = "--smoke" in sys.argv[1:] or os.environ.get("BENCH_SMOKE") == "1"
N = int(os.environ.get("BENCH_MC_SCENARIOS", "40" if SMOKE else "10000"))
BASELINE_SCENARIOS = int(os.environ.get("BENCH_MC_BASELINE", "10" if SMOKE else "400"))
CHUNK = 10 if SMOKE else 100  # scenarios per task: several tasks even at the smoke size
SEED = 20261215
TARGET_S = 40.0
TARGET_RATIO = 5.0
TARGET_RUN_S = 5e-3
ONE_RUN_REPEATS = 5 if SMOKE else 31  # runs timed after a first one; their median is reported


def load():
    return f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs"


def judged(good):
    return "not judged (smoke)" if SMOKE else ("OK" if good else "MISSED")


def one_run():
    """Median wall time of one 30 s LQ + MRAC run, and its counters against h = 1 ms."""
    point = studies.chapter5_point()
    sc = point.scenario(point.mrac[point.parameters["error_model"]])
    numba.set_num_threads(1)
    sim.simulate(point.plant, sc, 30.0)  # first call: the gain's frozen check, then cached
    times = []
    for _ in range(ONE_RUN_REPEATS):
        t0 = time.perf_counter()
        res = sim.simulate(point.plant, sc, 30.0)
        times.append(time.perf_counter() - t0)
    fixed = sim.simulate(point.plant, sc, 30.0, h=studies.STEP)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    return statistics.median(times), res.info, fixed.info


def main():
    from distributed import Client, LocalCluster

    print(f"start: {load()}", flush=True)
    studies.friction_monte_carlo(4, 1, progress=False)  # compile/load kernels, not counted
    studies.friction_monte_carlo(4, 1, progress=False, h=studies.STEP)
    t_run, info, info_fixed = one_run()
    print(f"friction Monte Carlo, {N} scenarios (chapter 5 defaults, 2 runs of 30 s each), "
          f"error-controlled (rtol = {sim.DEFAULT_RTOL:g}, atol = {sim.DEFAULT_ATOL:g}):")
    print(f"  one 30 s LQ + MRAC run, 1 thread, median of {ONE_RUN_REPEATS}: {1e3 * t_run:.2f} ms (target <= "
          f"{1e3 * TARGET_RUN_S:g} ms: {judged(t_run <= TARGET_RUN_S)}); {info['n_steps']} "
          f"steps ({info['n_rejected']} rejected), {info['n_rhs']} RHS evaluations, against "
          f"{info_fixed['n_steps']} steps and {info_fixed['n_rhs']} evaluations at h = 1 ms "
          f"({info_fixed['n_rhs'] / info['n_rhs']:.1f}x fewer); {load()}", flush=True)
    t0 = time.perf_counter()
    base = studies.friction_monte_carlo(BASELINE_SCENARIOS, SEED, progress=False,
                                        chunk_size=CHUNK, h=studies.STEP)
    t_base = time.perf_counter() - t0
    t0 = time.perf_counter()
    sub = studies.friction_monte_carlo(BASELINE_SCENARIOS, SEED, progress=False,
                                       chunk_size=CHUNK)
    t_sub = time.perf_counter() - t0
    iae = ["lq_iae", "mrac_iae"]
    iae_change = float(np.nanmax(np.abs(sub[iae].to_numpy() / base[iae].to_numpy() - 1)))
    flips = int((sub.supported != base.supported).sum() + (sub.inert != base.inert).sum())
    ratio = t_base / t_sub
    print(f"  baseline fixed h = 1 ms, first {BASELINE_SCENARIOS} scenarios: {t_base:.1f} s; "
          f"default on the same: {t_sub:.1f} s: {ratio:.1f}x faster (target >= "
          f"{TARGET_RATIO:g}x: {judged(ratio >= TARGET_RATIO)}); IAE changed by at most "
          f"{iae_change:.1e} (relative), verdicts changed {flips}; {load()}", flush=True)
    scale = 10_000 / N
    t0 = time.perf_counter()
    here = studies.friction_monte_carlo(N, SEED, progress=False, chunk_size=CHUNK)
    t_here = time.perf_counter() - t0
    print(f"  in-process ({numba.config.NUMBA_NUM_THREADS} chunks at once, one thread each): "
          f"{t_here:.1f} s "
          f"({1e3 * t_here / N:.2f} ms/scenario); 10,000 scenarios "
          f"{'took' if N == 10_000 else 'would take'} {t_here * scale:.0f} s, target <= "
          f"{TARGET_S:g} s: {judged(t_here * scale <= TARGET_S)}; {load()}", flush=True)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0", silence_logs=50) as cluster, \
            Client(cluster) as client:
        studies.friction_monte_carlo(4, 1, client=client, progress=False)  # warm workers
        t0 = time.perf_counter()
        there = studies.friction_monte_carlo(N, SEED, client=client, progress=False,
                                             chunk_size=CHUNK)
        t_there = time.perf_counter() - t0
    pd.testing.assert_frame_equal(here, there)
    ok = int(((here.lq_status == "ok") & (here.mrac_status == "ok")).sum())
    print(f"  2-worker LocalCluster: {t_there:.1f} s; 10,000 scenarios "
          f"{'took' if N == 10_000 else 'would take'} {t_there * scale:.0f} s, target <= "
          f"{TARGET_S:g} s: {judged(t_there * scale <= TARGET_S)}; DataFrame identical to "
          f"in-process: yes; {ok} of {N} scenarios ran without failure; claim supported in "
          f"{int(here.supported.sum())}; {load()}", flush=True)


if __name__ == "__main__":
    main()
