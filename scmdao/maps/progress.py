"""The progress lines of a map on stdout, without a live display: points done, failed, time left."""

import sys

import numpy as np


def _fmt_time(s):
    return f'{s:.0f} s' if s < 120 else f'{s / 60:.1f} min'


def progress_printer(stream=None, every=5.0):
    """
    A `MapDriver` progress callback: points done, failures, elapsed time and time left.

    Parameters
    ----------
    stream : file or None
        Where to print (default stdout).
    every : float
        Minimum seconds between two lines (the last point always prints).

    Returns
    -------
    callable
        ``progress(done, failed, total, elapsed)``.
    """
    last = [-np.inf]

    def progress(done, failed, total, elapsed):
        if elapsed - last[0] < every and done < total:
            return
        last[0] = elapsed
        left = elapsed / done * (total - done) if done else float('nan')
        print(
            f'  map: {done}/{total} points, {failed} failed, {_fmt_time(elapsed)} elapsed, '
            f'about {_fmt_time(left)} left',
            file=stream or sys.stdout,
            flush=True,
        )

    return progress
