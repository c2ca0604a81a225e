"""Chapter 2's generated sentences: Theorem 1's gain beside the paper's, and its invariances.

Built on :mod:`jibcrane_core.book.wording`, with a case for each outcome a re-run can meet:
the paper's gain unstable at some or all vertices (its frozen cost is then unbounded there and
is not compared), costs equal as printed, a gain entry of the other sign, an invariance that
holds only to more than the solver's tolerance. Nothing is solved here.
"""

from __future__ import annotations

import math

import numpy as np

from .wording import count_phrase, join, number

__all__ = ["gain_list", "vertex_sentence", "paper_gain_summary", "invariance_sentence"]


def gain_list(K, digits=2):
    """``K`` as a printable list with ``digits`` significant digits (not decimals), e.g.
    ``[0.16, -0.2, 0.17, 0.16, -0.033]`` or ``[0.00063, -0.0008, ...]`` for a large ``k_t``."""
    return [float(f"{float(k):.{digits}g}") for k in np.asarray(K, dtype=float)]


def _dearer(cost_paper, cost_ours):
    """Vertices where both costs are finite, and those among them where the paper's is higher
    (to 4 significant digits: equal as printed is not higher)."""
    cost_paper, cost_ours = np.asarray(cost_paper, float), np.asarray(cost_ours, float)
    finite = np.isfinite(cost_paper) & np.isfinite(cost_ours)
    higher = finite & (cost_paper > cost_ours) & np.array(
        [number(a, 4) != number(b, 4) for a, b in zip(cost_paper, cost_ours)])
    return int(finite.sum()), int(higher.sum())


def vertex_sentence(stable_paper, cost_paper, cost_ours, bound, table="tbl-nb02-vertices"):
    """The paper's gain at the vertices: where it is stable and where it costs more than ours.

    ``stable_paper`` (bool per vertex), the frozen LQ costs of both gains per vertex (infinite
    where the loop is unstable) and our bound. Cases: stable at all, some or none of the
    vertices; among the vertices where both costs are finite, dearer at all, some or none;
    no vertex with two finite costs (nothing compared).
    """
    stable_paper = np.asarray(stable_paper, bool)
    n = stable_paper.size
    k = int(stable_paper.sum())
    n_finite, n_dearer = _dearer(cost_paper, cost_ours)
    s = (f"In {{numref}}`{table}` the paper's $K$ is stable at "
         f"{count_phrase(k, n, 'vertices')}")
    if k < n:
        s += " (where it is not, its frozen cost is unbounded)"
    if n_finite == 0:
        s += "; at no vertex are both costs finite, so they are not compared"
    elif n_dearer == n_finite:
        s += (f" and costs more than ours at "
              f"{'every one of them' if n_finite == n else f'each of the {n_finite} where it is stable'}")
    elif n_dearer == 0:
        s += (f" and costs no more than ours at any of the {n_finite} vertices where both costs "
              "are finite")
    else:
        s += (f" and costs more than ours at {n_dearer} of the {n_finite} vertices where both "
              "costs are finite")
    return s + f"; our bound is {number(bound, 5)}."


def paper_gain_summary(stable_paper, grid_stable, cost_paper, cost_ours, K_paper, K_ours):
    """The closing bullet of "why our numbers differ": stability, cost and sign of the gains.

    Plain text (it is glued into a bullet). Cases as :func:`vertex_sentence`, plus the grid
    stability and the gain entries of opposite sign (none, or named with both values).
    """
    stable_paper = np.asarray(stable_paper, bool)
    n, k = stable_paper.size, int(stable_paper.sum())
    s = f"The paper's K stabilises our plant at {count_phrase(k, n, 'vertices')}"
    s += (" and on the whole grid" if grid_stable else
          (", but not on the whole grid" if k == n else ""))
    n_finite, n_dearer = _dearer(cost_paper, cost_ours)
    if n_finite == 0:
        s += "; its frozen LQ cost is unbounded wherever it is unstable, so no cost is compared"
    else:
        s += (f"; its frozen LQ cost is higher than ours at {n_dearer} of the {n_finite} "
              "vertices where both are finite")
    names = ("K_ξ", "K_γ", "K_ξ'", "K_γ'", "K_I")
    flipped = [f"{g} = {number(a, 3)} against our {number(b, 3)}"
               for g, a, b in zip(names, K_paper, K_ours) if a * b < 0]
    if flipped:
        s += (f". With {join(flipped)} it is a different point of a flat landscape, not the "
              "optimum for our plant.")
    else:
        s += "."
    return s


def invariance_sentence(rows):
    """What the three invariance solves show, against the solver's tolerance.

    ``rows``: transformation (words) -> ``(dK, K_tol, bound_deviation, bound_tol)``, the
    largest relative change of ``K`` and its tolerance (the square root of the solver's),
    the relative deviation of the bound and its tolerance (100 times the solver's). Cases: all
    within; some not (named, with the numbers: the solver pins the point only to its
    tolerance along the flat valley, so this is reported, not a failure of the invariance).
    """
    off = [(name, dK, kt, db, bt) for name, (dK, kt, db, bt) in rows.items()
           if not (dK <= kt and abs(db) <= bt)]
    if not off:
        return ("{numref}`tbl-nb02-invariances` shows the three invariances to the solver's "
                "tolerance: each transformed problem gives the expected $K$ and bound.")
    parts = []
    for name, dK, kt, db, bt in off:
        what = []
        if not dK <= kt:
            what.append(f"$K$ by a relative {number(dK, 2)} (tolerance {number(kt, 2)})")
        if not abs(db) <= bt:
            what.append(f"the bound by a relative {number(db, 2)} (tolerance {number(bt, 2)})")
        parts.append(f"{name} moves {join(what)}")
    ok = len(rows) - len(off)
    return ("In {numref}`tbl-nb02-invariances` "
            + (f"{count_phrase(ok, len(rows), 'transformations')} agree to the solver's "
               "tolerance; " if ok else "")
            + join(parts) + ". The invariances are exact; the solver pins the optimum only to "
            "its tolerance, and the gain, on the flat valley of this problem, only to about the "
            "square root of it: this is the accuracy of the solve, not a failure of the "
            "invariance.")
