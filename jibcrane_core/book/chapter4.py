"""Chapter 4's generated sentences: Theorem 2 at the vertices, the closed-form certificate,
the case sigma = 0 and the triangle cover.

Built on :mod:`jibcrane_core.book.wording` (significant digits, no e-notation), with a case for
each outcome a re-run can meet: values equal at every vertex or spread, a certificate found
or not, a sigma of zero, the triangle cover agreeing with the vertices or not. Nothing is
solved here: the numbers come from :mod:`jibcrane_core.mathematics.theorem2`.
"""

from __future__ import annotations

import numpy as np

from .wording import number, quantity

__all__ = ["span_phrase", "closed_form_sentence", "margins_sentence", "no_certificate_sentence",
           "sigma_zero_sentence", "triangle_sentence"]


def span_phrase(values, digits=4, unit=""):
    """"equals −1.818 at every vertex" when the values print alike, else "lies in [a, b]"."""
    values = np.asarray(values, dtype=float)
    lo, hi = quantity(values.min(), unit, digits), quantity(values.max(), unit, digits)
    return f"equals {lo} at every vertex" if lo == hi else f"lies in [{lo}, {hi}]"


def closed_form_sentence(n_vertices, gamma_s, sigma, cross_term, w_diag, cf_margins):
    """What the closed-form certificate diag(P, 1/gamma_s I) gives at the vertices.

    Cases: the W~ diagonal and the margins equal at every vertex or spread; a closed-form
    margin that is not positive (eq. (15) or sigma > 0 fails), said so.
    """
    s = (f"Evaluated at the {n_vertices} vertices with $1/\\gamma_s$ = {number(1 / gamma_s, 4)}: "
         f"the largest cross term $|(\\bar A^TX+X\\bar A)_{{e,\\tilde W}}|$ is "
         f"{number(cross_term, 2)} (rounding), the $\\tilde W$ diagonal {span_phrase(w_diag, 6)} "
         f"against $-2\\sigma/\\gamma_s$ = {number(-2 * sigma / gamma_s, 6)}, and the "
         f"closed-form margin in the original coordinates (1/s) {span_phrase(cf_margins)}.")
    if np.min(cf_margins) <= 0:
        s += (" That margin is not positive, so the closed form certifies nothing here "
              "($\\sigma$ = 0 leaves the weight directions without decay).")
    return s


def margins_sentence(margin, closed_form_margin, relative_margin, acceptance_rel_tol):
    """The solver's certificate against the closed-form one.

    Cases: at least as good as the closed form (the ratio), or worse (said so: the solver
    should reach the closed form's margin).
    """
    ratio = margin / closed_form_margin if closed_form_margin > 0 else float("nan")
    compare = (f"ratio {number(ratio, 4)}" if ratio >= 1 - 1e-6 else
               f"ratio {number(ratio, 4)}: below the closed form, which the solver should "
               "at least reach")
    return (f"Every vertex margin in {{numref}}`tbl-nb04-margins` is positive: the worst is "
            f"{quantity(margin, '1/s', 5)} against {quantity(closed_form_margin, '1/s', 5)} for "
            f"the closed-form certificate ({compare}). Relative to the spectral norm of its "
            f"block, in the paper's coordinates, the worst margin is {number(relative_margin)}; "
            f"a block is accepted above {number(acceptance_rel_tol, 1)}, far above the "
            "floating-point error of its eigenvalues.")


def no_certificate_sentence(sigma, n_passes):
    """No certificate from the solver: why, by case (sigma zero or not)."""
    if sigma == 0:
        return (f"With $\\sigma$ = 0 no certificate is found ({n_passes} solver passes, none "
                "certified), as the next section explains.")
    return (f"With $\\sigma$ = {number(sigma)} no certificate is found ({n_passes} solver "
            "passes, none certified), although the closed form above gives one whenever eq. "
            "(15) holds: a solver failure, not a proof that none exists.")


def sigma_zero_sentence(n_vertices, trace, n_optimal, n_passes, best_margin, min_margin):
    """The case sigma = 0, computed: the solver's best point and why it is not handed on."""
    return (f"**The case $\\sigma=0$, computed.** The same program — maximise $t$ with "
            f"$X_s\\succeq tI$ and (23) $\\preceq -tI$ at the {n_vertices} vertices, "
            f"$\\operatorname{{trace}}X_s$ = {trace} — is solved with $\\sigma=0$. The solver "
            f"reaches its optimum in {n_optimal} of its {n_passes} passes, at $t\\approx0$: "
            f"re-evaluated with numpy, the best vertex margin of its point is "
            f"{quantity(best_margin, '1/s', 2)}, zero to rounding and below the required "
            f"{number(min_margin, 1)}. That is the non-strict solution $t=0$ the argument above "
            "predicts (the weight directions orthogonal to $\\phi$ have $\\dot{\\tilde W}=0$), "
            "so no certificate is handed on. The package reports this as *not certified*, not "
            "as *infeasible*: the non-strict LMI does hold, and only the strict one of Theorem "
            "2 fails.")


def triangle_sentence(n_corners, margin_triangle, margin_vertices, n_vertices):
    """The triangle cover of the whole rope range against the paper's vertices.

    Cases: no certificate on the cover; the same worst margin to four digits; a different
    one; no vertex certificate to compare with.
    """
    if margin_triangle is None:
        return "With the triangle cover no certificate is found either."
    s = (f"With the triangle cover ({n_corners} vertices) the worst margin is "
         f"{quantity(margin_triangle, '1/s', 5)}")
    if margin_vertices is None:
        return s + "."
    if number(margin_triangle, 4) == number(margin_vertices, 4):
        return s + f", the same as at the paper's {n_vertices} vertices to four digits."
    return s + (f" against {quantity(margin_vertices, '1/s', 5)} at the paper's {n_vertices} "
                "vertices.")
