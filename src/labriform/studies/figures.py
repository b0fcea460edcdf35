"""Figure helpers of the studies: paper-style axes, units converted at the edge (cm/s, %, deg).

Study modules draw their own figures with these helpers; nothing in the core imports this.
"""

from __future__ import annotations

import matplotlib as mpl
from matplotlib.figure import Figure

from ..params import Body

__all__ = ["figure", "speed_axis_bl", "JOINT_STYLE", "finish", "save"]

#: line style per joint preset (colour, marker), consistent across figures
JOINT_STYLE = {
    "JF1": dict(color="C0", marker="o"),
    "JF2": dict(color="C1", marker="s"),
    "JF3": dict(color="C2", marker="^"),
    "JF4": dict(color="C3", marker="D"),
    "rigid": dict(color="0.3", marker="x"),
}

_RC = {"font.size": 9, "axes.titlesize": 10, "axes.labelsize": 9, "legend.fontsize": 8,
       "axes.grid": True, "grid.alpha": 0.3, "lines.linewidth": 1.4, "lines.markersize": 4}


def figure(nrows: int = 1, ncols: int = 1, size=(6.4, 4.0)):
    """A constrained-layout figure with a grid of axes (``axes[row][col]``).

    The figure is not registered with pyplot, so it is freed with its last reference.
    """
    with mpl.rc_context(_RC):
        fig = Figure(figsize=size, layout="constrained", dpi=110)
        axes = fig.subplots(nrows, ncols, squeeze=False)
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=8)
    return fig, axes


def speed_axis_bl(ax, body_length: float = Body().length):
    """A right-hand y axis in body lengths per second for an axis plotted in cm/s."""
    sec = ax.secondary_yaxis("right", functions=(lambda v: v / (100.0 * body_length),
                                                 lambda b: b * 100.0 * body_length))
    sec.set_ylabel(f"speed (BL/s, BL = {100 * body_length:g} cm)", fontsize=9)
    sec.tick_params(labelsize=8)
    return sec


def finish(fig, title: str):
    """Set the figure's title."""
    fig.suptitle(title, fontsize=10)
    return fig


def save(fig, stem) -> tuple[list[str], bytes]:
    """Write ``stem.png`` (150 dpi) and ``stem.svg``; returns the paths and the PNG bytes."""
    import io
    paths = [f"{stem}.png", f"{stem}.svg"]
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=150)
    png = buf.getvalue()
    with open(paths[0], "wb") as fh:
        fh.write(png)
    # the SVG keeps the layout just computed for the PNG (the same in points): the
    # constrained layout's second pass was ~40 % of the report's figure time
    if fig.get_layout_engine() is not None:
        fig.set_layout_engine("none")
    fig.savefig(paths[1], format="svg")
    return paths, png
