"""Schematic of a model's topology: masses as boxes, springs and dampers, the seat below.

The drawing exists so that a user can check the connectivity a model file declares.
Rows follow the graph depth from the seat (the longest chain of links ``lower ->
upper``), so every link points upwards and parallel load paths sit side by side.
"""

from __future__ import annotations

import textwrap

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import FancyBboxPatch

from seatfit.models import SEAT, Model
from seatfit.reports._figure import new_figure

# Drawing units: one box is BOX_W x BOX_H; boxes in a row are SEPARATION apart and
# rows ROW_HEIGHT apart, which leaves room for a spring and a damper side by side.
BOX_W, BOX_H = 1.2, 0.55
SEPARATION = 1.6
ROW_HEIGHT = 1.7
HALF_GAP = 0.17  # distance of the spring and of the damper from the link's axis
ELEMENT_LENGTH = 1.0  # length of a drawn spring or damper
MIN_HALF_WIDTH = 2.2  # narrowest drawing, so a chain does not crop the title
INCH_PER_UNIT = 0.75
INK = "0.15"


def schematic_layout(model: Model) -> dict[str, tuple[float, int]]:
    """Position ``(x, row)`` of every segment; the seat is row 0 at x = 0.

    ``row`` is the longest chain of links from the seat (links run ``lower`` to
    ``upper``), so each link goes up at least one row. ``x`` is the mean position of the
    segment's neighbours in lower rows, spread so that boxes in a row do not overlap.
    """
    row = {s: 1 for s in model.segments}
    row[SEAT] = 0
    # Longest path by repeated relaxation; the cap of n passes keeps a file whose
    # lower/upper labels form a cycle from looping forever.
    for _ in range(model.dof):
        for link in model.links:
            row[link.upper] = max(row[link.upper], row[link.lower] + 1)
    x = {SEAT: 0.0}
    for r in range(1, max(row.values()) + 1):
        nodes = [s for s in model.segments if row[s] == r]
        wanted = {}
        for s in nodes:
            below = [
                x[other]
                for link in model.links
                for this, other in ((link.upper, link.lower), (link.lower, link.upper))
                if this == s and other in x
            ]
            wanted[s] = float(np.mean(below)) if below else 0.0
        order = sorted(nodes, key=lambda s: (wanted[s], model.segments.index(s)))
        placed = []
        for s in order:
            placed.append(wanted[s] if not placed else max(wanted[s], placed[-1] + SEPARATION))
        shift = np.mean([wanted[s] for s in order]) - np.mean(placed)
        x.update({s: p + shift for s, p in zip(order, placed, strict=True)})
    return {s: (float(x[s]), row[s]) for s in model.segments}


def schematic_figure(model: Model) -> Figure:
    """The model drawn as boxes (segments), springs and dashpots (links) on the seat."""
    layout = schematic_layout(model)
    xs = [x for x, _ in layout.values()]
    middle = (min(xs) + max(xs)) / 2
    half_width = max((max(xs) - min(xs)) / 2 + BOX_W, MIN_HALF_WIDTH)
    left, right = middle - half_width, middle + half_width
    top = max(r for _, r in layout.values()) * ROW_HEIGHT + BOX_H / 2 + 0.1
    bottom = -0.45
    # Equal aspect: size the figure like the drawing, plus room for the title.
    figure = new_figure(INCH_PER_UNIT * (right - left), INCH_PER_UNIT * (top - bottom) + 0.5)
    ax = figure.add_subplot()
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_xlim(left, right)
    ax.set_ylim(bottom, top)
    ax.set_title(textwrap.fill(model.title, 50), fontsize=8.5)

    _draw_seat(ax, left + 0.2, right - 0.2)
    for link in model.links:
        _draw_link(ax, layout, link.lower, link.upper)
    for segment, (x, r) in layout.items():
        y = r * ROW_HEIGHT
        ax.add_patch(
            FancyBboxPatch(
                (x - BOX_W / 2, y - BOX_H / 2),
                BOX_W,
                BOX_H,
                boxstyle="round,pad=0,rounding_size=0.08",
                facecolor="#dbe7f3",
                edgecolor=INK,
                linewidth=1.2,
                zorder=3,
            )
        )
        ax.text(
            x,
            y,
            textwrap.fill(segment.replace("_", " "), 12),
            ha="center",
            va="center",
            fontsize=7.5,
            zorder=4,
        )
    return figure


def _draw_seat(ax, left: float, right: float) -> None:
    ax.plot([left, right], [0, 0], color=INK, linewidth=2.0)
    for x in np.arange(left, right, 0.18):
        ax.plot([x, x - 0.15], [0, -0.15], color=INK, linewidth=0.8)
    ax.text(right, -0.3, "seat", ha="right", va="top", fontsize=8)


def _draw_link(ax, layout, lower: str, upper: str) -> None:
    """A spring and a damper in parallel from the top of ``lower`` to the base of ``upper``."""
    x_up, r_up = layout[upper]
    top = np.array([x_up, r_up * ROW_HEIGHT - BOX_H / 2])
    if lower == SEAT:
        bottom = np.array([x_up, 0.0])
    else:
        x_low, r_low = layout[lower]
        # Anchor each end towards the other node, so links leaving one box diverge.
        reach = 0.3 * BOX_W
        bottom = np.array(
            [x_low + np.clip(x_up - x_low, -reach, reach), r_low * ROW_HEIGHT + BOX_H / 2]
        )
        top[0] = x_up + np.clip(x_low - x_up, -reach, reach)
    length = float(np.hypot(*(top - bottom)))
    along = (top - bottom) / length
    normal = np.array([-along[1], along[0]])
    # The spring and the damper keep their size; a long link gets straight leads.
    size = min(length, ELEMENT_LENGTH)
    start = (length - size) / 2

    def draw(s, n):
        """Polyline at distances ``s`` along the link and offsets ``n`` across it."""
        pts = bottom + np.outer(s, along) + np.outer(n, normal)
        ax.plot(pts[:, 0], pts[:, 1], color=INK, linewidth=1.0, zorder=2)

    def at(u):
        """Distance along the link of the fraction ``u`` of the element."""
        return start + np.asarray(u, dtype=float) * size

    bar = np.array([-HALF_GAP, HALF_GAP])
    draw([0, 0], bar)
    draw([length, length], bar)
    # Spring on one side of the axis: leads, then a zigzag over the middle of the element.
    teeth = 8
    s = np.concatenate([[0], at(np.linspace(0.2, 0.8, teeth + 1)), [length]])
    zigzag = 0.07 * np.concatenate([[0, 0], (-1.0) ** np.arange(teeth - 1), [0, 0]])
    draw(s, zigzag - HALF_GAP)
    # Damper on the other side: a cylinder on the lower end, a piston from the upper.
    w = 0.07
    draw([0, at(0.35)], [HALF_GAP, HALF_GAP])
    draw(at([0.62, 0.35, 0.35, 0.62]), HALF_GAP + np.array([-w, -w, w, w]))
    draw([length, at(0.5)], [HALF_GAP, HALF_GAP])
    draw(at([0.5, 0.5]), HALF_GAP + np.array([-0.8 * w, 0.8 * w]))
