"""
Recorder files of serial and MPI runs, read as one.

A serial run records ``DIR/cases.sql``. A run on K MPI ranks whose driver spreads its points
over the ranks (``run_parallel``) records ``DIR/cases.sql_<rank>`` on every rank that evaluated
points, plus ``DIR/cases.sql_meta`` (the metadata). The functions here take either form by the
same name, ``DIR/cases.sql``, so that readers, plots and summaries do not need to know how the
run was made.
"""

import re
from pathlib import Path

import openmdao.api as om

#: Order of the stages of a RandomRestart run (the prefix of its case names).
STAGE_ORDER = ('', 'unconstrained', 'check', 'search', 'restricted', 'final')


def recorder_files(path):
    """
    The recorder files behind a name: ``path`` itself, or its per-rank files ``path_<rank>``.

    Parameters
    ----------
    path : str or Path
        ``DIR/cases.sql`` (either kind of run) or one per-rank file.

    Returns
    -------
    list of Path
        The files holding cases, by rank.
    """
    path = Path(path)
    if path.is_file() and not path.name.endswith('_meta'):
        return [path]
    ranks = sorted(
        (
            p
            for p in path.parent.glob(f'{path.name}_*')
            if re.fullmatch(r'\d+', p.name[len(path.name) + 1 :])
        ),
        key=lambda p: int(p.name.rsplit('_', 1)[1]),
    )
    if not ranks:
        raise FileNotFoundError(f'no recorder file {path} nor per-rank files {path}_<rank>')
    return ranks


def new_recording_dir(out, comm=None, clear=True):
    """
    Make the output directory of a run and remove the recorder files of an earlier run.

    Stale files would be read with the new ones (a serial ``cases.sql`` is preferred to per-rank
    files, and per-rank files of another rank count are merged). Under MPI rank 0 does it and
    every rank waits for it.

    Parameters
    ----------
    out : Path
        The directory.
    comm : MPI.Comm or None
        The run's communicator (None: serial).
    clear : bool
        Remove ``out/cases.sql*`` (not for a resumed run, which renames the old file itself).
    """
    if comm is None or comm.rank == 0:
        out.mkdir(parents=True, exist_ok=True)
        if clear:
            for old in out.glob('cases.sql*'):
                old.unlink()
    if comm is not None:
        comm.barrier()


def case_stage(case_name):
    """Stage prefix of a case name: 'search_rank0:RandomRestart_SLSQP|7' -> 'search'."""
    m = re.match(r'^(.*?)_?rank\d+:', case_name)
    if m:
        return m.group(1)
    return case_name.split(':', 1)[0] if ':' in case_name else ''


def case_iteration(case_name):
    """The driver iteration at the end of a case name ('...|7' -> 7), or -1."""
    m = re.search(r'\|(\d+)$', case_name)
    return int(m.group(1)) if m else -1


def driver_cases(path):
    """
    The driver cases of a serial or MPI run in the order a serial run records them.

    Parameters
    ----------
    path : str or Path
        ``DIR/cases.sql`` (or the stem of per-rank files).

    Returns
    -------
    tuple
        ``(reader, cases)``: the reader of the first file (for the metadata) and the cases,
        ordered by the counter in a single file; merged from several files by stage (in
        `STAGE_ORDER`) and then iteration number.
    """
    files = recorder_files(path)
    readers = [om.CaseReader(str(f)) for f in files]
    if len(readers) == 1:
        cases = sorted(readers[0].get_cases('driver', recurse=False), key=lambda c: c.counter)
    else:
        cases = [c for r in readers for c in r.get_cases('driver', recurse=False)]

        def key(c):
            # a run_driver(case_prefix=...) prefix comes before the stage: 'pfx_search'
            stage = case_stage(c.name).rsplit('_', 1)[-1]
            order = STAGE_ORDER.index(stage) if stage in STAGE_ORDER else len(STAGE_ORDER)
            return order, case_iteration(c.name)

        cases.sort(key=key)
    if not cases:
        raise ValueError(f'{path}: no driver cases recorded')
    return readers[0], cases
