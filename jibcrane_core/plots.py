"""Shared plotting helpers for the closed-loop figures (paper Figs. 3-4 style).

The paper draws LQ + MRAC solid and LQ only dotted; :func:`paper_pair` does that on one axis.
:func:`metrics_table` formats :func:`jibcrane_core.simulate.step_metrics` results as text,
:func:`metrics_frame` as a pandas DataFrame (an HTML table in the book).
"""

from __future__ import annotations

import numpy as np

__all__ = ["paper_pair", "metrics_table", "metrics_frame", "METRIC_LABELS"]

#: Column labels (with units) of :func:`metrics_table`.
METRIC_LABELS = {
    "settling_time": "t_s(2%) [s]",
    "overshoot": "overshoot [%]",
    "steady_state_error": "e_ss [m]",
    "iae": "IAE [m s]",
    "peak_gamma": "peak|gamma| [rad]",
    "residual_swing": "resid. swing [rad]",
    "peak_u": "peak|u| [A]",
}


def paper_pair(ax, t, with_mrac, lq_only, ylabel, title=None, reference=None,
               labels=("LQ + MRAC", "LQ only"), color="C0"):
    """Draw one Fig. 3/4-style panel: LQ + MRAC solid, LQ only dotted.

    Parameters
    ----------
    ax : matplotlib Axes
    t : (n,) array
    with_mrac, lq_only : (n,) arrays
    ylabel : str
    reference : float, optional
        Drawn as a thin grey line (the step reference).
    """
    ax.plot(t, with_mrac, "-", color=color, lw=1.6, label=labels[0])
    ax.plot(t, lq_only, ":", color="k", lw=1.6, label=labels[1])
    if reference is not None:
        ax.axhline(reference, color="0.6", lw=0.8)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return ax


def metrics_table(rows, names=None, digits=4):
    """Plain-text table of step metrics.

    Parameters
    ----------
    rows : dict
        Row label -> dict of metrics (scalars), as returned by ``step_metrics``.
    names : sequence of str, optional
        Metric names and order (default: all of :data:`METRIC_LABELS`).
    """
    names = list(METRIC_LABELS) if names is None else list(names)
    head = ["controller"] + [METRIC_LABELS.get(n, n) for n in names]
    body = []
    for label, m in rows.items():
        cells = [str(label)]
        for n in names:
            v = float(np.asarray(m[n]))
            cells.append("not settled" if np.isinf(v) else f"{v:.{digits}g}")
        body.append(cells)
    widths = [max(len(r[i]) for r in [head] + body) for i in range(len(head))]
    line = lambda r: "  ".join(c.rjust(w) for c, w in zip(r, widths))  # noqa: E731
    return "\n".join([line(head), line(["-" * w for w in widths])] + [line(r) for r in body])


def metrics_frame(rows, names=None, digits=4):
    """Step metrics as a pandas DataFrame, one row per controller, units in the headers.

    ``rows`` and ``names`` as :func:`metrics_table`; values are rounded to ``digits``
    significant digits and an infinite settling time reads "not settled".
    """
    import pandas as pd

    names = list(METRIC_LABELS) if names is None else list(names)
    table = {}
    for label, m in rows.items():
        cells = {}
        for n in names:
            v = float(np.asarray(m[n]))
            cells[METRIC_LABELS.get(n, n)] = "not settled" if np.isinf(v) else float(f"{v:.{digits}g}")
        table[str(label)] = cells
    frame = pd.DataFrame.from_dict(table, orient="index")
    frame.index.name = "controller"
    return frame
