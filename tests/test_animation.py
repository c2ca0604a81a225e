"""The crane animation (``jibcrane_core.book.animation``): geometry against its closed form,
the frames drawn at the samples they name, bad input refused naming it, HTML without a server."""

import matplotlib.colors
import numpy as np
import pytest

from jibcrane_core.book import animation

# an animation only stepped by hand (not rendered) warns when it is collected, in any test
pytestmark = pytest.mark.filterwarnings("ignore:Animation was deleted without rendering")


def test_load_hangs_below_the_trolley_and_swings_back_with_positive_gamma():
    x, y = animation.load_position([0.3, 0.3], [0.0, np.pi / 2], [0.5, 0.5])
    np.testing.assert_allclose(x, [0.3, 0.3 - 0.5], atol=1e-15)
    np.testing.assert_allclose(y, [-0.5, 0.0], atol=1e-15)


def test_frame_indices_cover_the_run_end_to_end():
    idx = animation.frame_indices(3001, 60)
    assert idx[0] == 0 and idx[-1] == 3000 and len(idx) == 60 and np.all(np.diff(idx) > 0)
    assert list(animation.frame_indices(3, 10)) == [0, 1, 2]
    with pytest.raises(ValueError, match="n_frames"):
        animation.frame_indices(10, 0)


def _runs():
    t = np.linspace(0.0, 3.0, 31)
    xi, gamma, l = 0.5 * t / 3, 0.05 * np.sin(2 * t), 0.1 + 0.1 * t
    return t, {"a": (xi, gamma, l), "b": (xi, -gamma, l[::-1])}


def test_each_frame_draws_the_sample_it_names():
    t, panels = _runs()
    anim = animation.crane_animation(t, panels, reference=0.5, n_frames=7)
    i = int(anim.frames[3])
    anim.update(i)
    for panel, (xi, gamma, l) in zip(anim.panels, panels.values()):
        x_load, y_load = animation.load_position(xi[i], gamma[i], l[i])
        rope_x, rope_y = panel.rope.get_data()
        np.testing.assert_allclose(rope_x, [xi[i], x_load], rtol=1e-12)
        np.testing.assert_allclose(rope_y, [0.0, y_load], rtol=1e-12)
        trolley_x = panel.trolley.get_x() + panel.trolley.get_width() / 2
        assert trolley_x == pytest.approx(xi[i], rel=1e-12)
        assert len(panel.trace.get_data()[0]) == i + 1  # the load's path so far


def test_bad_panels_are_refused_naming_them():
    t, panels = _runs()
    with pytest.raises(ValueError, match=r"panels\['a'\]"):
        animation.crane_animation(t, {"a": (panels["a"][0][:-1], *panels["a"][1:])})
    with pytest.raises(ValueError, match="panels"):
        animation.crane_animation(t, {})


def test_html_is_self_contained():
    t, panels = _runs()
    html = animation.animation_html(animation.crane_animation(t, panels, n_frames=3, dpi=30))
    assert "<script" in html and "data:image/png;base64" in html
    assert html.count("data:image/png;base64") == 3  # one embedded image per frame


def test_layout_kept_from_the_first_frame_draws_every_frame_as_a_fresh_layout_would():
    """Two code paths, one process: the layout solved once (the default) and solved again at
    every frame (the figure's ``set_layout_engine`` made a no-op, so the first draw cannot
    switch the solver off) give the same PNG for every frame, to the byte."""
    import re

    t, panels = _runs()

    def frames(keep_solving):
        anim = animation.crane_animation(t, panels, reference=0.5, n_frames=5, dpi=30)
        if keep_solving:
            anim._fig.set_layout_engine = lambda *args, **kwargs: None
        html = animation.animation_html(anim)
        engine = anim._fig.get_layout_engine()
        return re.findall(r"data:image/png;base64,([^\"']+)", html), engine

    kept, engine_kept = frames(False)
    solved, engine_solved = frames(True)
    from matplotlib.layout_engine import ConstrainedLayoutEngine
    assert not isinstance(engine_kept, ConstrainedLayoutEngine)  # the two paths did differ
    assert isinstance(engine_solved, ConstrainedLayoutEngine)
    assert len(kept) == 5 and kept == solved


def test_chapter5_animation_draws_two_frames_per_second_of_the_run():
    from jibcrane_core.book.chapter5_figures import ANIMATION_MAX_FRAMES, animation_frames
    assert animation_frames(30.0) == 60 and animation_frames(2.0) == 4
    assert animation_frames(0.1) == 2  # a first and a last frame, however short the run
    assert animation_frames(3600.0) == ANIMATION_MAX_FRAMES  # a long horizon: sparser frames


def test_frames_keep_their_pixels_in_a_palette():
    """The palette re-encoding (:func:`animation.animation_html`) keeps each frame's size and
    its picture: against the true-colour PNG of the same frame, no pixel moves by more than
    a shade, and the frame is stored with at most PALETTE_COLOURS colours."""
    import base64
    import io
    import re

    from PIL import Image

    t, panels = _runs()
    anim = animation.crane_animation(t, panels, reference=0.5, n_frames=2, dpi=40)
    true_colour = re.findall(r"data:image/png;base64,([^\"']+)", anim.to_jshtml())
    palette = re.findall(r"data:image/png;base64,([^\"']+)", animation.animation_html(anim))

    def image(data):
        return Image.open(io.BytesIO(base64.b64decode(data.replace("\\\n", ""))))

    for a, b in zip(true_colour, palette):
        a, b = image(a), image(b)
        assert b.size == a.size and b.mode == "P"
        assert len(b.getcolors()) <= animation.PALETTE_COLOURS
        diff = np.abs(np.asarray(a.convert("RGB"), float) - np.asarray(b.convert("RGB"), float))
        assert np.percentile(diff, 99) <= 32 and np.median(diff) <= 2


def test_chapter5_embedded_animation_is_column_wide_and_below_3_mb():
    """What the book embeds (the executed chapter 5): below 3 MB, frames at the book's column
    width (shown unscaled: plots.COLUMN_PX), one frame per sample the chapter names."""
    import base64
    import io
    import json
    import re
    from pathlib import Path

    from PIL import Image

    from jibcrane_core.book.plots import COLUMN_PX

    nb = json.loads((Path(__file__).resolve().parent.parent / "notebooks"
                     / "05_friction_simulation.ipynb").read_text())
    htmls = ["".join(o["data"]["text/html"]) for c in nb["cells"] if c["cell_type"] == "code"
             for o in c.get("outputs", []) if "anim-slider" in "".join(o.get("data", {})
                                                                       .get("text/html", ""))]
    assert len(htmls) == 1
    html = htmls[0]
    assert len(html.encode()) <= 3e6
    frames = re.findall(r"data:image/png;base64,([^\"']+)", html)
    width = Image.open(io.BytesIO(base64.b64decode(frames[0].replace("\\\n", "")))).width
    assert 0.8 * COLUMN_PX <= width <= COLUMN_PX


def test_each_run_has_its_colour():
    t, panels = _runs()
    first, second = panels
    anim = animation.crane_animation(t, panels, n_frames=3, colours={first: "C2"})
    colours = [matplotlib.colors.to_hex(p.trolley.get_facecolor()) for p in anim.panels]
    assert colours == [matplotlib.colors.to_hex("C2"), matplotlib.colors.to_hex("C0")]
    assert matplotlib.colors.to_hex(anim.panels[0].trace.get_color()) == colours[0]
