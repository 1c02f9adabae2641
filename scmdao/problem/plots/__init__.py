"""
Plots of a study: the optimization history and the vehicle, to scale; they only read and draw.

`plot_history` (`history_plot`) draws the reference's Figs. 10 to 12 (objective, constraints and
design variables against the driver iteration) from ``cases.sql`` alone (`history_data`).
`plot_configuration` (`configuration_plot`) draws the nominal vehicle and the last successful
recorded design in side view and in section at the fins, each in its steady cavity at level
trim, from the figure data the study stored in ``summary.json``
(`scmdao.problem.figure_data`). `write_plots` writes both.
"""

from pathlib import Path

from scmdao.problem.figure_data import stored_figures
from scmdao.problem.plots.configuration_plot import plot_configuration
from scmdao.problem.plots.history_data import history_data
from scmdao.problem.plots.history_plot import plot_history
from scmdao.problem.plots.markers import mark_on_axis

__all__ = ['history_data', 'mark_on_axis', 'plot_configuration', 'plot_history', 'write_plots']


def write_plots(cases_sql, out_dir=None):
    """
    Write ``history.png`` and ``configuration.png`` of a study's recorder file.

    Parameters
    ----------
    cases_sql : str or Path
        The recorder file (``DIR/cases.sql``); the figure data is read from ``DIR/summary.json``.
    out_dir : str, Path or None
        Output directory (created); default the directory of the recorder file.

    Returns
    -------
    list of Path
        The two files written.

    Raises
    ------
    InputError
        If the folder holds no figure data (a study of an older scmdao): before any file is
        written.
    """
    cases_sql = Path(cases_sql)
    stored = stored_figures(cases_sql)
    out = Path(out_dir) if out_dir is not None else cases_sql.parent
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / 'history.png', out / 'configuration.png']
    plot_history(cases_sql, paths[0])
    plot_configuration(cases_sql, paths[1], stored)
    return paths
