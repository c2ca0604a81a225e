"""Chapter 8's generated sentences: what robustness costs and what scheduling on ``l`` recovers.

Every sentence the chapter prints about its numbers is built here, on the primitives of
:mod:`jibcrane_core.book.wording`, with a case for each outcome a re-run can meet: a gap that
is undefined (Theorem 1 already at the frozen LQR limit), closed, not closed or widened; bounds
equal as printed (a degenerate box); a frozen pole in the right half-plane; a peak current or a
settling time that is zero or unbounded; an MRAC that changes little, lowers or raises the
friction IAE; no certified design.

The chapter's computation is here too, as the short calls its notebook shows: the designs
(:func:`design_names` for :func:`jibcrane_core.book.designs.build_controllers`), the actual LQ
costs beside the bounds (:func:`actual_costs`), the frozen poles on the dense grid of the box
in one stacked call per design (:func:`frozen_grid`), each certified design's Lyapunov function
along the time-varying run (:func:`lyapunov_along_sweep`), the rate-box study
(:func:`rate_box_bounds`) and chapter 5's step for each design (:func:`step_runs`); then its
tables, figures, glued values and results record. The horizons of the swept-``l`` cost and run
never exceed the chapter's ``t_final`` (:func:`cost_horizon`).

Arguments named ``by_design`` are mappings design name -> value over the names of
:data:`jibcrane_core.book.designs.LABELS` (``"frozen_lqr"``, ``"theorem1"``,
``"scheduled_common"``, ``"scheduled_pdlf"``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ..mathematics import closed_loop as cl, lq, scheduled as sc, simulate as sim, theorem1
from ..mathematics.certify import LMICertificationError, LMISolverError
from ..mathematics.checks import check_reference_step
from ..mathematics.model import UncertaintyBox
from . import designs as book_designs
from .chapter import chapter_setup
from .chapter5 import DT_OUT
from .designs import COLOURS, LABELS
from .plots import column_figure
from .tables import GAIN_TEX, GAIN_UNITS, book_table
from .wording import best_of, change, count_phrase, join, number, percent, quantity

__all__ = ["LITTLE_CHANGE", "BOUND_DIGITS", "gap_phrase", "pole_phrase", "bound_ratio_phrase",
           "signed_pole", "costs_paragraph", "design_bullet", "settling_bullet", "mrac_bullet",
           "best_mrac_bullet", "recommend", "recommendation", "reading_paragraph",
           "dense_grid_sentence", "ltv_sentence", "rate_box_sentence", "gap_in_both",
           "validate", "N_TABLE", "N_GRID", "T_COST_MAX", "T_LTV_MAX", "RATE_SCALES", "design_names",
           "cost_horizon", "Costs", "actual_costs", "frozen_grid", "lyapunov_along_sweep",
           "toward_lqr_by_design", "rate_box_bounds", "Steps", "step_runs", "bounds_table",
           "poles_table", "toward_lqr_table", "toward_lqr_lines", "rate_table", "steps_table",
           "ltv_figure", "gains_figure", "steps_figure", "costs_text", "checks_text",
           "runs_text", "reading_text", "certificates", "scheduling_verdict",
           "glue_numbers", "results", "reproducibility"]

#: A relative change of the friction IAE below this is "little" (5 %).
LITTLE_CHANGE = 0.05
#: Significant digits of a cost bound in the text; two bounds are "equal" when they agree to
#: one digit less (the solver pins a bound to about 1e-7, a rounding boundary must not split it).
BOUND_DIGITS = 5


def _bound(x):
    return number(x, BOUND_DIGITS)


def _same(a, b):
    """Two costs equal to the digits the text can vouch for."""
    return number(a, BOUND_DIGITS - 1) == number(b, BOUND_DIGITS - 1)


def gap_phrase(fraction):
    """How much of the gap from Theorem 1 to the frozen LQR limit a design closes, in words.

    Cases: undefined (no gap: Theorem 1 is at the limit, or a value is not finite); none
    (below 0.5 %); a negative fraction (the design is further from the limit than Theorem
    1: "widens the gap by 108 %"); all (the limit reached); nearly all, with the digits that
    keep it below 100 % ("99.98 %"); otherwise "closes 17.3 % of the gap".
    """
    f = float(fraction)
    if not math.isfinite(f):
        return "closes an undefined share of the gap (there is no gap to close)"
    if 100 * abs(f) < 0.5:  # below half a per cent: nothing a reader could see
        return "closes none of the gap"
    digits = 3
    while number(100 * abs(f), digits) == "100" and abs(f) != 1.0 and digits < 6:
        digits += 1  # 99.98 %, not "100 %" for a bound still above the limit
    pct = number(100 * abs(f), digits)
    if f < 0:
        return f"widens the gap by {pct} % of it"
    if f >= 1.0:
        return "closes all of the gap"
    return f"closes {pct} % of the gap"


def gap_in_both(gap, gap_cost):
    """A design's gap in the bound and in the actual cost at the worst frozen length, in words
    (the two columns of the table of bounds): "closes 16.6 % of the gap in the bound and
    widens the gap by 2.07 % of it in the actual cost at the worst frozen length"."""
    return (f"{gap_phrase(gap)} in the bound and {gap_phrase(gap_cost)} in the actual cost at "
            "the worst frozen length")


def pole_phrase(value, what="slowest frozen pole"):
    """A clause on a design's pole with its meaning: "its slowest frozen pole is −0.275 1/s"
    or, when it is not negative, "it has a frozen pole in the right half-plane (real part
    4.73 1/s)"; undefined in words."""
    v = float(value)
    if not math.isfinite(v):
        return f"its {what} is undefined"
    if v >= 0:
        where = "on the imaginary axis" if v == 0 else "in the right half-plane"
        return f"it has a frozen pole {where} (real part {quantity(v, '1/s')})"
    return f"its {what} is {quantity(v, '1/s')}"


def signed_pole(value):
    """A pole's real part for a comparison in brackets: "−0.275", "23 (unstable)"."""
    v = float(value)
    return number(v) + (" (unstable)" if math.isfinite(v) and v >= 0 else "")


def bound_ratio_phrase(lo, hi):
    """"2.1 to 3.6 times" or, when both print alike, "3.6 times"."""
    a, b = number(lo, 2), number(hi, 2)
    return f"{a} times" if a == b else f"{a} to {b} times"


def costs_paragraph(labels, bounds, certified, cost_max, bound_over_cost, cost_over_lqr,
                    gap, gap_cost, cost_frozen_max, cost_ltv, th1_over_lqr):
    """The paragraph after the table of bounds: bounds against actual costs, then per design.

    ``labels`` the scheduled design names in order; the other arguments by design. Cases: a
    certified design whose actual cost exceeds its bound (a wrong certificate, said so);
    Theorem 1's bound more or less conservative than its cost of robustness; a scheduled
    design whose worst frozen actual cost is above Theorem 1's, equal to it, or below.
    """
    cert = [n for n in bounds if certified.get(n)]
    over = [LABELS[n] for n in cert if cost_max[n] > bounds[n]]
    ratios = [bound_over_cost[n] for n in cert if math.isfinite(bound_over_cost[n])]
    if over:
        s = f"The actual cost exceeds the bound for {join(over)}: a wrong certificate. "
    elif ratios:
        s = ("No certified design's actual cost exceeds its bound: the bounds are "
             f"{bound_ratio_phrase(min(ratios), max(ratios))} the largest actual cost. ")
    else:
        s = "No design is certified, so no bound is compared with an actual cost. "
    b, c = bound_over_cost.get("theorem1", math.nan), cost_over_lqr["theorem1"]
    head = f"Theorem 1's bound is {number(th1_over_lqr, 2)} times the frozen LQR limit"
    if math.isfinite(b) and number(b, 3) != number(c, 3) and b > c:
        s += (f"{head}, but its actual cost is at most {number(c, 3)} times the frozen LQR cost "
              f"at the same length and the bound {number(b, 3)} times its largest actual "
              "cost: the larger factor is the conservatism of the bound, the smaller the cost "
              "of robustness.")
    else:
        s += (f"{head} and its actual cost up to {number(c, 3)} times the frozen LQR cost at "
              "the same length: most of the first ratio is the cost of robustness.")
    w1 = cost_frozen_max["theorem1"]
    for n in labels:
        w = cost_frozen_max[n]
        if _same(w, w1):
            s += (f" {LABELS[n]} {gap_phrase(gap[n])} in the bound; at the worst frozen length "
                  f"its actual cost equals Theorem 1's ({_bound(w)})")
        else:
            s += (f" {LABELS[n]} {gap_in_both(gap[n], gap_cost[n])} (its cost there "
                  f"{_bound(w)}, Theorem 1's {_bound(w1)})")
        a, a1 = _bound(cost_ltv[n]), _bound(cost_ltv["theorem1"])
        s += (f"; along the sweep its cost is {a} against Theorem 1's {a1}."
              if not _same(cost_ltv[n], cost_ltv["theorem1"]) else
              f"; along the sweep its cost equals Theorem 1's ({a}).")
    return s


def design_bullet(name, th1_bound, lqr_limit, bound, gap, cost_max, cost_max_th1, slowest,
                  fastest, gain_peak, gain_unit, iae, peak_u):
    """One bullet per scheduled design: its gap, bound, costs, poles, gain and friction run.

    ``slowest``, ``fastest``, ``iae`` and ``peak_u`` are by design (the design's own, Theorem
    1's and frozen LQR's are quoted); the rest are the design's values.
    """
    return (
        f"* **{LABELS[name]}** {gap_phrase(gap)} between Theorem 1's bound "
        f"({_bound(th1_bound)}) and the frozen LQR limit ({_bound(lqr_limit)}): bound "
        f"{_bound(bound)}, actual cost at most {_bound(cost_max)} at a frozen length (Theorem "
        f"1 {_bound(cost_max_th1)}). On the grid of the box "
        f"{pole_phrase(slowest[name])} (Theorem 1 {signed_pole(slowest['theorem1'])}, frozen "
        f"LQR {signed_pole(slowest['frozen_lqr'])}), its fastest {quantity(fastest[name], '1/s')} (frozen LQR "
        f"{quantity(fastest['frozen_lqr'], '1/s')}), its largest gain entry "
        f"{quantity(gain_peak, gain_unit)}. With friction the IAE is "
        f"{quantity(iae[name], 'm s')} (Theorem 1 {quantity(iae['theorem1'], 'm s')}) at a "
        f"peak current of {quantity(peak_u[name], 'A')} (Theorem 1 "
        f"{quantity(peak_u['theorem1'], 'A')}).")


def settling_bullet(labels, settling, bounds):
    """Settling times without friction and the relative changes of bound and settling time.

    Cases: every design settles (the times, then the changes in per cent); some do not within
    the horizon (named apart, and a change of settling time only between two that settle);
    none does (said once); a change that rounds to zero.
    """
    order = ["theorem1", *labels, "frozen_lqr"]
    names = {"theorem1": "Theorem 1", "frozen_lqr": "frozen LQR"} | {n: LABELS[n] for n in labels}
    settled = [n for n in order if math.isfinite(settling[n])]
    never = [n for n in order if n not in settled]
    if not settled:
        s = "* Without friction no design settles within the horizon."
    else:
        s = ("* Without friction the load settles at "
             + join(f"{quantity(settling[n], 's')} with {names[n]}" for n in settled)
             + (f"; it does not settle within the horizon with {join(names[n] for n in never)}"
                if never else "") + ".")
    rel = []
    for n in labels:
        pb = percent(bounds["theorem1"], bounds[n]) or "an undefined amount"
        a, b = settling["theorem1"], settling[n]
        if math.isfinite(a) and math.isfinite(b):
            what = f" and this settling time by {percent(a, b) or 'an undefined amount'}"
        elif math.isfinite(b):
            what = " and settles where Theorem 1 does not"
        elif math.isfinite(a):
            what = " and does not settle where Theorem 1 does"
        else:
            what = ""
        rel.append(f"{LABELS[n]} changes the bound by {pb}{what}")
    return s + (" Relative to Theorem 1, " + "; ".join(rel) + "." if rel else "")


def mrac_bullet(mrac_change):
    """The MRAC's relative change of the friction IAE per design (negative: lower).

    Cases: no design changes (every change prints as 0 %); otherwise signed per cent per
    design, an undefined change in words.
    """
    texts = {n: (percent(1.0, 1.0 + v) if math.isfinite(v) else None)
             for n, v in mrac_change.items()}
    if texts and all(t == "0 %" for t in texts.values()):
        return ("* The MRAC at the notebook's rate leaves the friction IAE of every design "
                "unchanged (below 0.05 %).")
    parts = [f"{t if t is not None else 'an undefined amount'} ({LABELS[n]})"
             for n, t in texts.items()]
    return ("* The MRAC at the notebook's rate changes the friction IAE by " + ", ".join(parts)
            + " (negative: lower with the MRAC).")


def best_mrac_bullet(gamma_best, iae_best, peak_best, iae_by_design, labels):
    """Theorem 1 with the MRAC at chapter 5's best rate against the scheduled gains alone.

    Cases: every, some or none of the scheduled gains beats it (a lower IAE as printed).
    """
    beat = [n for n in labels if number(iae_by_design[n]) != number(iae_best)
            and iae_by_design[n] < iae_best]
    s = (f"* Theorem 1 with the MRAC at its best rate of chapter 5's study ($\\gamma_s$ = "
         f"{number(gamma_best, 2)}) reaches a friction IAE of {quantity(iae_best, 'm s')} at a "
         f"peak current of {quantity(peak_best, 'A')}. ")
    if not beat:
        s += "No scheduled gain alone does better."
    else:
        who = "The scheduled gains" if len(beat) == len(labels) else "Of the scheduled gains,"
        s += (f"{who} alone, without any adaptation, do better: "
              + join(f"{quantity(iae_by_design[n], 'm s')} with {LABELS[n]}" for n in beat)
              + ".")
    return s + (" Chapter 9 compares them at equal peak current and with a sampled "
                "controller, encoders and a current-limited drive.")


def recommend(bounds, certified):
    """The design to put on the crane with the LQ layer alone, or ``None``.

    The chapter's criterion: a certified bound over the box; the lowest wins. A scheduled
    design whose bound prints as Theorem 1's does not beat it (Theorem 1 is the simpler
    gain), so Theorem 1 is chosen then.
    """
    best = best_of(bounds, {n: bool(certified.get(n)) for n in bounds})
    if (best not in (None, "theorem1") and certified.get("theorem1")
            and _same(bounds[best], bounds["theorem1"])):
        return "theorem1"
    return best


def recommendation(best, bounds, gap, cost_frozen_max, fastest, has_P, gain_peak,
                   gain_unit, mrac_change):
    """The closing paragraph: which design on the crane, and what the MRAC would cost.

    ``best`` from :func:`recommend` (``None``: no certified design, said so). ``has_P`` by
    scheduled design: a common ``P`` of eq. (15) on the grid. Cases: none certified; Theorem
    1 best (no scheduled design lowers the bound); a scheduled design whose fastest pole is
    faster than frozen LQR's (the current loop must be faster) or not; without a common ``P``
    another design that has one, with its price only where there is one (a faster pole, a
    larger gain, a worst actual cost above Theorem 1's); the MRAC changing the friction IAE
    little, lowering it or raising it.
    """
    if best is None:
        return ("**On the crane**: no design here is certified over the box, so none is "
                "recommended; the bounds and runs above are reported without a proof.")
    if best == "theorem1":
        s = (f"**On the crane**, with the LQ layer alone, we would put **{LABELS[best]}**: no "
             f"scheduled design has a lower certified bound ({_bound(bounds[best])}), and one "
             "constant gain is the simpler controller.")
    else:
        s = (f"**On the crane**, with the LQ layer alone, we would put **{LABELS[best]}**: the "
             f"lowest certified bound ({_bound(bounds[best])}; it {gap_phrase(gap[best])}) and "
             f"an actual cost at most {_bound(cost_frozen_max[best])}")
        fb, fl = fastest[best], fastest["frozen_lqr"]
        if fb >= fl or number(fb) == number(fl):  # both negative: no faster than frozen LQR
            s += (f"; its fastest pole ({quantity(fb, '1/s')}) is no faster than frozen LQR's "
                  f"({quantity(fl, '1/s')}).")
        else:
            s += (f"; its fastest pole ({quantity(fb, '1/s')}) is {number(fb / fl, 2)} times "
                  f"frozen LQR's ({quantity(fl, '1/s')}), so the motor's current loop must be "
                  "faster than that, to be checked first.")
        if not has_P.get(best, False):
            with_P = [n for n in has_P if has_P[n] and n != best]
            s += (" With the paper's MRAC on top it loses a certificate: no common $P$ of "
                  "eq. (15) was found for its $A_m(l)$, so Theorem 2 (chapter 4) does not carry "
                  "over and its MRAC runs on a pointwise $P(l)$ without a proof. ")
            if with_P:
                o = min(with_P, key=lambda n: bounds[n])
                prices = []
                if fastest[o] < fastest["frozen_lqr"] and number(fastest[o]) != number(
                        fastest["frozen_lqr"]):
                    prices.append("a fastest pole faster than frozen LQR's")
                if gain_peak[o] > gain_peak[best]:
                    prices.append(f"gain entries up to {quantity(gain_peak[o], gain_unit[o])}")
                if (cost_frozen_max[o] > cost_frozen_max["theorem1"]
                        and not _same(cost_frozen_max[o], cost_frozen_max["theorem1"])):
                    prices.append(f"a worst frozen actual cost ({_bound(cost_frozen_max[o])}) "
                                  f"above Theorem 1's ({_bound(cost_frozen_max['theorem1'])})")
                head = (f"{LABELS[o]} keeps a common $P$ on the grid (bound "
                        f"{_bound(bounds[o])}, fastest pole {quantity(fastest[o], '1/s')})")
                if _same(bounds[o], bounds["theorem1"]):
                    s += (head + ", but its bound is Theorem 1's: with the MRAC, Theorem 1's "
                          "constant gain does as well and is the simpler choice.")
                else:
                    s += (head + ": the choice if the MRAC is kept"
                          + (f", at the price of {join(prices)}." if prices else
                             ", at the price of a higher bound only."))
            else:
                s += ("No scheduled design here keeps a common $P$: with the MRAC, Theorem 1's "
                      "gain is the only one with both certificates.")
        else:
            s += " Its $A_m(l)$ has a common $P$ of eq. (15) on the grid, so the MRAC keeps it."
    finite = {n: v for n, v in mrac_change.items() if math.isfinite(v)}
    if not finite:
        return s + " The MRAC's effect on the friction IAE is undefined here."
    low = min(finite, key=finite.get)
    largest = max(abs(v) for v in finite.values())
    if largest < LITTLE_CHANGE:
        s += (f" At the notebook's rate the MRAC changes the friction IAE by at most "
              f"{number(100 * largest, 2)} %, so, there, the certificate it would lose buys "
              "little.")
    elif finite[low] <= -LITTLE_CHANGE:
        s += (f" At the notebook's rate the MRAC lowers the friction IAE by up to "
              f"{number(-100 * finite[low], 2)} % ({LABELS[low]}): what it buys there must be "
              "weighed against the certificate it would lose.")
    else:
        high = max(finite, key=finite.get)
        s += (f" At the notebook's rate the MRAC raises the friction IAE (by up to "
              f"{number(100 * finite[high], 2)} %, {LABELS[high]}): it buys nothing there.")
    return s


def reading_paragraph(gap, gap_cost, rate_columns):
    """The "Reading" paragraph: what scheduling K and X closes, and the bound against the box.

    ``gap``/``gap_cost`` by scheduled design; ``rate_columns`` scheduled design -> ``(bound at
    |l'| box x 0, bound at the full box, zero_width)``. Cases: both designs present and the
    common Lyapunov function the main cost (X(l) closes more than twice the gain alone) or
    not; a gap undefined; a bound unchanged as the box grows, or a box of zero width.
    """
    parts = ["**Reading.**"]
    if "scheduled_common" in gap and "scheduled_pdlf" in gap:
        gc, gp = gap["scheduled_common"], gap["scheduled_pdlf"]
        text = (f"Scheduling the gain with one Lyapunov matrix ({LABELS['scheduled_common']}) "
                f"{gap_in_both(gc, gap_cost['scheduled_common'])}; scheduling $X(l)$ too "
                f"({LABELS['scheduled_pdlf']}) {gap_in_both(gp, gap_cost['scheduled_pdlf'])}.")
        if math.isfinite(gc) and math.isfinite(gp) and gp > 2 * max(gc, 0.0) and gp > 0.005:
            text += (" The common Lyapunov function, more than the constant gain, is what the "
                     "bound pays for here.")
        parts.append(text)
    for n, (at_zero, full, zero_width) in rate_columns.items():
        parts.append(rate_box_sentence(LABELS[n], at_zero, full, zero_width))
    parts.append(
        "No design reaches frozen LQR, in the bound or in the actual cost, and none can: at a "
        "frozen point no gain beats the Riccati cost. Frozen LQR itself carries no proof while "
        "$l$ moves; each certified design carries one over the box (29).")
    return " ".join(p for p in parts if p)


def rate_box_sentence(label, at_zero, full, zero_width):
    """How a design's bound moves as the |l'| box grows from zero to its full size.

    Cases: a box of zero width (nothing to grow); a bound not solved (undefined); unchanged
    as printed; otherwise "rises from A to B (+77 %)".
    """
    if zero_width:
        return (f"The $|\\dot l|$ box has zero width here, so the bound of {label} cannot "
                f"depend on it ({_bound(full)}).")
    if not (math.isfinite(at_zero) and math.isfinite(full)):
        return (f"The bound of {label} against the $|\\dot l|$ box is not known: a solve of "
                "{numref}`tbl-nb08-rates` failed.")
    if _same(at_zero, full):
        return (f"The bound of {label} stays at {_bound(full)} as the $|\\dot l|$ box grows "
                "from 0 to its full size ({numref}`tbl-nb08-rates`).")
    return (change(f"The bound of {label}", at_zero, full, digits=BOUND_DIGITS)
            + " as the $|\\dot l|$ box grows from 0 to its full size ({numref}`tbl-nb08-rates`).")


def dense_grid_sentence(slowest, certified, n_grid, ld_zero_width):
    """Which certified designs have every frozen pole of the grid in the left half-plane.

    Cases: all; some (named, with the reason a frozen point with l' != 0 is outside what a
    parameter-dependent certificate covers); none; no certified design.
    """
    cert = [n for n in slowest if certified.get(n)]
    if not cert:
        return "No design is certified, so none is checked on the grid."
    stable = [n for n in cert if slowest[n] < 0]
    if len(stable) == len(cert):
        return (f"Every certified design is stable at every one of the {n_grid} frozen points of "
                "the grid.")
    unstable = [n for n in cert if n not in stable]
    s = (f"{count_phrase(len(stable), len(cert), 'certified designs').capitalize()} "
         f"{'is' if len(stable) == 1 else 'are'} stable at every frozen point of the grid; "
         + join(f"for {LABELS[n]} {pole_phrase(slowest[n])}" for n in unstable) + ". ")
    if any(n == "scheduled_pdlf" for n in unstable) and not ld_zero_width:
        s += ("That does not contradict its certificate: with $X(l)$ the Lyapunov function "
              "changes with $l$, and its proof holds for $l$ moving at the rate $\\dot l$ of the "
              "point, not for a frozen point with $\\dot l\\ne0$.")
    else:
        s += "A certified design unstable at a frozen point of its box is a wrong certificate."
    return s


def ltv_sentence(max_rise):
    """Whether each design's Lyapunov function increased along the time-varying run.

    ``max_rise`` by design: the largest rise of ``V`` over one output step relative to
    ``V(0)``. Cases: none rises (beyond 10⁻⁹ of ``V(0)``, integration error); some rise.
    """
    rising = [n for n, v in max_rise.items() if v > 1e-9]
    if not rising:
        return "Along the time-varying run each design's Lyapunov function never increases."
    return ("Along the time-varying run the Lyapunov function increases for "
            + join(f"{LABELS[n]} (by up to {number(max_rise[n], 2)} of its initial value)"
                   for n in rising) + ".")


# --- The chapter's computation (the notebook's visible calls) ---------------------------------

#: Nodes of the ``K(l)`` tables the simulator interpolates.
N_TABLE = 129
#: Points per axis of the dense grid of frozen ``(l, l', l'')`` (12³ points).
N_GRID = 12
#: Longest horizon [s] of the actual LQ cost along the rope sweep; a run asks for at most its
#: ``t_final`` (:func:`cost_horizon`). The cost after it is bounded and reported.
T_COST_MAX = 25.0
#: Longest horizon [s] of the time-varying run whose Lyapunov function is checked.
T_LTV_MAX = 15.0
#: Scalings of the ``l'`` and ``l''`` bounds of the rate-box study (the ``l`` range kept).
RATE_SCALES = ((1.0, 1.0), (0.5, 1.0), (0.0, 1.0), (1.0, 0.0), (0.0, 0.0))
#: Every design of the chapter, in the order of its tables.
BASE_DESIGNS = ("theorem1", "theorem1_mrac_printed", "theorem1_mrac_best")


def validate(**parameters):
    """Chapter 8's parameters checked at once, before any solve (``ValueError`` names the one).

    :func:`jibcrane_core.book.chapter.chapter_setup`'s rules, then a non-zero step ``r``, a
    horizon ``t_final`` on the 1 ms grid of the runs' output and an ``l`` range that spans (a
    frozen ``l`` has nothing to schedule). Returns ``(checked, params, box, Q_diag, R)``.
    """
    checked, params, box = chapter_setup(**parameters)
    q, R = lq.validate_weights(checked["Q_diag"], checked["R"])
    check_reference_step("r", checked["r"])
    t_final = checked["t_final"]
    if abs(round(t_final / 1e-3) * 1e-3 - t_final) > 1e-9 * t_final:
        raise ValueError(f"t_final must be a multiple of 1 ms, got {t_final}")
    if box.l_bounds[1] == box.l_bounds[0]:
        raise ValueError("l_bounds must span a range (a frozen l has nothing to schedule)")
    return checked, params, box, q, R


def design_names(schedules):
    """The names :func:`jibcrane_core.book.designs.build_controllers` builds for the chapter."""
    return (*BASE_DESIGNS, *[f"scheduled_{d}" for d in schedules], "frozen_lqr")


def cost_horizon(t_final):
    """Horizons ``(T_cost, T_ltv)`` [s] of the swept-``l`` cost and run: the chapter's horizon
    ``t_final``, at most :data:`T_COST_MAX` and :data:`T_LTV_MAX`."""
    return min(T_COST_MAX, float(t_final)), min(T_LTV_MAX, float(t_final))


@dataclass
class Costs:
    """Bounds, certificates, actual LQ costs and frozen poles of every LQ design (by name)."""

    names: list
    scheduled: list
    gain_of_l: dict
    bounds: dict
    certified: dict
    how: dict
    X11_of: dict
    gap: dict
    margins: dict
    interval: dict
    l: np.ndarray
    K_lqr: np.ndarray
    J_lqr: np.ndarray
    lqr_limit: float
    cost_frozen: dict
    cost_ltv: dict
    cost_tail: dict
    cost_max: dict
    cost_over_lqr: dict
    bound_over_cost: dict
    gap_cost: dict
    cost_ok: bool
    gain_peak: dict
    t_cost: float
    not_solved: dict = field(default_factory=dict)
    poles: dict = field(default_factory=dict)
    slowest: dict = field(default_factory=dict)
    fastest: dict = field(default_factory=dict)
    n_grid: int = 0


def actual_costs(params, box, Q_diag, R, controllers, record, t_cost):
    """Each design's bound beside its actual LQ cost, in the bound's units (eq. (4), ``x~(0) ~ N(0, I)``).

    Frozen: ``trace P`` of the frozen loop at each length of ``record.frozen_lqr``
    (:func:`~jibcrane_core.mathematics.closed_loop.frozen_lq_cost`); swept: ``E[J]`` on
    ``[0, t_cost]`` along the rope sweep at the box's limits
    (:func:`~jibcrane_core.mathematics.closed_loop.ltv_lq_cost`), plus a bound of the cost after
    it (``trace Phi^T X11(l_T)^-1 Phi`` for a certified design, the frozen Riccati cost-to-go
    for frozen LQR).
    """
    th1 = record.theorem1
    res = {d: v for d, v in record.scheduled.items() if not isinstance(v, str)}
    sched = [f"scheduled_{d}" for d in res]
    names = ["frozen_lqr", "theorem1", *sched]
    fn = {n: controllers[n].gain_of_l for n in names}
    l, K_lqr, J_lqr = (record.frozen_lqr[k] for k in ("l", "K", "J"))
    lqr_limit = float(J_lqr.max())
    bounds = {"frozen_lqr": lqr_limit, "theorem1": th1.cost_bound} | {
        f"scheduled_{d}": r_.cost_bound for d, r_ in res.items()}
    certified = {n: controllers[n].certified for n in names}
    X11_of = {"theorem1": lambda _l: th1.X11} | {f"scheduled_{d}": r_.X11_at
                                                  for d, r_ in res.items()}
    cost_frozen = {n: np.array([cl.frozen_lq_cost(params, (x, 0.0, 0.0), fn[n](x), Q_diag, R)
                                for x in l]) for n in names}
    cost_ltv, cost_tail = {}, {}
    for n in names:
        J_T, Phi_T, l_T = cl.ltv_lq_cost(params, fn[n], box, Q_diag, R, t_cost)
        P_T = (np.linalg.inv(X11_of[n](l_T)) if n in X11_of
               else lq.frozen_lqr(params, (l_T, 0.0, 0.0), Q_diag, R)[1])
        cost_ltv[n], cost_tail[n] = J_T, float(np.trace(Phi_T.T @ P_T @ Phi_T))
    worst = {n: float(cost_frozen[n].max()) for n in names}
    cost_max = {n: max(worst[n], cost_ltv[n] + cost_tail[n]) for n in names}
    gains = {n: np.abs(np.stack([fn[n](x) for x in l])) for n in names}
    return Costs(
        names=names, scheduled=sched, gain_of_l=fn, bounds=bounds, certified=certified,
        how={n: controllers[n].how for n in names}, X11_of=X11_of,
        gap={n: sc.gap_closed(b, th1.cost_bound, lqr_limit) for n, b in bounds.items()},
        margins={"theorem1": th1.info.worst_margin} | {
            f"scheduled_{d}": r_.info.worst_margin for d, r_ in res.items()},
        interval={f"scheduled_{d}": min(v for k, v in r_.info.margins.items()
                                        if k.startswith("interval")) for d, r_ in res.items()},
        l=l, K_lqr=K_lqr, J_lqr=J_lqr, lqr_limit=lqr_limit, cost_frozen=cost_frozen,
        cost_ltv=cost_ltv, cost_tail=cost_tail, cost_max=cost_max,
        cost_over_lqr={n: float(np.max(cost_frozen[n] / J_lqr)) for n in names},
        bound_over_cost={n: bounds[n] / cost_max[n] if certified[n] else math.nan
                         for n in names},
        gap_cost={n: sc.gap_closed(worst[n], worst["theorem1"], lqr_limit) for n in names},
        cost_ok=all(cost_max[n] <= bounds[n] for n in names if certified[n]),
        gain_peak={n: (float(g.max()), int(np.unravel_index(np.argmax(g), g.shape)[1]))
                   for n, g in gains.items()},
        t_cost=float(t_cost),
        not_solved={d: v for d, v in record.scheduled.items() if isinstance(v, str)})


def frozen_grid(params, box, costs, n=N_GRID):
    """Frozen closed-loop poles of every design on the ``n``³ grid of the box, into ``costs``.

    One stacked call per design (:func:`~jibcrane_core.mathematics.closed_loop.frozen_poles_on_grid`);
    fills ``costs.poles``, ``slowest`` and ``fastest`` (largest and least real part [1/s]) and
    ``n_grid``. Returns the slowest real part by design.
    """
    grid = box.grid(n)
    for name in costs.names:
        P = cl.frozen_poles_on_grid(params, costs.gain_of_l[name], grid)[0]
        costs.poles[name] = P
        costs.slowest[name], costs.fastest[name] = float(P.real.max()), float(P.real.min())
    costs.n_grid = len(grid)
    return dict(costs.slowest)


def lyapunov_along_sweep(params, box, costs, t_ltv, n_out=600):
    """Each certified design's own Lyapunov function along the time-varying run of the box.

    ``V = x~^T X11(l)^-1 x~`` on :func:`~jibcrane_core.mathematics.closed_loop.ltv_closed_loop_response`
    from :data:`~jibcrane_core.mathematics.closed_loop.LTV_INITIAL_STATE` on ``[0, t_ltv]``.
    Returns design -> ``{"t", "V", "xi", "V_end_over_V0", "max_rise_of_V"}`` (the largest
    rise of ``V`` over one output step, relative to ``V(0)``).
    """
    out = {}
    for n in ["theorem1", *costs.scheduled]:
        t, x = cl.ltv_closed_loop_response(params, costs.gain_of_l[n], box,
                                           cl.LTV_INITIAL_STATE, t_ltv, n_out=n_out)
        l_t = cl.rope_sweep_profile(box, t)[0]
        V = np.array([v @ np.linalg.solve(costs.X11_of[n](ll), v) for v, ll in zip(x, l_t)])
        out[n] = {"t": t, "V": V, "xi": x[:, 0], "V_end_over_V0": float(V[-1] / V[0]),
                  "max_rise_of_V": float(max(np.diff(V).max(initial=0.0), 0.0) / V[0])}
    return out


def toward_lqr_by_design(costs, K_theorem1):
    """Per scheduled design :func:`~jibcrane_core.mathematics.scheduled.toward_lqr` over the
    frozen LQR lengths: design -> ``(fraction of the way, distance ratio)`` (5,) each."""
    return {n: sc.toward_lqr(np.stack([costs.gain_of_l[n](x) for x in costs.l]), K_theorem1,
                             costs.K_lqr) for n in costs.scheduled}


def rate_box_bounds(params, box, Q_diag, R, schedules, scales=RATE_SCALES):
    """Bounds of Theorem 1 and each scheduled design with the ``l'``, ``l''`` bounds scaled.

    Returns ``(rows, notes)``: rows keyed ``"l' x s1, l'' x s2"`` -> ``{"Theorem 1": bound,
    DESIGN_LABELS[d]: bound}`` (NaN: not solved, never a proof of infeasibility) and the
    notes of solves that failed or fell back to Theorem 1's point.
    """
    rows, notes = {}, []
    for s_ld, s_ldd in scales:
        sub = UncertaintyBox(box.l_bounds, tuple(s_ld * np.array(box.ld_bounds)),
                             tuple(s_ldd * np.array(box.ldd_bounds)))
        try:
            t1 = theorem1.robust_lq_gain(params, sub, Q_diag, R)
            row = {"Theorem 1": t1.cost_bound}
        except LMISolverError as exc:  # reported, never hidden
            t1, row = None, {"Theorem 1": math.nan}
            notes.append(f"Theorem 1 not solved for ({s_ld}, {s_ldd}): {exc.status}")
        for d in schedules:
            try:
                r_sub = sc.scheduled_lq_gain(params, sub, Q_diag, R, d, theorem1=t1)
                row[sc.DESIGN_LABELS[d]] = r_sub.cost_bound
                if r_sub.info.step == "theorem1 fallback":
                    notes.append(f"({s_ld}, {s_ldd}) {d}: Theorem 1's point, not improved")
            except LMISolverError as exc:  # reported, never hidden
                row[sc.DESIGN_LABELS[d]] = math.nan
                notes.append(f"not solved ({s_ld}, {s_ldd}) {d}: {exc.status} "
                             "(not a proof of infeasibility)")
        rows[f"l' x {s_ld:g}, l'' x {s_ldd:g}"] = row
    return rows, notes


@dataclass
class Steps:
    """Chapter 5's step for each LQ design: no friction, stick-slip, stick-slip + MRAC."""

    runs: dict
    status: dict
    metrics: dict
    h_used: dict
    mrac_change: dict
    common_P: dict
    scan: dict
    profile: object


def step_runs(params, box, controllers, record, costs, r, t_final, gamma_s, sigma):
    """Chapter 5's step while the rope is lowered, three runs per design (module notes).

    A scheduled gain's MRAC runs on a pointwise ``P(l)`` (:func:`jibcrane_core.book.designs.with_pointwise_mrac`);
    ``common_P`` says per scheduled design whether a common ``P`` of eq. (15) was found on a
    grid (:func:`~jibcrane_core.mathematics.scheduled.scheduled_lyapunov_P`). ``mrac_change``:
    chapter 5's ratio of the friction IAE with and without the MRAC, minus 1.
    """
    profile = book_designs.comparison_profile(box)
    common_P = {}
    for d, r_ in record.scheduled.items():
        if isinstance(r_, str):
            continue
        try:
            common_P[d] = "found (grid margin {:.2g})".format(
                sc.scheduled_lyapunov_P(params, r_.K, box.l_bounds)[1]["grid_margin"])
        except LMICertificationError as exc:
            common_P[d] = f"not found (Clarabel status {exc.status}, not a certificate)"
    runs, status, met, h_used = {}, {}, {}, {}
    for n in costs.names:
        c = controllers[n]
        c_mrac = (controllers["theorem1_mrac_printed"] if n == "theorem1"
                  else book_designs.with_pointwise_mrac(params, c, gamma_s, sigma))
        b = sim.simulate_batch(params, [
            c.scenario(r, "none", profile), c.scenario(r, "stick-slip", profile),
            c_mrac.scenario(r, "stick-slip", profile)], t_final, dt_out=DT_OUT, box=box)
        # error-controlled integration: its step follows each design's fastest pole
        h_used[n] = float(t_final / np.mean(b.info["n_steps"]))
        m = b.metrics()
        runs[n], status[n] = b, b.status_names
        met[n] = [{k: float(v[i]) for k, v in m.items()} for i in range(3)]
    mrac_change = {n: float(sim.claim_ratios(m[1], m[2])[0]) - 1 for n, m in met.items()}
    return Steps(runs, status, met, h_used, mrac_change, common_P, record.mrac_scan, profile)


# --- Tables, figures, glue and the results record ----------------------------------------------

def _plain(x, decimals):
    """``x`` rounded for a table cell without a negative zero (NaN kept: "–")."""
    x = float(x)
    return round(x, decimals) + 0.0 if math.isfinite(x) else x


def bounds_table(costs):
    """Table 8.1: bounds beside the actual LQ costs, and the gaps closed (per cent)."""
    c = costs
    rows = {LABELS[n]: {
        r"bound $\operatorname{trace}Z$": _plain(c.bounds[n], 0) if c.certified[n] else math.nan,
        "actual cost, frozen $l$ (least–largest)":
            f"{number(c.cost_frozen[n].min(), 4)}–{number(c.cost_frozen[n].max(), 4)}",
        "actual cost, $l$ swept": _plain(c.cost_ltv[n], 0),
        "bound / largest actual cost": _plain(c.bound_over_cost[n], 2),
        "actual / frozen LQR cost, worst $l$": _plain(c.cost_over_lqr[n], 2),
        "gap closed, bound [%]": _plain(100 * c.gap[n], 0) if c.certified[n] else math.nan,
        "gap closed, actual cost [%]": _plain(100 * c.gap_cost[n], 0),
        "certified": "yes" if c.certified[n] else "no (frozen only)",
    } for n in c.bounds} | {LABELS[f"scheduled_{d}"]: {"certified": why}
                            for d, why in c.not_solved.items()}
    frame = pd.DataFrame(rows).T
    frame.index.name = "design"
    return book_table(
        frame, "Bounds and actual LQ costs, in the bound's units (expected cost for "
        r"$\tilde x(0)\sim N(0,I)$). The frozen LQR row holds the frozen Riccati costs; it has "
        "no bound while $l$ moves.", "tbl-nb08-bounds",
        {r"bound $\operatorname{trace}Z$": "{:.0f}", "actual cost, $l$ swept": "{:.0f}",
         "bound / largest actual cost": "{:.2f}", "actual / frozen LQR cost, worst $l$": "{:.2f}",
         "gap closed, bound [%]": "{:.0f}", "gap closed, actual cost [%]": "{:.0f}"})


def poles_table(costs):
    """Table 8.2: frozen poles on the grid, the largest gain entry, how each was obtained."""
    c = costs
    rows = {LABELS[n]: {
        "slowest frozen pole [1/s]": number(c.slowest[n], 3),
        "fastest frozen pole [1/s]": number(c.fastest[n], 3),
        "largest gain entry over $l$": f"{quantity(c.gain_peak[n][0], GAIN_UNITS[c.gain_peak[n][1]])}"
                                       f" ({GAIN_TEX[c.gain_peak[n][1]]})",
        "obtained by": c.how[n]} for n in c.bounds} | {
        LABELS[f"scheduled_{d}"]: {"obtained by": why} for d, why in c.not_solved.items()}
    frame = pd.DataFrame(rows).T
    frame.index.name = "design"
    return book_table(frame, "Frozen closed-loop poles on the grid of the box, the largest gain "
                      "entry and how each design was obtained.", "tbl-nb08-poles")


#: Words for a fraction f of the way to LQR: f < 0, f < 0.9, f <= 1.1, beyond.
WAYS = ("moves away from LQR", "goes part of the way", "goes about all the way",
        "goes beyond LQR")


def toward_lqr_table(toward):
    """Table 8.3: per gain entry, the fraction of the way to LQR and the distance ratio."""
    frame = pd.DataFrame(
        {(LABELS[n], col): vals for n, (frac, dist) in toward.items()
         for col, vals in (("fraction of the way to LQR", frac),
                           ("distance to LQR / Theorem 1's", dist))},
        index=pd.Index([f"{g} [{u}]" for g, u in zip(GAIN_TEX, GAIN_UNITS)], name="gain entry"))
    return book_table(
        frame.map(lambda v: _plain(v, 2)),
        "How far each scheduled gain entry moves from Theorem 1's constant gain toward the "
        "frozen LQR gain over the rope range: the fraction of the way (0 at Theorem 1, 1 at LQR) "
        "and the RMS distance to LQR relative to Theorem 1's.", "tbl-nb08-toward-lqr", "{:.2f}")


def toward_lqr_lines(toward):
    """One bullet per scheduled design: which gain entries go how far toward LQR."""
    lines = []
    for n, (frac, dist) in toward.items():
        way = [WAYS[int(np.searchsorted([0.0, 0.9], f, side="right")) if f <= 1.1 else 3]
               for f in frac]
        groups = {w: [f"{GAIN_TEX[j]} ({number(frac[j], 2)})" for j in range(5) if way[j] == w]
                  for w in WAYS}
        parts = [f"{w} in {join(e)}" for w, e in groups.items() if e]
        lines.append(f"* **{LABELS[n]}** " + "; ".join(parts) + ". It ends closer to the LQR "
                     f"gain than Theorem 1 in {int((dist < 1).sum())} of the 5 entries.")
    return "Per gain entry (fractions in brackets):\n\n" + "\n".join(lines)


def rate_table(rows, schedules, lqr_limit):
    """Table 8.4: the bounds with the ``l'``, ``l''`` bounds scaled."""
    frame = pd.DataFrame(rows).T.rename(columns={sc.DESIGN_LABELS[d]: LABELS[f"scheduled_{d}"]
                                                 for d in schedules})
    frame["frozen LQR limit"] = lqr_limit
    frame = frame.map(lambda v: _plain(v, 0))
    frame.index = pd.MultiIndex.from_tuples(RATE_SCALES[:len(frame)],
                                            names=[r"$\dot l$ bounds ×", r"$\ddot l$ bounds ×"])
    return book_table(frame, "Bounds $\\operatorname{trace}Z$ with the bounds of $\\dot l$ and "
                      "$\\ddot l$ scaled (the $l$ range kept).", "tbl-nb08-rates", "{:.0f}",
                      index_format="{:g}")


def steps_table(steps, t_final):
    """Table 8.5: settling (a run still outside the band: "not settled in N s"), IAE, change."""
    unsettled = f"not settled in {number(t_final)} s"

    def settle(v):
        return _plain(v, 2) if math.isfinite(v) else unsettled

    rows = {LABELS[n]: {
        "settling, no friction [s]": settle(m[0]["settling_time"]),
        "IAE, no friction [m s]": _plain(m[0]["iae"], 2),
        "settling, friction [s]": settle(m[1]["settling_time"]),
        "IAE, friction [m s]": _plain(m[1]["iae"], 2),
        "IAE, friction + MRAC [m s]": _plain(m[2]["iae"], 2),
        "change of IAE by the MRAC [%]": _plain(100 * steps.mrac_change[n], 1),
        "peak current, friction [A]": _plain(m[1]["peak_u"], 2),
    } for n, m in steps.metrics.items()}
    best, gb = steps.scan["best_metrics"], steps.scan["gamma_best"]
    if best is not None:
        lq_th1 = steps.metrics["theorem1"][1]
        rows[f"Theorem 1 + MRAC, $\\gamma_s$ = {number(gb, 2)}"] = {
            "settling, friction [s]": settle(best["settling_time"]),
            "IAE, friction + MRAC [m s]": _plain(best["iae"], 2),
            "change of IAE by the MRAC [%]": _plain(100 * (best["iae"] / lq_th1["iae"] - 1), 1),
            "peak current, friction [A]": _plain(best["peak_u"], 2)}
    frame = pd.DataFrame(rows).T
    frame.index.name = "design"
    return book_table(
        frame, "Step of the load position while the rope is lowered: settling time (2 % band), "
        "IAE, the MRAC's change of the friction IAE (at the notebook's $\\gamma_s$, and for "
        "Theorem 1 at chapter 5's best rate) and the peak motor current.", "tbl-nb08-steps",
        {c: "{:.2f}" for c in frame.columns} | {"change of IAE by the MRAC [%]": "{:+.1f}"})


def ltv_figure(ltv):
    """Fig. 8.1: each design's Lyapunov function and the trolley along the time-varying run."""
    fig, ax = column_figure(1, 2, height=2.6)
    for n, v in ltv.items():
        ax[0].semilogy(v["t"], v["V"] / v["V"][0], label=LABELS[n], color=COLOURS[n])
        ax[1].plot(v["t"], v["xi"], label=LABELS[n], color=COLOURS[n])
    ax[0].set(xlabel="time $t$ [s]", ylabel="$V(t)/V(0)$ [–]")
    ax[1].set(xlabel="time $t$ [s]", ylabel=r"trolley position $\xi$ [m]")
    ax[0].legend(fontsize=9, loc="lower left")
    for a in ax:
        a.grid(alpha=0.3)
    return fig


#: A design whose gain leaves the range of the others by more than this factor of their span
#: is drawn clipped in the gains figure (its size is in the table of poles and gains).
OFF_SCALE = 3.0


def gains_figure(costs, toward):
    """Fig. 8.2: the gain entries against ``l`` on the scale of frozen LQR and Theorem 1, and
    each scheduled design's distance to LQR relative to Theorem 1's (the last panel).

    A design whose entry spans more than :data:`OFF_SCALE` times the range of frozen LQR and
    Theorem 1 is clipped at the panel's edges (dashed), so the others keep their scale.
    """
    fig, axes = column_figure(3, 2, height=7.4)
    K = {n: np.stack([costs.gain_of_l[n](x) for x in costs.l]) for n in costs.names}
    for j, a in enumerate(axes.ravel()[:5]):
        ref = np.concatenate([K["frozen_lqr"][:, j], K["theorem1"][:, j]])
        lo, hi = ref.min(), ref.max()
        span = max(hi - lo, 1e-12 * max(abs(hi), 1.0))
        keep = [n for n in costs.names
                if np.ptp(np.append(K[n][:, j], (lo, hi))) <= OFF_SCALE * span]
        shown = np.concatenate([K[n][:, j] for n in keep])
        pad = 0.08 * max(np.ptp(shown), span)
        for n in costs.names:
            a.plot(costs.l, K[n][:, j], color=COLOURS[n], label=LABELS[n],
                   ls="-" if n in keep else "--")
        a.set_ylim(shown.min() - pad, shown.max() + pad)
        a.set(xlabel="rope length $l$ [m]", ylabel=f"{GAIN_TEX[j]} [{GAIN_UNITS[j]}]")
        a.grid(alpha=0.3)
    bar = axes.ravel()[5]
    width = 0.8 / max(len(toward), 1)
    for i, (n, (_, dist)) in enumerate(toward.items()):
        bar.bar(np.arange(5) + (i - (len(toward) - 1) / 2) * width, dist, width,
                color=COLOURS[n], label=LABELS[n])
    bar.axhline(1.0, color="k", lw=0.8)
    bar.set_xticks(range(5), GAIN_TEX)
    bar.set(yscale="log", ylabel="distance to LQR / Theorem 1's [–]")
    bar.grid(alpha=0.3, axis="y")
    fig.legend(*axes[0, 0].get_legend_handles_labels(), loc="lower center", ncol=2,
               fontsize=9, bbox_to_anchor=(0.5, -0.05))
    return fig


def steps_figure(steps, r):
    """Fig. 8.3: the load position after the step, without and with friction, LQ only."""
    fig, ax = column_figure(1, 2, height=2.8, sharey=True)
    for n, b in steps.runs.items():
        for k in (0, 1):
            ax[k].plot(b.t, b.x_p[k], label=LABELS[n], color=COLOURS[n])
    for a, title in zip(ax, ("no friction", "stick-slip friction")):
        a.axhline(r, color="k", lw=0.6)
        a.set(xlabel="time $t$ [s]", title=title)
        a.title.set_fontsize(10)
        a.grid(alpha=0.3)
    ax[0].set_ylabel("load position $x_p$ [m]")
    ax[1].legend(fontsize=8, loc="lower right")
    return fig


def costs_text(costs):
    """The paragraph after the table of bounds (:func:`costs_paragraph` on ``costs``)."""
    c = costs
    return costs_paragraph(c.scheduled, c.bounds, c.certified, c.cost_max, c.bound_over_cost,
                           c.cost_over_lqr, c.gap, c.gap_cost,
                           {n: float(v.max()) for n, v in c.cost_frozen.items()}, c.cost_ltv,
                           c.bounds["theorem1"] / c.lqr_limit)


def checks_text(costs, ltv, box):
    """The dense-grid and time-varying verdicts, as two sentences: ``(dense_grid, ltv)``."""
    return (dense_grid_sentence(costs.slowest, costs.certified, costs.n_grid,
                                box.ld_bounds[0] == box.ld_bounds[1]),
            ltv_sentence({n: v["max_rise_of_V"] for n, v in ltv.items()}))


def runs_text(costs, steps):
    """The bullets of the friction runs and the recommendation: ``(bullets, choice, best)``."""
    c, s = costs, steps
    sched, th1 = c.scheduled, c.bounds["theorem1"]
    worst = {n: float(v.max()) for n, v in c.cost_frozen.items()}
    iae = {n: m[1]["iae"] for n, m in s.metrics.items()}
    peak = {n: m[1]["peak_u"] for n, m in s.metrics.items()}
    gain_peak = {n: v[0] for n, v in c.gain_peak.items()}
    gain_unit = {n: GAIN_UNITS[v[1]] for n, v in c.gain_peak.items()}
    best = recommend({n: c.bounds[n] for n in ["theorem1", *sched]}, c.certified)
    lines = [design_bullet(n, th1, c.lqr_limit, c.bounds[n], c.gap[n], worst[n],
                           worst["theorem1"], c.slowest, c.fastest, gain_peak[n],
                           gain_unit[n], iae, peak) for n in sched]
    lines.append(settling_bullet(sched, {n: m[0]["settling_time"]
                                         for n, m in s.metrics.items()}, c.bounds))
    lines.append(mrac_bullet(s.mrac_change))
    if s.scan["best_metrics"] is not None:
        lines.append(best_mrac_bullet(s.scan["gamma_best"], s.scan["best_metrics"]["iae"],
                                      s.scan["best_metrics"]["peak_u"], iae, sched))
    not_ok = {n: st for n, st in s.status.items() if st != ["ok"] * 3}
    if not_ok:  # reported, never asserted
        lines.append("* Runs that did not end normally: " + "; ".join(
            f"{LABELS[n]} {', '.join(st)}" for n, st in not_ok.items()) + ".")
    has_P = {n: s.common_P.get(n[len("scheduled_"):], "").startswith("found") for n in sched}
    choice = recommendation(best, c.bounds, c.gap, worst, c.fastest, has_P, gain_peak,
                            gain_unit, s.mrac_change)
    return "\n".join(lines), choice, best


def reading_text(costs, rates, box, schedules):
    """The "Reading" paragraph (:func:`reading_paragraph`) from the gaps and the rate boxes."""
    ld_zero = box.ld_bounds[0] == box.ld_bounds[1]
    rate_columns = {f"scheduled_{d}": (rates["l' x 0, l'' x 1"][sc.DESIGN_LABELS[d]],
                                       rates["l' x 1, l'' x 1"][sc.DESIGN_LABELS[d]], ld_zero)
                    for d in schedules if f"scheduled_{d}" in costs.scheduled}
    return reading_paragraph({n: costs.gap[n] for n in costs.scheduled},
                             {n: costs.gap_cost[n] for n in costs.scheduled}, rate_columns)


def certificates(record):
    """Each scheduled design's bound and certificate in words: the smallest margin of its LMIs
    re-evaluated with numpy at the returned point (positive: met) and of its intervals."""
    out = {}
    for d, r_ in record.scheduled.items():
        if isinstance(r_, str):
            out[sc.DESIGN_LABELS[d]] = r_
            continue
        interval = min(v for k, v in r_.info.margins.items() if k.startswith("interval"))
        out[sc.DESIGN_LABELS[d]] = {"bound trace Z": number(r_.cost_bound, 5),
                                    "smallest LMI margin": number(r_.info.worst_margin, 2),
                                    "smallest interval margin": number(interval, 2)}
    return out


def scheduling_verdict(iae_by_design, iae_best, labels):
    """The introduction's verdict: whether the scheduled gains alone beat the best MRAC run."""
    beat = [n for n in labels if iae_by_design[n] < iae_best]
    return ("scheduled gains alone beat the best MRAC run" if beat and len(beat) == len(labels)
            else "some scheduled gains alone beat the best MRAC run" if beat
            else "no scheduled gain alone beats the best MRAC run")


def glue_numbers(costs, ltv, steps, rates, schedules):
    """The values the chapter's text and the introduction glue, by glue name."""
    c, s = costs, steps
    out = {}
    for n in c.bounds:
        k = n.replace("_", "-")
        out |= {f"nb08-bound-{k}": float(c.bounds[n]), f"nb08-gap-{k}": 100 * c.gap[n],
                f"nb08-gap-cost-{k}": 100 * c.gap_cost[n], f"nb08-slowest-{k}": c.slowest[n],
                f"nb08-fastest-{k}": c.fastest[n],
                f"nb08-cost-frozen-max-{k}": float(c.cost_frozen[n].max()),
                f"nb08-cost-ltv-{k}": c.cost_ltv[n], f"nb08-cost-over-lqr-{k}": c.cost_over_lqr[n],
                f"nb08-max-gain-{k}": c.gain_peak[n][0],
                f"nb08-max-gain-unit-{k}": GAIN_UNITS[c.gain_peak[n][1]],
                f"nb08-iae-friction-{k}": s.metrics[n][1]["iae"],
                f"nb08-peak-u-{k}": s.metrics[n][1]["peak_u"]}
        if c.certified[n]:
            out[f"nb08-bound-over-cost-{k}"] = float(c.bound_over_cost[n])
    tail = max(c.cost_tail[n] for n in c.names if c.certified[n])
    out |= {"nb08-lqr-min": float(c.J_lqr.min()), "nb08-lqr-max": c.lqr_limit,
            "nb08-th1-over-lqr": float(c.bounds["theorem1"] / c.lqr_limit),
            "nb08-n-intervals": sc.N_CERTIFY_INTERVALS, "nb08-n-grid": c.n_grid,
            "nb08-n-lengths": len(c.l), "nb08-t-cost": c.t_cost, "nb08-cost-tail-max": tail,
            "nb08-cost-tail-max-text": number(tail, 2), "nb08-n-table": N_TABLE,
            "nb08-t-ltv": float(next(iter(ltv.values()))["t"][-1]) if ltv else 0.0,
            "nb08-ltv-xi0": cl.LTV_INITIAL_STATE[0], "nb08-ltv-gamma0": cl.LTV_INITIAL_STATE[1],
            "nb08-hoist-l0": s.profile.l_start, "nb08-hoist-l1": s.profile.l_end,
            "nb08-hoist-T": s.profile.duration,
            "nb08-mrac-change-theorem1": 100 * s.mrac_change["theorem1"],
            "nb08-commonP": "; ".join(f"{sc.DESIGN_LABELS[d]}: {t}"
                                      for d, t in s.common_P.items()),
            "nb08-dense-verdict": ("stable at every grid point"
                                   if all(c.slowest[n] < 0 for n in c.names if c.certified[n])
                                   else "not stable at every grid point"),
            "nb08-ltv-verdict": ("never increases" if all(v["max_rise_of_V"] <= 1e-9
                                                          for v in ltv.values())
                                 else "increases somewhere")}
    zero = rates["l' x 0, l'' x 0"]
    last = sc.DESIGN_LABELS[schedules[-1]]
    out |= {f"nb08-rate0-{k}": float(v) for k, v in zero.items()} | {
        "nb08-rate0-th1": float(zero["Theorem 1"]), "nb08-rate0-last": float(zero[last]),
        "nb08-rate0-last-name": last,
        "nb08-rate0-th1-over-lqr": float(zero["Theorem 1"] / c.lqr_limit)}
    best = s.scan["best_metrics"]
    if best is not None:
        out |= {"nb08-iae-mrac-best": best["iae"], "nb08-gamma-best": s.scan["gamma_best"],
                "nb08-scheduling-verdict": scheduling_verdict(
                    {n: s.metrics[n][1]["iae"] for n in c.scheduled}, best["iae"],
                    c.scheduled)}
    return out


def results(checked, schedules, record, costs, ltv, toward, rates, steps, text):
    """The chapter's results JSON (chapter 9 reads it; keys listed in book/rerun.md).

    ``text``: the generated passages by name (``costs``, ``choice``, ``dense_grid``, ``ltv``)
    and ``recommended``, the design :func:`runs_text` recommends.
    """
    c, s = costs, steps
    res = {d: v for d, v in record.scheduled.items() if not isinstance(v, str)}
    K_of_l = {n: np.column_stack([c.l[::6], np.stack([c.gain_of_l[n](x) for x in c.l[::6]])])
              for n in c.names}
    best = text["recommended"]
    designs = {n: {
        "cost_bound": c.bounds[n], "certified": c.certified[n],
        "slowest_frozen_pole": c.slowest[n], "fastest_frozen_pole": c.fastest[n],
        "settling_time_no_friction": s.metrics[n][0]["settling_time"],
        "iae_friction": s.metrics[n][1]["iae"], "iae_friction_mrac": s.metrics[n][2]["iae"],
        "gap_closed": c.gap[n], "worst_margin": c.margins.get(n),
        "interval_margin": c.interval.get(n), "simulation_step_h": s.h_used[n],
        "actual_cost_frozen": [float(c.cost_frozen[n].min()), float(c.cost_frozen[n].max())],
        "actual_cost_ltv": c.cost_ltv[n], "actual_cost_ltv_tail": c.cost_tail[n],
        "actual_cost_over_frozen_lqr": c.cost_over_lqr[n],
        "bound_over_actual_cost": c.bound_over_cost[n] if c.certified[n] else None,
        "gap_closed_actual_cost": c.gap_cost[n], "iae_change_by_mrac": s.mrac_change[n],
        "peak_current_friction": s.metrics[n][1]["peak_u"],
        "largest_gain_entry": c.gain_peak[n][0]} for n in c.bounds}
    best_mrac = s.scan["best_metrics"]
    return {
        "parameters": {k: checked[k] for k in ("m_j", "m_p", "k_t", "g", "l_bounds", "ld_bounds",
                                               "ldd_bounds", "Q_diag", "R")}
                      | {"designs": list(schedules)}
                      | {k: checked[k] for k in ("gamma_s", "sigma", "r", "t_final")},
        "designs": designs,
        "actual_cost_definition": (
            "E[J] of eq. (4) for x~(0) ~ N(0, I): frozen = trace P of the frozen Lyapunov "
            f"equation at {len(c.l)} lengths; ltv = trace int_0^T Phi^T Q_K Phi dt along the "
            f"rope sweep of the box from rest at l_min, T = {c.t_cost} s (ltv_tail: bound on "
            "the cost after T)"),
        "theorem1_mrac_best": (None if best_mrac is None else
                               {"gamma_s": s.scan["gamma_best"], "iae_friction_mrac":
                                best_mrac["iae"], "peak_current": best_mrac["peak_u"]}),
        "toward_lqr": {n: {"fraction_of_the_way": f, "distance_ratio": d}
                       for n, (f, d) in toward.items()},
        "common_P_of_eq15": s.common_P,
        "recommended": best,
        "recommendation_criterion": "lowest certified bound (Theorem 1 when no scheduled design "
                                    "lowers it as printed); null when no design is certified",
        "stable_on_dense_grid": {n: bool(c.slowest[n] < 0) for n in c.bounds},
        "lyapunov_never_rises": {n: bool(v["max_rise_of_V"] <= 1e-9) for n, v in ltv.items()},
        "simulation_status": s.status,
        "text": {"costs": text["costs"], "choice": text["choice"],
                 "dense_grid": text["dense_grid"], "ltv": text["ltv"]},
        "K_of_l": K_of_l[best] if best is not None else None,
        "K_of_l_by_design": K_of_l,
        "frozen_lqr_cost_range": [float(c.J_lqr.min()), c.lqr_limit],
        "rate_box_bounds": rates,
        "ltv": {n: {k: v[k] for k in ("V_end_over_V0", "max_rise_of_V")}
                for n, v in ltv.items()},
        "profile": s.profile.as_dict(),
        "synthesis": {d: {"status": r_.info.status, "l_nodes": r_.l_nodes,
                          "attempts": r_.info.attempts, "solve_time_s": r_.info.solve_time_s,
                          "note": r_.info.note} for d, r_ in res.items()} | {
            d: {"status": why, "certified": False} for d, why in c.not_solved.items()},
    }


def reproducibility(record, controllers, costs, steps, rate_notes):
    """The folded section's printout: solver records, margins, table errors, steps, tails."""
    res = {d: v for d, v in record.scheduled.items() if not isinstance(v, str)}
    out = []
    for d, r_ in res.items():
        err = controllers[f"scheduled_{d}"].schedule.interpolation_error(r_.K)
        out += [f"{d}: status {r_.info.status}, {len(r_.l_nodes)} l nodes "
                f"{np.round(r_.l_nodes, 3).tolist()},\n    worst margin "
                f"{r_.info.worst_margin:.1e}, passes "
                f"{[a['status'][:24] for a in r_.info.attempts]}"
                + (f"; {r_.info.note}" if r_.info.note else ""),
                f"    table error of K(l) in the simulator {err:.1e}"]
    out += [f"{d}: {why}" for d, why in costs.not_solved.items()]
    out.append("worst LMI margins (paper coordinates; positive = satisfied):")
    out += [f"  {n}: {m:.1e}" + (f"; smallest interval margin over l {costs.interval[n]:.1e}"
                                 if n in costs.interval else "")
            for n, m in costs.margins.items()]
    out.append(f"rate box solves: {rate_notes or 'all solved and improved'}")
    out += ["common P of eq. (15) on a grid:"] + [f"  {d}: {t}"
                                                  for d, t in steps.common_P.items()]
    out += ["mean step of the error-controlled integration [s]:"] + [
        f"  {n}: {h:.1e}" for n, h in steps.h_used.items()]
    out.append(f"swept-l cost: T = {costs.t_cost} s; cost after T (bound; frozen LQR: frozen "
               "estimate):")
    out += [f"  {n}: {v:.1e}" for n, v in costs.cost_tail.items()]
    scan = steps.scan
    out.append(f"Theorem 1 + MRAC over chapter 5's rates (IAE [m s]; best "
               f"{scan['gamma_best']:g}):")
    out += [f"  gamma_s = {gs:.2g}: {iae:.3f}"
            for gs, iae in zip(scan["gamma_grid"], scan["metrics"]["iae"])]
    return "\n".join(out)
