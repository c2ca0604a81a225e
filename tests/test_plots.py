"""jibcrane_core.book.plots: column figures, their measured width and font size as stored."""
import base64
import io

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest
from PIL import Image

from jibcrane_core.book import plots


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


def _two_panel(xlabel_size=None):
    fig, (a, b) = plots.column_figure(1, 2)
    for ax in (a, b):
        ax.plot(np.linspace(0, 1, 3001), np.linspace(0, 1, 3001) ** 2, label="line")
        ax.set_xlabel("time [s]", fontsize=xlabel_size); ax.set_ylabel("$x_p$ [m]")
        ax.legend()
    return fig


def test_glue_figure_checks_the_png_it_makes():
    # Outside IPython: the PNG of savefig (tight box); its width is checked against the
    # layout-based measurement of figure_metrics and the decoded image.
    fig = _two_panel()
    ref = plots.figure_metrics(fig)
    img = _png(fig)
    m = plots.glue_figure("x", fig)
    assert abs(m["width_px"] - img.shape[1]) < 0.5 and abs(m["height_px"] - img.shape[0]) < 0.5
    assert abs(m["width_px"] - ref["width_px"]) <= 2
    assert m["min_font_px"] == pytest.approx(ref["min_font_px"])
    assert not plt.fignum_exists(fig.number)  # closed
    wide = plt.figure(figsize=(11, 4), dpi=plots.BOOK_DPI)
    wide.add_subplot().plot([0, 1])
    with pytest.raises(ValueError, match="px wide"):
        plots.glue_figure("x", wide)
    with pytest.raises(ValueError, match="'time \\[s\\]' is 6.9 px"):
        plots.glue_figure("x", _two_panel(xlabel_size=5))


def test_glue_figure_stores_what_glue_of_the_figure_stores():
    # In an IPython shell: the glued bundle is the one myst_nb.glue(name, fig) stores.
    from IPython.core.interactiveshell import InteractiveShell
    from IPython.utils.capture import capture_output
    from myst_nb import glue

    shell = InteractiveShell.instance()
    from IPython.core.pylabtools import select_figure_formats

    select_figure_formats(shell, {"png"}, bbox_inches="tight")  # what the inline backend does
    try:
        fig = _two_panel()
        with capture_output() as ref:
            glue("name", fig, display=False)
        with capture_output() as got:
            m = plots.glue_figure("name", fig)
    finally:
        InteractiveShell.clear_instance()
    (r,), (g,) = ref.outputs, got.outputs
    assert g.data == r.data and g.metadata == r.metadata
    png = r.data["application/papermill.record/image/png"]
    png = base64.b64decode(png) if isinstance(png, str) else png
    assert m["png_bytes"] == len(png)
    assert m["width_px"] == Image.open(io.BytesIO(png)).size[0]


def test_latex_matrix_typesets_the_numbers():
    """latex_matrix: one row per matrix row, exact zeros as 0, a vector as a column."""
    latex_matrix = plots.latex_matrix
    assert latex_matrix([[2.5, -0.7], [0.0, 1e-3]]) == (
        r"\begin{bmatrix}2.5 & -0.7 \\ 0 & 0.001\end{bmatrix}")
    assert latex_matrix([25.0, 0.0]) == r"\begin{bmatrix}25 \\ 0\end{bmatrix}"
    # no e-notation in typeset math: a plant three decades away has entries 2.5e+04
    assert latex_matrix([25000.0, -1e-5]) == r"\begin{bmatrix}2.5\times10^{4} \\ -1\times10^{-5}\end{bmatrix}"
    with pytest.raises(ValueError, match="vector or a matrix"):
        latex_matrix(np.zeros((2, 2, 2)))


@pytest.mark.parametrize("lo, hi, expected", [
    (0.45, 2.1, ["0.5", "1", "2"]),                    # a decade or so: 1, 2, 5 × 10ⁿ
    (0.75, 1.9, ["0.8", "0.9", "1"]),                  # under half a decade: every digit
    (1e-4, 1e2, ["1 × 10⁻⁴", "0.001", "0.01", "0.1", "1", "10"]),  # wide: powers of ten
    (1e-7, 1e-5, ["1 × 10⁻⁷", "2 × 10⁻⁷", "5 × 10⁻⁷", "1 × 10⁻⁶"]),
])
def test_decimal_log_axis_labels_in_decimals_or_powers_of_ten(lo, hi, expected):
    fig, ax = plt.subplots()
    ax.loglog([1.0, 2.0], [lo, hi])
    ax.set_ylim(lo, hi)
    plots.decimal_log_axis(ax.yaxis)
    fig.canvas.draw()
    labels = [t.get_text() for t in ax.get_yticklabels() if t.get_text()
              and lo <= t.get_position()[1] <= hi]
    minor = [t.get_text() for t in ax.yaxis.get_minorticklabels() if t.get_text()]
    plt.close(fig)
    assert labels[:len(expected)] == expected and not minor
    assert not any("e" in label or "^" in label for label in labels)


@pytest.mark.parametrize("x, tex", [
    (5.5e-5, r"$5.5\times10^{-5}$"), (55.0, "$55$"), (5.5, "$5.5$"), (-0.0236, "$-0.024$"),
    (2.4e6, r"$2.4\times10^{6}$"), (1e-4, r"$1\times10^{-4}$"), (float("inf"), "–"),
])
def test_tex_number_typesets_the_words_form(x, tex):
    assert plots.tex_number(x) == tex
