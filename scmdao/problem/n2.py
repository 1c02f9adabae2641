"""The N2 diagram of a set-up problem, as `run_study`, `run_sweep` and ``scmdao n2`` write it."""

import openmdao.api as om

from scmdao.core.paths import inside


def write_n2(prob, n2_dir, name):
    """
    Write the N2 diagram of a set-up problem to ``n2_dir/<name>.html``.

    Parameters
    ----------
    prob : om.Problem
        The problem (after ``final_setup``).
    n2_dir : str or Path
        Output directory (created).
    name : str
        File stem and title.

    Returns
    -------
    Path
        The file written (under MPI: by the problem's rank 0; call it on every rank).
    """
    target = inside(n2_dir, f'{name}.html', option='--n2-dir')
    target.parent.mkdir(parents=True, exist_ok=True)
    om.n2(prob, outfile=str(target), show_browser=False, title=f'scmdao: {name}')
    return target
