"""Chapter 9's comparison: every design of :mod:`jibcrane_core.book.designs` under every
condition of a real sensor and actuator, with stick-slip friction.

Conditions (:func:`conditions`) are sets of :class:`~jibcrane_core.mathematics.simulate.Scenario`
options: ``ideal`` (chapters 5 and 8: the continuous law, exact states), ``noise`` (the
sampled controller at ``sample_time`` reading noisy, quantized positions), ``saturation``
(current limit and first-order current loop), ``sampled`` (at ``sample_time``),
``sampled_slow`` (at ``slow_sample_time``) and ``all`` (noise, quantization, saturation,
current loop, sampled at ``sample_time``). A condition with noise runs once per seed.

:func:`design_comparison` returns one row per design, condition and seed
(:data:`ROW_METRICS`), in this process or as one Dask task per design; every seed is fixed
before any task runs, so the frame does not depend on where it ran. :func:`summary` averages
the seeds; :func:`recommendation` applies the chapter's rule.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd

from ..mathematics import closed_loop, sampled, simulate as sim
from ..mathematics.checks import check_count, check_positive, check_vector
from .chapter5 import DT_OUT  # the metrics' samples, as chapters 5 and 8 record them
from .executor import progress_bar, run_tasks

__all__ = ["CONDITION_NAMES", "CONDITION_LABELS", "ROW_METRICS", "conditions",
           "sampled_stability", "design_comparison", "summary", "recommendation",
           "conditions_frame", "pivot_frame", "METRIC_COLUMNS", "metrics_frame"]

CONDITION_NAMES = ("ideal", "noise", "saturation", "sampled", "sampled_slow", "all")
CONDITION_LABELS = {"ideal": "ideal", "noise": "noise + quantization",
                    "saturation": "saturation + current loop", "sampled": "sampled",
                    "sampled_slow": "sampled, slow", "all": "all together"}
#: Columns of a comparison row besides design, condition and seed (JSON ``comparison``).
ROW_METRICS = ("iae", "steady_state_error", "settling_time", "peak_swing", "residual_swing",
               "peak_current", "rms_current", "stable")


def conditions(noise_std, quantization, i_max, current_bandwidth, sample_time,
               slow_sample_time):
    """The Scenario options of every condition of :data:`CONDITION_NAMES` (validated by name)."""
    noise_std = tuple(check_vector("noise_std", noise_std, 2, nonnegative=True))
    quantization = tuple(check_vector("quantization", quantization, 2, nonnegative=True))
    i_max = check_positive("i_max", i_max)
    current_bandwidth = check_positive("current_bandwidth", current_bandwidth)
    sample_time = check_positive("sample_time", sample_time)
    slow_sample_time = check_positive("slow_sample_time", slow_sample_time)
    sensors = {"noise_std": noise_std, "quantization": quantization}
    actuator = {"i_max": i_max, "current_bandwidth": current_bandwidth}
    return {"ideal": {},
            "noise": {"sample_time": sample_time, **sensors},
            "saturation": dict(actuator),
            "sampled": {"sample_time": sample_time},
            "sampled_slow": {"sample_time": slow_sample_time},
            "all": {"sample_time": sample_time, **sensors, **actuator}}


def _noisy(options):
    return any(options.get("noise_std", (0.0, 0.0))) or any(options.get("quantization",
                                                                         (0.0, 0.0)))


def sampled_stability(params, controller, options, l_values):
    """Spectral radius of the sampled loop's linear part (no MRAC, no friction, frozen ``l``)
    at the worst length of ``l_values`` (:func:`~jibcrane_core.mathematics.sampled.
    sampled_spectral_radius`); NaN for a continuous condition."""
    if options.get("sample_time") is None:
        return float("nan")
    return sampled.sampled_spectral_radius(params, controller.gain_of_l, l_values,
                                           options["sample_time"],
                                           options.get("current_bandwidth"))


def _design_rows(params, box, controller, cases, r, t_final, profile):
    """Rows of one design: ``cases`` is a list of ``(condition, options, seed)``."""
    lengths = profile.frozen_lengths(7)
    scenarios = [controller.scenario(r, "stick-slip", profile, noise_seed=seed or 0, **opts)
                 for _, opts, seed in cases]
    runs = sim.simulate_batch(params, scenarios, t_final, dt_out=DT_OUT, box=box)
    met = runs.metrics()
    rms = sim.rms_current(runs.channel("u"))
    poles = np.concatenate([closed_loop.closed_loop_poles(
        params, [(l, 0.0, 0.0)], controller.gain_of_l(l))[0] for l in lengths])
    radius = {}
    rows = []
    for i, (condition, opts, seed) in enumerate(cases):
        if condition not in radius:
            radius[condition] = sampled_stability(params, controller, opts, lengths)
        rho = radius[condition]
        ok = bool(runs.ok[i])
        rows.append({
            "design": controller.name, "condition": condition, "seed": seed,
            "iae": float(met["iae"][i]),
            "steady_state_error": float(met["steady_state_error"][i]),
            "settling_time": float(met["settling_time"][i]),
            "peak_swing": float(met["peak_gamma"][i]),
            "residual_swing": float(met["residual_swing"][i]),
            "peak_current": float(met["peak_u"][i]),
            "rms_current": float(rms[i]) if ok else float("nan"),
            "stable": ok and not rho >= 1.0,
            "status": runs.status_names[i], "sampled_radius": rho,
            "fastest_pole": float(poles.real.min()),
            "n_steps": int(runs.info["n_steps"][i]),
        })
    return rows


def design_comparison(params, box, controllers, condition_options, *, r, t_final, profile,
                      seeds=(0,), client=None, progress=True):
    """Every design under every condition with stick-slip friction: one row per run.

    Parameters
    ----------
    params : CraneParameters
    box : UncertaintyBox
    controllers : mapping name -> designs.Controller
    condition_options : mapping condition -> Scenario options (:func:`conditions`)
    r, t_final : float
        Step of the load position [m] and horizon [s].
    profile : HoistProfile
    seeds : sequence of int
        Noise seeds; a condition with noise or quantization runs once per seed, the others
        once (seed ``None``).
    client : distributed.Client, optional
        One task per design; default in this process.

    Returns
    -------
    pandas.DataFrame
        Columns ``design, condition, seed`` and :data:`ROW_METRICS` plus ``status``,
        ``sampled_radius`` (the linear sampled loop's spectral radius, NaN when continuous),
        ``fastest_pole`` (of the continuous frozen loop over the profile's lengths [1/s]) and
        ``n_steps``. ``stable``: the run stayed finite inside the region and, when sampled,
        the radius is below 1. Metrics of a run that left the region are NaN.
    """
    if not controllers:
        raise ValueError("controllers must not be empty")
    unknown = [c for c in condition_options if c not in CONDITION_NAMES]
    if unknown:
        raise ValueError(f"condition_options has unknown conditions {unknown}; "
                         f"known: {CONDITION_NAMES}")
    options = {f.name for f in dataclasses.fields(sim.Scenario)} - {
        "K", "r", "friction", "profile", "schedule", "mrac", "noise_seed"}
    for condition, opts in condition_options.items():
        wrong = sorted(set(opts) - options)
        if wrong:
            raise ValueError(f"condition_options[{condition!r}] has unknown options {wrong}; "
                             f"known: {sorted(options)}")
    seeds = [check_count(f"seeds[{i}]", s) for i, s in enumerate(seeds)]
    if not seeds:
        raise ValueError("seeds must hold at least one seed")
    if client is not None and not callable(getattr(client, "submit", None)):
        raise ValueError(f"client must be None or a dask.distributed Client, got {client!r}")
    cases = [(c, opts, seed) for c, opts in condition_options.items()
             for seed in (seeds if _noisy(opts) else [None])]
    args = [(params, box, ctrl, cases, r, t_final, profile) for ctrl in controllers.values()]
    with progress_bar(len(args), "designs", progress) as bar:
        parts = run_tasks(_design_rows, args, client=client, name="comparison", progress=bar)
    return pd.DataFrame([row for part in parts for row in part])


def summary(frame):
    """One row per design and condition: the metrics averaged over the seeds (NaN if any
    seed's run left the region: no average of the runs that stayed), ``stable`` only if every
    seed's run is, and the seeds' spread of the IAE (``iae_spread``, max - min)."""
    metrics = [m for m in ROW_METRICS if m != "stable"]
    grouped = frame.groupby(["design", "condition"], sort=False)
    out = grouped[metrics].agg(lambda v: v.mean(skipna=False))
    out["stable"] = grouped["stable"].all()
    out["iae_spread"] = grouped["iae"].agg(lambda v: v.max(skipna=False) - v.min(skipna=False))
    out["n_seeds"] = grouped.size()
    out["fastest_pole"] = grouped["fastest_pole"].first()
    out["sampled_radius"] = grouped["sampled_radius"].first()
    return out.reset_index()


def recommendation(table, condition="all", baseline="theorem1"):
    """The chapter's rule: among the designs stable under ``condition``, the lowest friction
    IAE; with the designs it beats on both IAE and RMS current (Pareto) and its price.

    Returns a dict: ``best`` (design name or None), ``iae``, ``rms_current``,
    ``peak_current``, ``baseline_iae``, ``dominated`` (designs with a larger IAE and a larger
    RMS current), ``unstable`` (designs not stable under ``condition``), ``pareto`` (designs
    no other stable design beats on both).
    """
    rows = table[table["condition"] == condition].set_index("design")
    stable = rows[rows["stable"] & np.isfinite(rows["iae"])]
    unstable = [d for d in rows.index if d not in stable.index]
    if stable.empty:
        return {"condition": condition, "best": None, "unstable": unstable, "pareto": [],
                "dominated": []}
    best = stable["iae"].idxmin()
    pareto = [d for d in stable.index if not any(
        (stable.loc[o, "iae"] <= stable.loc[d, "iae"]) and
        (stable.loc[o, "rms_current"] <= stable.loc[d, "rms_current"]) and
        ((stable.loc[o, "iae"] < stable.loc[d, "iae"]) or
         (stable.loc[o, "rms_current"] < stable.loc[d, "rms_current"]))
        for o in stable.index if o != d)]
    dominated = [d for d in stable.index if d != best
                 and stable.loc[d, "iae"] > stable.loc[best, "iae"]
                 and stable.loc[d, "rms_current"] > stable.loc[best, "rms_current"]]
    base = rows.loc[baseline] if baseline in rows.index else None
    return {"condition": condition, "best": best, "iae": float(stable.loc[best, "iae"]),
            "rms_current": float(stable.loc[best, "rms_current"]),
            "peak_current": float(stable.loc[best, "peak_current"]),
            "baseline_iae": None if base is None else float(base["iae"]),
            "dominated": dominated, "unstable": unstable, "pareto": pareto}


def conditions_frame(condition_options):
    """One row per condition: sample time [ms], noise and quantization of ``[xi, gamma]`` in
    µm / mrad, current limit [A] and current-loop bandwidth [Hz]; NaN where there is none."""
    def row(opts):
        noise = opts.get("noise_std", (0.0, 0.0))
        quant = opts.get("quantization", (0.0, 0.0))
        return {"sample time [ms]": 1e3 * opts.get("sample_time", np.nan),
                r"noise $\sigma_\xi$ [µm]": 1e6 * noise[0],
                r"noise $\sigma_\gamma$ [mrad]": 1e3 * noise[1],
                r"step $q_\xi$ [µm]": 1e6 * quant[0], r"step $q_\gamma$ [mrad]": 1e3 * quant[1],
                "current limit [A]": opts.get("i_max", np.nan),
                "current loop [Hz]": opts.get("current_bandwidth", np.nan) / (2 * np.pi)}
    frame = pd.DataFrame({CONDITION_LABELS[c]: row(o) for c, o in condition_options.items()}).T
    frame.index.name = "condition"
    return frame


def pivot_frame(table, column, fmt, labels):
    """``column`` of a :func:`summary` table as design x condition text, ``fmt`` applied;
    a design not stable under a condition reads "unstable (ρ = ...)" or "unstable (left the
    region)"."""
    cell = table.set_index(["design", "condition"])
    out = {}
    for n in dict.fromkeys(table["design"]):
        out[labels[n]] = {}
        for c in dict.fromkeys(table["condition"]):
            row = cell.loc[(n, c)]
            rho = row["sampled_radius"]
            out[labels[n]][CONDITION_LABELS[c]] = (
                fmt.format(row[column]) if row["stable"] else
                "unstable" + (f" (ρ = {rho:.2f})" if rho >= 1 else " (left the region)"))
    frame = pd.DataFrame(out).T
    frame.index.name = "design"
    return frame


#: Book headers of the metrics of a comparison row, and their scale from SI (mm, mrad).
METRIC_COLUMNS = {"iae": ("IAE [m s]", 1.0), "steady_state_error": ("final error [mm]", 1e3),
                  "settling_time": ("settling [s]", 1.0),
                  "peak_swing": ("peak swing [mrad]", 1e3),
                  "residual_swing": ("residual swing [mrad]", 1e3),
                  "peak_current": ("peak current [A]", 1.0),
                  "rms_current": ("RMS current [A]", 1.0)}


def metrics_frame(table, condition, labels):
    """Every metric of :data:`METRIC_COLUMNS` per design under ``condition``, and "stable"."""
    rows = table[table["condition"] == condition].set_index("design")
    frame = pd.DataFrame({labels[n]: {header: row[m] * scale for m, (header, scale) in
                                      METRIC_COLUMNS.items()}
                          | {"stable": "yes" if row["stable"] else "no"}
                          for n, row in rows.iterrows()}).T
    frame.index.name = "design"
    return frame
