"""The crane drawn moving: trolley, rope and load of simulated runs, side by side.

:func:`crane_animation` draws one panel per run (trolley at ``xi`` on the rail, the rope of
length ``l`` at the swing angle ``gamma``, the load at ``(xi - l sin(gamma), -l cos(gamma))``,
the position ``x_p`` of eq. (25)'s output up to the small-angle form) and returns a matplotlib
``FuncAnimation``; :func:`animation_html` embeds it in a page without a server
(``to_jshtml``: the frames as PNG inside the HTML, played by JavaScript), each frame stored
with a palette of :data:`PALETTE_COLOURS` colours (line art: a third of the bytes of a
true-colour PNG, so a column-wide animation stays small).
"""

from __future__ import annotations

import base64
import io
import re

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import FuncAnimation
from matplotlib.patches import Rectangle
from PIL import Image

from .plots import BOOK_DPI, COLUMN_WIDTH_IN

__all__ = ["load_position", "frame_indices", "crane_animation", "animation_html",
           "TITLE_PT", "LABEL_PT", "PALETTE_COLOURS"]

#: Font sizes of the panels' titles and of their axis labels and ticks [pt]: at
#: :data:`plots.BOOK_DPI` 13.9 px and 12.5 px, matplotlib's defaults in the book's other figures.
TITLE_PT, LABEL_PT = 10, 9


def load_position(xi, gamma, l):
    """The load's coordinates ``(x, y)`` below the trolley: ``(xi - l sin(gamma), -l cos(gamma))``
    (``y`` up, the rail at ``y = 0``)."""
    xi, gamma, l = (np.asarray(v, dtype=float) for v in (xi, gamma, l))
    return xi - l * np.sin(gamma), -l * np.cos(gamma)


def frame_indices(n_samples, n_frames):
    """``n_frames`` sample indices spread evenly over ``0 .. n_samples - 1`` (ends included)."""
    if n_samples < 1 or n_frames < 1:
        raise ValueError(f"n_samples and n_frames must be >= 1, got {n_samples}, {n_frames}")
    return np.unique(np.linspace(0, n_samples - 1, min(n_frames, n_samples)).round().astype(int))


class _Panel:
    """One run's artists: rail, trolley, rope, load, the trace of the load and the reference."""

    def __init__(self, ax, title, xi, gamma, l, reference, x_range, depth, colour="C0"):
        self.xi, self.gamma, self.l = xi, gamma, l
        self.x_load, self.y_load = load_position(xi, gamma, l)
        ax.set_title(title, fontsize=TITLE_PT)
        ax.set_xlim(*x_range)
        ax.set_ylim(-1.1 * depth, 0.15 * depth)
        ax.axhline(0.0, color="0.3", lw=2.0)  # the rail
        if reference is not None:
            ax.axvline(reference, color="0.6", ls=":", lw=1.2)
        # the axes are shared: only the outer panels label them
        if ax.get_subplotspec().is_last_row():
            ax.set_xlabel("position [m]", fontsize=LABEL_PT)
        if ax.get_subplotspec().is_first_col():
            ax.set_ylabel("height [m]", fontsize=LABEL_PT)
        ax.tick_params(labelsize=LABEL_PT)
        self.width = 0.08 * (x_range[1] - x_range[0])
        self.trolley = Rectangle((0, 0), self.width, 0.06 * depth, color=colour)
        ax.add_patch(self.trolley)
        (self.trace,) = ax.plot([], [], "-", color=colour, lw=0.8, alpha=0.5)
        (self.rope,) = ax.plot([], [], "-", color="k", lw=1.0)
        (self.load,) = ax.plot([], [], "o", color="C3", ms=8)

    def update(self, i):
        self.trolley.set_xy((self.xi[i] - self.width / 2, 0.0))
        self.rope.set_data([self.xi[i], self.x_load[i]], [0.0, self.y_load[i]])
        self.load.set_data([self.x_load[i]], [self.y_load[i]])
        self.trace.set_data(self.x_load[: i + 1], self.y_load[: i + 1])
        return self.trolley, self.rope, self.load, self.trace


def crane_animation(t, panels, *, reference=None, n_frames=80, interval_ms=None, ncols=2,
                    dpi=BOOK_DPI, height=None, colours=None):
    """The crane of each run moving, one panel per run, on one common scale.

    Parameters
    ----------
    t : (N,) array_like
        Sample times [s], common to the runs.
    panels : dict
        Title -> ``(xi, gamma, l)``: trolley position [m], swing angle [rad], rope length [m],
        each ``(N,)``.
    reference : float, optional
        The reference of the load position, drawn as a dotted vertical line.
    n_frames : int
        Frames of the animation (:func:`frame_indices`); ``interval_ms`` between them (default:
        real time).
    ncols, dpi, height :
        Layout: panels per row, resolution (default :data:`plots.BOOK_DPI`: the
        :data:`plots.COLUMN_WIDTH_IN` wide figure then fits the book's column unscaled, its
        texts at :data:`TITLE_PT`, :data:`LABEL_PT` as legible as the other figures') and figure
        height [in] (default 2.1 in per row).
    colours : dict, optional
        Title -> colour of that run's trolley and load trace (its design's colour,
        :data:`jibcrane_core.book.designs.COLOURS`); "C0" for a title not in it.

    Returns
    -------
    matplotlib.animation.FuncAnimation
        ``.panels`` holds the panels' artists (for tests), ``.frames`` the sample indices.
    """
    t = np.asarray(t, dtype=float)
    if not panels:
        raise ValueError("panels must name at least one run")
    runs = {k: tuple(np.asarray(v, dtype=float) for v in xgl) for k, xgl in panels.items()}
    for title, xgl in runs.items():
        if any(v.shape != t.shape for v in xgl):
            raise ValueError(f"panels[{title!r}]: xi, gamma, l must each have the shape of t")
    xs = np.concatenate([np.r_[x, load_position(x, g, l)[0]] for x, g, l in runs.values()]
                        + ([np.array([reference])] if reference is not None else []))
    pad = 0.1 * max(float(np.ptp(xs)), 0.1)
    x_range = (float(xs.min()) - pad, float(xs.max()) + pad)
    depth = max(float(np.max(l)) for _, _, l in runs.values())
    nrows = -(-len(runs) // ncols)
    fig, axes = plt.subplots(nrows, ncols, squeeze=False, dpi=dpi, layout="constrained",
                             sharex=True, sharey=True,
                             figsize=(COLUMN_WIDTH_IN, height or 2.1 * nrows))
    colours = colours or {}
    artists = [_Panel(ax, title, *xgl, reference, x_range, depth, colours.get(title, "C0"))
               for ax, (title, xgl) in zip(axes.flat, runs.items())]
    for ax in list(axes.flat)[len(runs):]:
        ax.set_axis_off()
    clock = fig.suptitle("", fontsize=TITLE_PT)
    frames = frame_indices(len(t), n_frames)
    if interval_ms is None:
        interval_ms = 1e3 * (t[-1] - t[0]) / max(len(frames) - 1, 1) if len(t) > 1 else 100.0

    def update(i):
        clock.set_text(f"t = {t[i]:.1f} s")
        return [a for p in artists for a in p.update(i)] + [clock]

    # The layout is solved at the first frame's draw and kept: every frame has the same
    # artists' extents, and the solver would otherwise redo it each frame (a third of the time).
    fig.canvas.mpl_connect("draw_event", lambda event: fig.set_layout_engine("none"))
    anim = FuncAnimation(fig, update, frames=frames, interval=interval_ms, blit=False)
    anim.panels, anim.frames, anim.update = artists, frames, update
    plt.close(fig)
    return anim


#: Colours of each embedded frame's palette: a few colours of lines and patches and the
#: antialiased shades between them and the white background.
PALETTE_COLOURS = 64

#: An embedded frame of ``to_jshtml``: base64 with a backslash-newline every 76 characters.
_FRAME = re.compile(r'(data:image/png;base64,)([A-Za-z0-9+/=\\\n]+)(")')


def _palette_png(data):
    """A base64 PNG re-encoded with an adaptive palette of :data:`PALETTE_COLOURS` colours."""
    image = Image.open(io.BytesIO(base64.b64decode(data.replace("\\\n", ""))))
    out = io.BytesIO()
    image.convert("RGB").quantize(PALETTE_COLOURS).save(out, format="png", optimize=True)
    return base64.b64encode(out.getvalue()).decode("ascii")


def animation_html(anim):
    """The animation as self-contained HTML (JavaScript player, frames as embedded PNG with a
    palette of :data:`PALETTE_COLOURS` colours)."""
    html = anim.to_jshtml(default_mode="once")
    return _FRAME.sub(lambda m: m.group(1) + _palette_png(m.group(2)) + m.group(3), html)
