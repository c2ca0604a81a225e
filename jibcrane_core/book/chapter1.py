"""Chapter 1's generated sentences: the descriptor model against the 5-state model.

Built on :mod:`jibcrane_core.book.wording`, with a case for each outcome a re-run can meet:
the swing pair unstable at exactly the hoisting vertices, at some or at none (a box without
hoisting, where the frozen pendulum is undamped), the printed row 3 with or without poles at
the origin. Nothing is computed here but the comparisons of the numbers given.
"""

from __future__ import annotations

import numpy as np

from .wording import count_phrase, join, number, quantity

__all__ = ["SWING_TOL", "linearisation_sentence", "row3_sentence", "swing_sentence"]

#: A swing pair counts as unstable when its real part exceeds this fraction of its frequency
#: (the eigenvalue error of a frozen, undamped pendulum is far below it).
SWING_TOL = 1e-9


def linearisation_sentence(n_points, error):
    """The largest entry difference of the Jacobian of the Lagrange equations and eq. (25)."""
    return (f"Over the {n_points} points the largest difference between an entry of the "
            f"Jacobian of the Lagrange equations and the same entry of eq. (25) is "
            f"{number(error, 2)}, the truncation error of the central differences.")


def row3_sentence(d_fixed, d_printed, n_at_origin):
    """The corrected and the printed row 3 of eq. (28) against the 5-state model's poles.

    Cases: the printed row with or without poles at the origin; a printed row that happens
    to match (its distance prints as the corrected one's).
    """
    s = (f"The corrected pencil reproduces the 5-state model's poles to "
         f"{quantity(d_fixed, '1/s', 2)}; ")
    if number(d_printed, 2) == number(d_fixed, 2):
        s += "so, at this point, does the printed one"
    else:
        s += f"the printed one misses them by up to {quantity(d_printed, '1/s', 3)}"
    return s + (f" and has {n_at_origin} poles at the origin." if n_at_origin else ".")


def swing_sentence(swing_real, swing_imag, ld, vertex_numbers):
    """Where the open-loop swing pair is unstable, and why.

    ``swing_real``, ``swing_imag``, ``ld`` per vertex (the rope speed), ``vertex_numbers`` the
    table's numbering. Cases: unstable at exactly the hoisting vertices (l' < 0); at some
    other set; at none, with or without hoisting in the box (l' = 0 leaves the frozen
    pendulum undamped).
    """
    swing_real, swing_imag = np.asarray(swing_real, float), np.abs(np.asarray(swing_imag))
    ld = np.asarray(ld, float)
    unstable = swing_real > SWING_TOL * np.maximum(swing_imag, 1.0)
    hoisting = ld < 0
    n = unstable.size
    why = ("hoisting ($\\dot l<0$) pumps energy into the swing, lowering (paying out, "
           "$\\dot l>0$) damps it, which is why Theorem 1 must cover $\\dot l$")
    if unstable.any() and (unstable == hoisting).all():
        which = join(str(v) for v, u in zip(vertex_numbers, unstable) if u)
        return (f"The swing pair is unstable at exactly the {int(unstable.sum())} vertices with "
                f"$\\dot l<0$ (vertices {which}). That is real physics: hoisting the load up "
                "pumps energy into the swing, the reason Theorem 1 must cover $\\dot l$.")
    if not unstable.any():
        if not hoisting.any() and not (ld > 0).any():
            return (f"The swing pair is stable or undamped at {count_phrase(n, n, 'vertices')}: "
                    "this box has no rope speed ($\\dot l=0$), and a frozen pendulum neither "
                    "gains nor loses energy. With hoisting, " + why + ".")
        return (f"The swing pair is stable at {count_phrase(n, n, 'vertices')}: no vertex of "
                "this box hoists the load ($\\dot l<0$). In general " + why + ".")
    return (f"The swing pair is unstable at {count_phrase(int(unstable.sum()), n, 'vertices')}; "
            + why + ".")
