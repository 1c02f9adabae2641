"""
Bounds on the work a request starts: soft limits that ask for ``--yes``, hard ones that refuse.

Every size that multiplies the run time or the memory of a run is checked before anything
starts, against two limits (`LIMITS`, documented in docs/studies.md, "Limits"):

- above its **soft** limit a request is refused unless it says so (``--yes`` on the command
  line, ``allow_large=True`` in the API: `scmdao.api.run_map`, ``run_study``, ``run_sweep``,
  ``run_front``), and a run allowed past it prints its estimate of time and memory on one line
  before it starts;
- above its **hard** limit nothing starts, whatever is said: beyond it the run would take days
  or more memory than the machine has.

The estimates are of one run on one core of the 2-core machine these limits were measured on
(docs/studies.md gives the measurements); MPI ranks divide a map's time. The hard limits are also
checked where a size is read (a case file, `scmdao.api.maneuver`), since nothing would ever need
more.
"""

import sys
from dataclasses import dataclass

from scmdao.core.errors import InputError, integer


@dataclass(frozen=True)
class Limit:
    """
    The limits of one size.

    Attributes
    ----------
    what : str
        What is counted, for messages (``map grid points``).
    soft, hard : int
        Above ``soft`` a run needs ``--yes``; above ``hard`` none starts.
    seconds : float
        Estimated wall time of one unit (s), one core.
    megabytes : float
        Estimated memory of one unit (MB), on top of ``base_megabytes``.
    base_megabytes : float
        Memory of the process before the first unit (MB).
    exponent : float
        The time grows as ``seconds * value ** exponent``.
    per : str
        What the estimate is of, when not the whole run (`` per maneuver solve``).
    """

    what: str
    soft: int
    hard: int
    seconds: float
    megabytes: float = 0.0
    base_megabytes: float = 400.0
    exponent: float = 1.0
    per: str = ''


#: The limits, by name. The costs are measured on the nominal and the cases of ``cases/``
#: (docs/studies.md, "Limits").
LIMITS = {
    'map_points': Limit('map grid points', 2_500, 40_000, 1.2, 0.02),
    # one maneuver solve of about 150 IPOPT iterations: 1.5 s at N = 40, growing as N^1.6
    # (0.095 s per iteration at N = 160); 170 MB and 0.2 MB per interval
    'intervals': Limit(
        'maneuver grid intervals', 200, 1_000, 0.0041, 0.2, 170.0, 1.6, ' per maneuver solve'
    ),
    'sweep': Limit('T_max values of a sweep', 20, 100, 150.0),
    'front': Limit('T_max values of a front', 20, 100, 300.0),
    'max_samples': Limit('random-search samples (driver.max_samples)', 500, 10_000, 2.0),
    'search_batch': Limit('samples per search batch (driver.search_batch)', 500, 10_000, 2.0),
    'n_samples': Limit('GlobalSearch samples (driver.n_samples)', 1_024, 16_384, 0.5),
    'n_screen': Limit('GlobalSearch screened samples (driver.n_screen)', 64, 1_024, 2.0),
    'n_starts': Limit('GlobalSearch local runs (driver.n_starts)', 16, 128, 120.0),
    'starts': Limit('converged maneuver starts (starts)', 20, 20, 2.0),
    'start_load_factors': Limit('maneuver start guesses (start_load_factors)', 20, 20, 2.0),
}

YES = '--yes (allow_large=True in the API)'
_announced = set()


def _duration(seconds):
    if seconds < 120:
        return f'{seconds:.0f} s'
    if seconds < 7200:
        return f'{seconds / 60:.0f} min'
    if seconds < 3 * 86400:
        return f'{seconds / 3600:.1f} h'
    return f'{seconds / 86400:.0f} days'


def estimate(name, value, ranks=1):
    """
    The estimated time and memory of a run of ``value`` units, in words.

    Parameters
    ----------
    name : str
        A key of `LIMITS`.
    value : int
        The size.
    ranks : int
        Processes sharing the work (a map's MPI ranks).

    Returns
    -------
    str
        ``about T and M GB``.
    """
    lim = LIMITS[name]
    seconds = lim.seconds * value**lim.exponent / max(ranks, 1)
    memory = (lim.base_megabytes + lim.megabytes * value) / 1024
    return f'about {_duration(seconds)} and {memory:.1f} GB{lim.per}'


def check(name, value, key, allow_large=False, hard_only=False, ranks=1):
    """
    A size checked against its limits before anything starts.

    Parameters
    ----------
    name : str
        A key of `LIMITS`.
    value : int
        The size (an integer).
    key : str
        The option or argument that set it, for the message.
    allow_large : bool
        Allow a size above the soft limit (``--yes``); it is then announced on stderr.
    hard_only : bool
        Check the hard limit only (where a size is read, not where a run starts).
    ranks : int
        Processes sharing the work, for the estimate.

    Returns
    -------
    int
        The size.

    Raises
    ------
    InputError
        Above the hard limit, or above the soft limit without ``allow_large``.
    """
    lim = LIMITS[name]
    value = integer(key, value, minimum=0)
    if value > lim.hard:
        raise InputError(
            f'{key} = {value} is above the hard limit of {lim.hard} {lim.what} '
            f'({estimate(name, value, ranks)}); nothing was started; allowed: at most {lim.hard}'
        )
    if value > lim.soft and not hard_only:
        if not allow_large:
            raise InputError(
                f'{key} = {value} is above the soft limit of {lim.soft} {lim.what} '
                f'({estimate(name, value, ranks)}); allowed: at most {lim.soft}, or up to '
                f'{lim.hard} with {YES}'
            )
        line = (
            f'scmdao: large run: {key} = {value} {lim.what} (soft limit {lim.soft}), '
            f'{estimate(name, value, ranks)}; starting it as asked'
        )
        if line not in _announced:  # once per process (a sweep's points are checked again)
            _announced.add(line)
            print(line, file=sys.stderr, flush=True)
    return value


#: The driver options of a case that `check_case_work` bounds.
DRIVER_SIZES = ('max_samples', 'search_batch', 'n_samples', 'n_screen', 'n_starts')


def check_case_work(case, allow_large=False, hard_only=False):
    """
    The sizes of a case checked: its maneuver grid, its sweep and its driver's samples.

    Parameters
    ----------
    case : Case
        The case.
    allow_large, hard_only : bool
        As in `check`.
    """
    from scmdao.core.errors import InputTypeError

    man = case.maneuver or {}
    if 'intervals' in man:
        check(
            'intervals', man['intervals'], 'constraints.maneuver.intervals', allow_large, hard_only
        )
    if case.sweep is not None:
        if not isinstance(case.sweep, (list, tuple)):
            raise InputTypeError(f'case.sweep = {case.sweep!r:.80} must be a list of times')
        check('sweep', len(case.sweep), 'sweep.max_time (its length)', allow_large, hard_only)
    driver = case.driver if isinstance(case.driver, dict) else {}
    for key in DRIVER_SIZES:
        if key in driver:
            check(key, driver[key], f'driver.{key}', allow_large, hard_only)
