"""jibcrane_core.plots: column figures, their measured width and font size as stored."""
import io

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest
from PIL import Image

from jibcrane_core import plots


def _png(fig):
    """The figure as the inline backend stores it: tight bounding box, BOOK_DPI."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=plots.BOOK_DPI, bbox_inches="tight")
    return np.asarray(Image.open(buf).convert("L"))


def test_column_figure_fits_the_column_and_its_fonts_are_legible():
    fig, (a, b) = plots.column_figure(1, 2)
    for ax in (a, b):
        ax.plot([0, 1], [0, 1], label="line")
        ax.set_xlabel("time [s]"); ax.set_ylabel("y [m]"); ax.set_title("title"); ax.legend()
    m = plots.check_column_figure(fig)
    img = _png(fig)
    # Independent route: the stored PNG's width, against the measured one.
    assert abs(img.shape[1] - m["width_px"]) <= 2, (img.shape, m)
    assert img.shape[1] <= plots.COLUMN_PX
    assert m["min_font_px"] >= plots.MIN_FONT_PX
    plt.close(fig)


@pytest.mark.parametrize("size_pt", [6.0, 10.0, 20.0])
def test_font_pixels_match_the_rendered_glyph(size_pt):
    # A capital H in DejaVu Sans has a cap height of 0.729 em: its ink in the stored PNG is
    # 0.729 * (size_pt * dpi / 72) pixels tall.
    fig = plt.figure(figsize=(2, 1), dpi=plots.BOOK_DPI)
    fig.text(0.5, 0.5, "H", fontsize=size_pt, family="DejaVu Sans", ha="center", va="center")
    m = plots.figure_metrics(fig)
    assert m["min_font_px"] == pytest.approx(size_pt * plots.BOOK_DPI / 72)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=plots.BOOK_DPI)
    ink = np.asarray(Image.open(buf).convert("L")) < 128
    rows = np.nonzero(ink.any(axis=1))[0]
    assert rows.size and abs((rows[-1] - rows[0] + 1) - 0.729 * m["min_font_px"]) <= 1.5
    plt.close(fig)


def test_check_rejects_a_wide_figure_and_small_fonts():
    fig, ax = plt.subplots(figsize=(11, 4), dpi=plots.BOOK_DPI)
    ax.plot([0, 1])
    with pytest.raises(ValueError, match="px wide"):
        plots.check_column_figure(fig)
    plt.close(fig)
    fig, ax = plots.column_figure()
    ax.set_xlabel("tiny", fontsize=5)
    with pytest.raises(ValueError, match="'tiny' is 6.9 px"):
        plots.check_column_figure(fig)
    plt.close(fig)
