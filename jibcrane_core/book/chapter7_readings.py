"""Chapter 7's other readings of eqs. (31)-(32): the best fit under each reading
(:func:`readings_table`, :func:`readings_paragraph`, :func:`readings_printout`) and a gain's
signed error against the paper's in words (:func:`relative_words`), from the study record of
:mod:`jibcrane_core.book.plant_recovery`; the rest of the page is
:mod:`jibcrane_core.book.chapter7`.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..mathematics.gain_fit import GAIN_NAMES
from ..mathematics.printed import PAPER_K
from .chapter7 import PLANT_DIGITS, signed_percent
from .plant_recovery import READING_LABELS, reading_gain_error
from .tables import GAIN_TEX, book_table
from .wording import PERCENT_FLOOR, best_of, number

__all__ = ["readings_table", "readings_paragraph", "relative_words", "readings_printout",
           "cost_text"]


def cost_text(x):
    """A fit cost as Table 7.6 and its paragraph print it (3 digits, zeros kept)."""
    return number(x, 3, zeros=True)


def readings_table(study):
    """Table 7.6: the best fit under each reading of eqs. (31)-(32): plant, relative gain
    errors [%] (signed, zeros kept, as Table 7.1: :func:`signed_percent`) and fit cost."""
    rows = {}
    for name, c in {"SI": study["main_fit"], **study["conventions"]}.items():
        label = READING_LABELS.get(name, name)
        if "error" in c:
            rows[label] = ["no certified $K$"] + [None] * 7
            continue
        rows[label] = [number(c["params_fit"]["m_p"], PLANT_DIGITS),
                       number(c["params_fit"]["k_t"], PLANT_DIGITS),
                       *[signed_percent(c["rel_error"][n])[:-2] for n in GAIN_NAMES],
                       cost_text(c["cost"])]
    df = pd.DataFrame.from_dict(rows, orient="index", columns=[
        "$m_p$ [kg]", "$k_t$ [N/A]", *[f"{g} [%]" for g in GAIN_TEX], r"cost $\sum_i r_i^2$"])
    df.index.name = "reading"
    return book_table(df, "Best fit under each reading of eqs. (31)–(32): plant, relative gain "
                      "errors $r_i$ and fit cost.", "tbl-nb07-readings")


def readings_paragraph(study):
    """Chapter 7's paragraph on the readings of eqs. (31)-(32): the one with the lowest fit
    cost (:func:`jibcrane_core.book.wording.best_of`; none if no reading was certified) beside
    the range of the other certified readings' costs, and for each other reading its
    ``K_gamma`` error and the largest error of the other gains."""
    readings = {"SI": study["main_fit"], **study["conventions"]}
    costs = {n: c["cost"] for n, c in readings.items() if "error" not in c}
    best = best_of(costs)
    if best is None:
        return "No reading gave a certified $K$."
    others = [cost_text(v) for v in sorted(v for n, v in costs.items() if n != best)]
    against = ("" if not others else f", against {others[0]} for the other reading"
               if len(others) == 1 else f", against {others[0]} for each of the others"
               if others[0] == others[-1] else
               f", against {others[0]} to {others[-1]} for the others")
    s = (f"The reading with the lowest fit cost (sum of squared relative errors) is "
         f"“{READING_LABELS.get(best, best)}”, at {cost_text(costs[best])}{against}.")
    for name, c in readings.items():
        if name == "SI":
            continue
        label = READING_LABELS.get(name, name)
        if "error" in c:
            s += f" With the reading “{label}” no plant gave a certified $K$."
            continue
        others = {n: reading_gain_error(c, n) for n in GAIN_NAMES if n != "K_gamma"}
        worst = max(others, key=others.get)
        kg = GAIN_NAMES.index("K_gamma")
        s += (f" With the reading “{label}” "
              f"{relative_words(c['rel_error']['K_gamma'], PAPER_K[kg], GAIN_TEX[kg])} and "
              f"the other gains are off by up to {signed_percent(c['rel_error'][worst])} "
              f"({GAIN_TEX[GAIN_NAMES.index(worst)]}).")
    return s


def relative_words(rel, paper, what):
    """A gain's signed relative error ``rel = (K - K_paper) / |K_paper|`` in words, against
    the paper's value ``paper``: "$K_\\gamma$ is 66.5 % below the paper's" (signed: below means
    a smaller value), "... equals the paper's to the digits shown", or, when the gain and the
    paper's have opposite signs, "... has the opposite sign to the paper's (−104 %)"."""
    rel, sign = float(rel), float(np.sign(paper))
    if rel * sign < -1:
        return f"{what} has the opposite sign to the paper's ({signed_percent(rel)})"
    if abs(100 * rel) < PERCENT_FLOOR:  # a rounding error's digits say nothing
        return f"{what} equals the paper's to the digits shown"
    text = signed_percent(rel)  # Table 7.6's digits, zeros kept
    return f"{what} is {text.lstrip('+−')} {'below' if rel < 0 else 'above'} the paper's"


def readings_printout(study):
    """The rounded fit of each reading (the stable printout the notebook tests check)."""
    lines = [f"{'reading':>20} {'m_p':>6} {'k_t':>6} "
             + " ".join(f"{n[2:]:>9}" for n in GAIN_NAMES)]
    for name, c in {"SI": study["main_fit"], **study["conventions"]}.items():
        if "error" in c:
            lines.append(f"{name:>20}  no certified K")
            continue
        e = [c["rel_error"][n] for n in GAIN_NAMES]
        lines.append(f"{name:>20} {number(c['params_fit']['m_p'], PLANT_DIGITS):>6} "
                     f"{number(c['params_fit']['k_t'], PLANT_DIGITS):>6} "
                     + " ".join(f"{signed_percent(v):>9}" for v in e))
    return "\n".join(lines)
