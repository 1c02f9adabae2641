"""Marks shared by the plots of a study and of its front."""

import numpy as np


def mark_on_axis(ax, x, label=None, color='red', height=0.03, ms=7, mew=1.8, zorder=5):
    """Crosses along the bottom of a panel at abscissae ``x`` (points that have no value)."""
    x = np.asarray(x, dtype=float)
    if x.size == 0:
        return
    ax.plot(
        x,
        np.full(x.size, height),
        'x',
        color=color,
        ms=ms,
        mew=mew,
        transform=ax.get_xaxis_transform(),
        clip_on=False,
        label=label,
        zorder=zorder,
    )
