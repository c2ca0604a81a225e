"""Chapter 3's tables: the reference-model spectra, ``P`` of eq. (15) typeset, the interior
check and the adaptation rate under other normalisations of ``P``.

Nothing is solved here: the numbers come from :mod:`jibcrane_core.mathematics.lyapunov`
and :mod:`jibcrane_core.mathematics.reference`; these functions turn them into the book's
tables (:func:`jibcrane_core.book.tables.book_table`) and typeset matrices. Chapter 5 names
the normalisations with :func:`normalisation_label` too.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ..mathematics import lyapunov, reference
from ..mathematics.certify import LMICertificationError
from .plots import tex_number
from .tables import book_table
from .wording import join

__all__ = ["GAIN_LABELS", "ERROR_MODEL_LABELS", "normalisation_label", "latex_matrix",
           "eigenvalue_table", "interior_table", "normalisation_frame", "normalisation_table",
           "GainWithP", "gain_with_common_P", "gain_sentence"]

#: The gains in words (tables and generated text).
GAIN_LABELS = {"paper": "eq. (32)", "synthesized": "Theorem 1", "given": "given"}
#: The error models in words.
ERROR_MODEL_LABELS = {"paper": "paper's 4-state error", "augmented": "augmented 5-state error"}
_UNITS = {"10": "dm", "100": "cm", "1000": "mm"}


#: The named gains tried, in order, after the reader's when it admits no common P of eq. (15).
FALLBACK_GAINS = ("synthesized", "paper")


@dataclass
class GainWithP:
    """The gain chapters 3 and 4 use and its common ``P`` of eq. (15), with what was tried.

    ``requested`` is the reader's ``gain`` ("paper", "synthesized" or "given"), ``used`` the
    gain the chapter carries on with (``None``: no gain tried has a certified common ``P``),
    ``K_x``, ``K_I``, ``note`` those of :func:`jibcrane_core.mathematics.reference.select_gain`
    for ``used`` (for the requested gain when none has a ``P``, if it has a gain at all),
    ``P_res`` the :func:`jibcrane_core.mathematics.lyapunov.lyapunov_P` result (or ``None``),
    and ``failures`` gain name -> why it was not used (the error's status and message).
    """

    requested: str
    used: str | None
    K_x: np.ndarray | None
    K_I: float | None
    note: str
    P_res: object | None
    failures: dict = field(default_factory=dict)

    @property
    def status(self):
        """"requested" (the reader's gain has a P), "fallback" or "none"."""
        if self.used is None:
            return "none"
        return "requested" if self.used == self.requested else "fallback"

    def as_dict(self):
        """The JSON record: requested and used gain, status and each failure."""
        return {"requested": self.requested, "used": self.used, "status": self.status,
                "failures": self.failures}


def gain_with_common_P(gain, plant, box, Q_diag, R, error_model, l_bounds):
    """The reader's ``gain`` if eq. (15) has a certified common ``P`` for it, else the next.

    An outcome, not an error: a named gain ("paper" or "synthesized") designed for another
    plant may leave the reference model without a common ``P`` at the rope-length ends (or
    its synthesis may fail), so the chapter says so and carries on with the first gain of
    :data:`FALLBACK_GAINS` that has one. A gain of five numbers given by the reader is used
    as given: when it is not stabilising ``select_gain`` refuses it (``ValueError`` naming
    ``gain``), and when it has no common ``P`` the result says so with ``used=None``.
    """
    requested = gain if isinstance(gain, str) else "given"
    tries = [requested] + ([g for g in FALLBACK_GAINS if g != requested]
                           if isinstance(gain, str) else [])
    failures, first = {}, None
    for name in tries:
        try:
            K_x, K_I, note = reference.select_gain(gain if name == requested else name, plant,
                                                   box, Q_diag, R, error_model=error_model)
        except ValueError as err:  # a named gain that does not stabilise this plant
            if name == "given":
                raise
            failures[name] = f"not stabilising: {err}"
            continue
        except LMICertificationError as err:  # Theorem 1 not certified for this plant
            failures[name] = f"not certified ({err.status}): {err}"
            continue
        first = first or (K_x, K_I, note)
        try:
            P_res = lyapunov.lyapunov_P(plant, K_x, K_I, l_bounds, error_model=error_model)
        except LMICertificationError as err:
            failures[name] = f"no common P of eq. (15) ({err.status}): {err}"
            continue
        return GainWithP(requested, name, K_x, K_I, note, P_res, failures)
    K_x, K_I, note = first or (None, None, "no gain")
    return GainWithP(requested, None, K_x, K_I, note, None, failures)


def gain_sentence(choice, error_model):
    """What the chapter does with the gain: one sentence per outcome of :func:`gain_with_common_P`.

    Cases: the requested gain has a common ``P`` (no sentence needed, "" is returned); it has
    none and another gain is used; no gain tried has one.
    """
    model = ERROR_MODEL_LABELS[error_model]
    req = GAIN_LABELS.get(choice.requested, choice.requested)
    why = {"not stabilising": "does not stabilise this plant's loop on the whole rope range",
           "not certified": "has no certified Theorem 1 synthesis for this plant",
           "no common P": "leaves eq. (15) without a certified common $P$ at the two ends of "
                          "the rope range (the solver found none; that is not a proof that "
                          "none exists)"}

    def reason(name):
        text = choice.failures[name]
        return next((v for k, v in why.items() if text.startswith(k)), text)

    if choice.status == "requested":
        return ""
    head = (f"**The gain of {req} (parameter `gain`) {reason(choice.requested)}** "
            f"({model}; the solver's record is in the reproducibility details and the "
            "results).")
    if choice.status == "fallback":
        others = [GAIN_LABELS.get(n, n) for n in choice.failures if n != choice.requested]
        return (head + (f" The gain of {join(others)} has none either." if others else "")
                + f" This chapter therefore carries on with the gain of "
                f"{GAIN_LABELS[choice.used]}, which has one: every $P$ and margin below is "
                f"that gain's. Set `gain` to choose another.")
    tried = join(GAIN_LABELS.get(n, n) for n in choice.failures)
    return (head + f" No gain tried ({tried}) has a certified common $P$, so this chapter "
            "shows what needs no $P$ and writes its results with that status. Set `gain` "
            "to five numbers of a gain designed for this plant.")


def normalisation_label(name, tex=True):
    """A row name of ``lyapunov.adaptation_rate_normalisations`` in words (typeset or plain).

    >>> normalisation_label("xi in 1/10 m", tex=False)
    'ξ in dm'
    """
    m = re.fullmatch(r"xi in 1/(\d+) m", name)
    if m:
        unit = _UNITS.get(m.group(1), f"1/{m.group(1)} m")
        return f"ours with $\\xi$ in {unit}" if tex else f"ξ in {unit}"
    m = re.fullmatch(r"u in 1/(\d+) A", name)
    if m:
        unit = "mA" if m.group(1) == "1000" else f"1/{m.group(1)} A"
        return f"ours with $u$ in {unit}" if tex else f"u in {unit}"
    m = re.fullmatch(r"Lyapunov Q_m = I at l = (\S+) m", name)
    if m:
        return (f"$A_m^TP+PA_m=-I$ at $l={m.group(1)}$ m only" if tex
                else f"Lyapunov equation at l = {m.group(1)} m only")
    if name.startswith("decay <= -I"):
        return ("ours: $A_m^TP+PA_m\\preceq-I$ at both ends, min trace" if tex
                else "ours (A_mᵀP + PA_m ≤ −I, min trace)")
    if name.startswith("P >= I"):
        return "ours scaled to $\\lambda_{min}(P)=1$" if tex else "ours scaled to λ_min(P) = 1"
    return name


def latex_matrix(M, digits=4):
    """``M`` as a display-math ``bmatrix`` with ``digits`` significant digits (MyST ``$$``)."""
    M = np.atleast_2d(np.asarray(M, dtype=float))

    def cell(v):
        text = f"{v:.{digits}g}"
        if "e" in text:
            mant, exp = text.split("e")
            text = f"{mant}\\times10^{{{int(exp)}}}"
        return text

    rows = [" & ".join(cell(v) for v in row) for row in M]
    return "\\begin{bmatrix}" + " \\\\ ".join(rows) + "\\end{bmatrix}"


def eigenvalue_table(refs, name="tbl-nb03-eigenvalues"):
    """Eigenvalues of the 4-state ``A_s - B_s K_x`` and the 5-state ``A_m`` at each end of ``l``.

    ``refs``: ``reference.reference_model`` results at the rope-length ends.
    """
    rows = {}
    for ref in refs:
        for label, ev in (("4-state $A_s-B_sK_x$ (paper's error)",
                           np.sort_complex(np.linalg.eigvals(ref.A_m_plant))),
                          ("5-state $A_m$ (augmented error)", ref.eigenvalues)):
            cells = [f"{z.real:.3f} {'+' if z.imag >= 0 else '−'} {abs(z.imag):.3f}j".replace(
                "-", "−") for z in ev]
            rows[(f"{ref.l:g}", label)] = cells + [None] * (5 - len(cells))
    frame = pd.DataFrame.from_dict(rows, orient="index",
                                   columns=[f"$\\lambda_{i + 1}$ [1/s]" for i in range(5)])
    frame.index = pd.MultiIndex.from_tuples(frame.index, names=["$l$ [m]", "matrix"])
    return book_table(frame, "Eigenvalues of the reference-model matrices at the two ends of "
                      "the rope-length interval (sorted by real part).", name)


def interior_table(rows, name="tbl-nb03-interior"):
    """The margin of eq. (15) inside the interval for the end-point ``P`` of each error model.

    ``rows``: error model -> dict with ``ends`` (margins at the two ends), ``grid_min``
    (smallest on the grid), ``grid_n``, ``corner_min`` (smallest at the triangle corners,
    which certifies every ``l``) and ``affine`` (``A_m`` affine in ``1/l``).
    """
    frame = pd.DataFrame({
        ERROR_MODEL_LABELS[em]: {
            "$A_m$ affine in $1/l$": r["affine"],
            "margin at $l_{min}$": r["ends"][0], "margin at $l_{max}$": r["ends"][1],
            f"smallest margin on {r['grid_n']} points": r["grid_min"],
            "smallest margin at the 3 triangle corners": r["corner_min"],
            "certified for every $l$": r["corner_min"] > 0}
        for em, r in rows.items()}).T
    frame.index.name = "error model"
    return book_table(frame, "Margin $-\\lambda_{max}(A_m(l)^TP+PA_m(l))$ of eq. (15) for $P$ "
                      "imposed at the two ends only (the paper's procedure), inside the "
                      "interval: on a grid and at the corners of the triangle cover, where a "
                      "positive margin certifies every $l$ of the interval.", name,
                      formats="{:.6f}")


def normalisation_frame(rows_by_gain, l_bounds):
    """The adaptation rate ``gamma_s |P B|`` per normalisation (rows) and gain (columns).

    ``rows_by_gain``: gain name -> ``lyapunov.adaptation_rate_normalisations`` rows.
    """
    l0, l1 = l_bounds
    columns = {}
    for gain, rows in rows_by_gain.items():
        g = GAIN_LABELS.get(gain, gain)
        columns[f"$\\gamma_s\\lVert PB\\rVert$ at $l={l0:g}$ m, $K$ {g} [SI]"] = [
            r["rate_l_min"] for r in rows]
        columns[f"at $l={l1:g}$ m, $K$ {g} [SI]"] = [r["rate_l_max"] for r in rows]
        columns[f"factor vs ours, $K$ {g}"] = [r["factor"] for r in rows]
    first = next(iter(rows_by_gain.values()))
    frame = pd.DataFrame(columns, index=[normalisation_label(r["normalisation"]) for r in first])
    frame.index.name = "normalisation of $P$"
    return frame


def normalisation_table(rows_by_gain, l_bounds, gamma_s, error_model,
                        name="tbl-nb03-normalisations"):
    """:func:`normalisation_frame` as the book's table (the one the book refers to)."""
    gains = ", ".join(f"$K$ of {GAIN_LABELS.get(g, g)}" for g in rows_by_gain)
    return book_table(
        normalisation_frame(rows_by_gain, l_bounds),
        f"Adaptation rate $\\gamma_s\\lVert PB\\rVert$ of the law (14) at the printed "
        f"$\\gamma_s$ = {tex_number(gamma_s)} under other normalisations of $P$ and other units "
        f"(mapped back to SI), for {gains} ({ERROR_MODEL_LABELS[error_model]}); the factor "
        f"multiplies "
        f"the rate of our normalisation at $l_{{min}}$ for the same gain.", name,
        formats="{:.3g}")
