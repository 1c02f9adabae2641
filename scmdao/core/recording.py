"""
Recorder files of serial and MPI runs, read as one; the recorders and reports of a run.

A serial run records ``DIR/cases.sql``. A run on K MPI ranks whose driver spreads its points
over the ranks (``run_parallel``) records ``DIR/cases.sql_<rank>`` on every rank that evaluated
points, plus ``DIR/cases.sql_meta`` (the metadata). The functions here take either form by the
same name, ``DIR/cases.sql``, so that readers, plots and summaries do not need to know how the
run was made.

A recorder file may come from anyone, and OpenMDAO's CaseReader unpickles parts of it (its
restricted unpickler stops only ``eval``, ``exec`` and ``os.system``). Every read by scmdao
therefore goes through `open_reader`, which opens the file with OpenMDAO only once
`validate_recorder` has read it with sqlite3 and unpickled every pickle in it with
`SafeUnpickler`, which builds nothing but the types an OpenMDAO recorder holds (`SAFE_GLOBALS`).
"""

import _compat_pickle
import pickle
import re
from pathlib import Path

import openmdao.api as om

from scmdao.core.identity import case_hash

#: Order of the stages of a RandomRestart or GlobalSearch run (the prefix of its case names;
#: GlobalSearch numbers its local runs: ``local0``, ``local1``, ...).
STAGE_ORDER = (
    '',
    'unconstrained',
    'check',
    'search',
    'restricted',
    'sample',
    'screen',
    'local',
    'final',
)

#: A GlobalSearch local run's stage: ``local<j>``, ``_relaxed`` or ``_polish``, then ``_cheap``
#: or ``_check``.
_LOCAL_RUN = re.compile(r'(?:^|_)local(\d+)(_relaxed|_polish)?(_cheap|_check)?$')
#: The passes of a local run, and the parts of a pass, in the order they run.
_LOCAL_PASSES = (None, '_relaxed', '_polish')
_LOCAL_PARTS = ('_cheap', '_check', '')

#: OpenMDAO's reports that a run with ``--reports`` writes (those OpenMDAO produces by default).
REPORTS = ('n2', 'scaling', 'total_coloring', 'optimizer', 'inputs')


def add_recorders(driver, *recorders):
    """
    Attach recorders to a driver, recording what scmdao's readers and plots need.

    Every variable of the model (``includes = ['*']``: inputs and outputs), and the design
    variables, objectives and constraints of the driver. The options are the driver's, so every
    recorder attached by this helper records the same.

    Parameters
    ----------
    driver : om.Driver
        The driver (a study's or a map's).
    *recorders : om.CaseRecorder
        The recorders (an ``om.SqliteRecorder``, a progress printer, ...).
    """
    ro = driver.recording_options
    ro['includes'] = ['*']
    for key in ('desvars', 'objectives', 'constraints', 'inputs', 'outputs'):
        ro[f'record_{key}'] = True
    for recorder in recorders:
        driver.add_recorder(recorder)


def problem_options(reports=False):
    """
    The keywords of ``om.Problem`` that switch OpenMDAO's reports of a run on or off.

    Parameters
    ----------
    reports : bool, str or Path
        False: no reports. True: `REPORTS`, in OpenMDAO's default place (``<problem>_out/reports``
        in the working directory). A directory: `REPORTS` in
        ``<directory>/<problem>_out/reports`` (the problem's ``work_dir``). Either way the
        reports are on whatever ``OPENMDAO_REPORTS`` says.

    Returns
    -------
    dict
        ``reports`` and, for a directory, ``work_dir``.
    """
    if reports is False or reports is None:
        return {'reports': False}
    options = {'reports': list(REPORTS)}
    if reports is not True:
        options['work_dir'] = str(reports)
    return options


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


def new_recording_dir(out, comm=None, clear=True, stale=()):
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
        Remove ``out/cases.sql*`` (a resumed run renames the old file before), and the per-rank
        run logs ``out/run.log_<rank>`` of an MPI run.
    stale : tuple of str
        Other files of an earlier run to remove (``summary.json``, ...).

    Call it only once the run has checked all its input and holds the directory's lock
    (`scmdao.core.rundir`): nothing is removed before.
    """
    if comm is None or comm.rank == 0:
        out.mkdir(parents=True, exist_ok=True)
        if clear:
            for old in [*out.glob('cases.sql*'), *out.glob('run.log_*')]:
                old.unlink()
        for name in stale:
            (out / name).unlink(missing_ok=True)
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
        `STAGE_ORDER`) and then iteration number. The last answer is kept while the files are
        unchanged (same modification time and size), so callers must not modify it.
    """
    files = recorder_files(path)
    # reading a file's cases back costs about 5 ms a case in OpenMDAO's reader: the plots and
    # the report read the same finished file more than once
    key = tuple((str(f), f.stat().st_mtime_ns, f.stat().st_size) for f in map(Path, files))
    if key in _DRIVER_CASES:
        return _DRIVER_CASES[key]
    readers = [open_reader(f) for f in files]
    if len(readers) == 1:
        cases = sorted(readers[0].get_cases('driver', recurse=False), key=lambda c: c.counter)
    else:
        cases = [c for r in readers for c in r.get_cases('driver', recurse=False)]

        def key(c):
            # a run_driver(case_prefix=...) prefix comes before the stage: 'pfx_search'
            name = case_stage(c.name)
            m = _LOCAL_RUN.search(name)
            if m:  # GlobalSearch's run j: its cheap part, check, run; then relaxed, polished
                stage, run = 'local', int(m.group(1))
                part = (_LOCAL_PASSES.index(m.group(2)), _LOCAL_PARTS.index(m.group(3) or ''))
            else:
                stage, run, part = name.rsplit('_', 1)[-1], 0, (0, 0)
            order = STAGE_ORDER.index(stage) if stage in STAGE_ORDER else len(STAGE_ORDER)
            return order, run, part, case_iteration(c.name)

        cases.sort(key=key)
    if not cases:
        raise ValueError(f'{path}: no driver cases recorded')
    _DRIVER_CASES.clear()  # one file set at a time
    _DRIVER_CASES[key] = readers[0], cases
    return readers[0], cases


#: The last `driver_cases` answer, keyed by its files' paths, modification times and sizes.
_DRIVER_CASES = {}


#: The table of a recorder file that says what it holds (written by scmdao after set-up).
IDENTITY_TABLE = 'scmdao_identity'
#: The kinds of run that record: a study, one point of a sweep, a map.
KINDS = ('study', 'sweep', 'map')


def write_identity(path, kind, case):
    """
    Record what a recorder file holds: the kind of run, the case name and the hash of the case.

    Parameters
    ----------
    path : str or Path
        The recorder file (after the problem's ``final_setup``, which creates it).
    kind : str
        One of `KINDS`.
    case : Case
        The case run.
    """
    import sqlite3

    rows = [('kind', kind), ('case', case.name), ('case_hash', case_hash(case))]
    con = sqlite3.connect(str(path), timeout=30.0)
    try:
        with con:
            con.execute(
                f'CREATE TABLE IF NOT EXISTS {IDENTITY_TABLE} (key TEXT PRIMARY KEY, value TEXT)'
            )
            con.executemany(f'INSERT OR REPLACE INTO {IDENTITY_TABLE} VALUES (?, ?)', rows)
    finally:
        con.close()


def stamp_recorders(out, comm, kind, case):
    """
    `write_identity` into the recorder file(s) of a run, after its ``final_setup``.

    Parameters
    ----------
    out : Path
        The run directory: ``out/cases.sql`` (serial) or ``out/cases.sql_<rank>`` (MPI; each rank
        stamps its own file, if it records one).
    comm : MPI.Comm or None
        The run's communicator.
    kind : str
        One of `KINDS`.
    case : Case
        The case.
    """
    if comm is None:
        write_identity(out / 'cases.sql', kind, case)
        return
    mine = out / f'cases.sql_{comm.rank}'
    if mine.is_file():
        write_identity(mine, kind, case)
    comm.barrier()


def read_identity(path, what='recorder file'):
    """
    What a recorder file holds, checking that it is one.

    Parameters
    ----------
    path : str or Path
        ``DIR/cases.sql`` or the stem of per-rank files.
    what : str
        How to name the file in messages (``plot``, ``--resume``).

    Returns
    -------
    dict
        ``kind``, ``case`` and ``case_hash`` (empty for a file recorded without them: by an
        older scmdao or by another program).

    Raises
    ------
    InputError
        If the file is missing, empty, corrupt, truncated or holds no OpenMDAO cases.
    """
    import sqlite3

    from scmdao.core.errors import InputError

    try:
        files = recorder_files(path)
    except FileNotFoundError as err:
        raise InputError(f'{what}: {err}') from None
    info = None
    for f in files:
        if f.is_dir():
            raise InputError(f'{what} {str(f)!r} is a directory, not a recorder file')
        if f.stat().st_size == 0:
            raise InputError(f'{what} {str(f)!r} is empty; allowed: a recorder file (cases.sql)')
        try:
            con = _connect_ro(f)
            try:
                tables = {r[0] for r in con.execute('SELECT name FROM sqlite_master')}
                rows = (
                    dict(con.execute(f'SELECT key, value FROM {IDENTITY_TABLE}'))
                    if IDENTITY_TABLE in tables
                    else {}
                )
                if 'driver_iterations' in tables:
                    con.execute('SELECT COUNT(*) FROM driver_iterations').fetchone()
            finally:
                con.close()
        except sqlite3.DatabaseError as err:
            raise InputError(
                f'{what} {str(f)!r} is not a readable recorder file (corrupt or truncated: '
                f'{err}); allowed: an OpenMDAO SqliteRecorder file'
            ) from None
        if 'driver_iterations' not in tables:
            raise InputError(
                f'{what} {str(f)!r} holds no OpenMDAO driver cases; allowed: a recorder file '
                f'(cases.sql) written by scmdao run or scmdao map'
            )
        info = info or rows
    return info


def check_recorder(path, what, kind=None, case=None):
    """
    Refuse a recorder file of another kind of run or of another case.

    Parameters
    ----------
    path : str or Path
        The recorder file.
    what : str
        ``plot`` or ``--resume``, for messages.
    kind : tuple of str or None
        The kinds allowed (None: any).
    case : Case or None
        The case the file must hold (same name and hash); None for any.

    Returns
    -------
    dict
        What `read_identity` returns.

    Raises
    ------
    InputError
        If the file is of another kind or case (`read_identity`, which unpickles nothing), or
        `validate_recorder` refuses it.
    """
    from scmdao.core.errors import InputError

    info = read_identity(path, what)
    got = info.get('kind')
    if kind is not None and got is not None and got not in kind:
        raise InputError(
            f'{what} {str(path)!r} holds a {got} of case {info.get("case")!r}; allowed: the '
            f'recorder of a {" or ".join(kind)}'
        )
    if case is not None:
        if not info:
            raise InputError(
                f'{what} {str(path)!r} does not record which case it holds (not written by '
                f'this scmdao); allowed: a recorder of case {case.name!r}'
            )
        if info.get('case') != case.name or info.get('case_hash') != case_hash(case):
            same = info.get('case') == case.name
            raise InputError(
                f'{what} {str(path)!r} holds case {info.get("case")!r}'
                + (' as it was before an edit of its file' if same else '')
                + f'; allowed: a recorder of case {case.name!r} as it is now '
                f'(sha256 {case_hash(case)[:12]}, recorded {str(info.get("case_hash"))[:12]})'
            )
    validate_recorder(path, what)
    return info


# ---------------------------------------------------------------------------------------------
# Reading a recorder file that anyone may have written: nothing in it runs

#: The globals an OpenMDAO SqliteRecorder's pickles hold (``system_metadata``: scaling factors
#: and component options; ``solver_metadata``: solver options): the options dictionary and its
#: "undefined" marker, the option validators of OpenMDAO's own components, numpy arrays, dtypes
#: and scalars, and builtin types. Numpy's scalar and dtype classes are allowed by type
#: (`_numpy_type`). Found by reading OpenMDAO 3.45's ``sqlite_recorder.py`` and
#: ``sqlite_reader.py`` and by recording the project's studies and maps.
SAFE_GLOBALS = frozenset(
    [('builtins', n) for n in ('bool', 'int', 'float', 'complex', 'str', 'bytes', 'bytearray')]
    + [('builtins', n) for n in ('list', 'tuple', 'dict', 'set', 'frozenset', 'slice', 'range')]
    + [('builtins', 'object'), ('copyreg', '_reconstructor'), ('_codecs', 'encode')]
    + [(f'numpy.{m}.multiarray', n) for m in ('_core', 'core') for n in ('_reconstruct', 'scalar')]
    + [(f'numpy.{m}.numeric', '_frombuffer') for m in ('_core', 'core')]
    + [('numpy', 'ndarray'), ('numpy', 'dtype')]
    + [
        ('openmdao.utils.options_dictionary', 'OptionsDictionary'),
        ('openmdao.core.constants', '_ReprClass'),
        ('openmdao.components.exec_comp', 'check_option'),
        ('openmdao.components.ks_comp', 'check_option'),
        ('openmdao.solvers.linear.petsc_direct_solver', 'check_err_on_singular'),
    ]
)
#: The columns of an OpenMDAO recorder that hold pickles: table -> (row id column, columns).
PICKLED = {
    'system_metadata': ('id', ('scaling_factors', 'component_metadata')),
    'solver_metadata': ('id', ('solver_options',)),
}
#: The columns that OpenMDAO reads with ``numpy.load(allow_pickle=True)``: numpy arrays only.
NPY_BLOBS = {'driver_derivatives': 'derivatives', 'problem_cases': 'jacobian'}
#: The largest pickle unzipped (a recorder's are a few kB): a larger one is refused.
_MAX_PICKLE = 64 * 2**20


class _Refused(pickle.UnpicklingError):
    """A pickle names a global that is not in `SAFE_GLOBALS`."""

    def __init__(self, module, name):
        super().__init__(f'{module}.{name}')
        self.module, self.name = module, name


def _numpy_type(module, name):
    """True for numpy's scalar types (``numpy.float64``) and dtype classes (``numpy.dtypes``)."""
    import numpy as np

    if module == 'numpy':
        t = getattr(np, name, None)
        return isinstance(t, type) and issubclass(t, (np.generic, np.dtype))
    if module == 'numpy.dtypes':
        t = getattr(np.dtypes, name, None)
        return isinstance(t, type) and issubclass(t, np.dtype)
    return False


class SafeUnpickler(pickle.Unpickler):
    """An unpickler that builds only what `SAFE_GLOBALS` allows, and refuses anything else."""

    def find_class(self, module, name):
        """
        The global ``module.name`` if it is allowed, else refuse the pickle.

        Parameters
        ----------
        module, name : str
            The global the pickle names.

        Returns
        -------
        object
            The global.

        Raises
        ------
        pickle.UnpicklingError
            If it is not allowed (nothing is imported nor called).
        """
        key = _compat_pickle.NAME_MAPPING.get((module, name))  # a protocol 0-2 pickle's names
        key = key or (_compat_pickle.IMPORT_MAPPING.get(module, module), name)
        if key not in SAFE_GLOBALS and not _numpy_type(*key):
            raise _Refused(module, name)
        return super().find_class(*key)


def safe_loads(blob, compressed=False):
    """
    Unpickle a recorder's blob with `SafeUnpickler`.

    Parameters
    ----------
    blob : bytes
        The pickle (zlib-compressed if ``compressed``).
    compressed : bool
        Whether to decompress first (OpenMDAO's format 14 compresses its pickles).

    Returns
    -------
    object
        The value.

    Raises
    ------
    pickle.UnpicklingError
        If it names a global that is not allowed; another exception if it is corrupt.
    """
    import io
    import zlib

    data = bytes(blob)
    if compressed:
        z = zlib.decompressobj()
        data = z.decompress(data, _MAX_PICKLE)
        if z.unconsumed_tail:
            raise ValueError(f'a pickle larger than {_MAX_PICKLE >> 20} MiB unzipped')
    return SafeUnpickler(io.BytesIO(data)).load()


def _check_npy(blob):
    """A blob that ``numpy.load`` reads: one ``.npy`` array, its objects safely unpickled."""
    import io

    import numpy as np

    fmt = np.lib.format
    data = io.BytesIO(bytes(blob))
    if not bytes(blob).startswith(fmt.MAGIC_PREFIX):
        raise ValueError('not a .npy array')
    version = fmt.read_magic(data)
    _, _, dtype = (fmt.read_array_header_1_0 if version == (1, 0) else fmt.read_array_header_2_0)(
        data
    )
    if dtype.hasobject:  # numpy unpickles the rest (OpenMDAO records "no totals" as None so)
        SafeUnpickler(data).load()
    else:
        fmt.read_array(io.BytesIO(bytes(blob)), allow_pickle=False)


def _connect_ro(f):
    """A read-only connection to a sqlite file (any characters in its path)."""
    import sqlite3

    return sqlite3.connect(f'{Path(f).resolve().as_uri()}?mode=ro', uri=True)


def metadata_file(f, tables):
    """
    The file that holds the metadata of recorder file ``f``, as OpenMDAO's CaseReader finds it.

    Parameters
    ----------
    f : Path
        A recorder file.
    tables : set of str
        Its tables.

    Returns
    -------
    Path
        ``f`` if it has a ``metadata`` table, else its MPI run's ``..._meta`` file (OpenMDAO
        replaces the ``_<rank>`` of the name by ``_meta``).
    """
    return f if 'metadata' in tables else Path(re.sub(r'^(.*)_(\d+)', r'\1_meta', str(f)))


def _refusal(what, f, table, row, found):
    """The one-line message of a recorder file that holds what no recorder holds."""
    return (
        f'{what} {str(f)!r} holds {found} in table {table} (row {row!r}): refused, nothing of '
        f'it was run; allowed: a recorder file whose pickles hold only numpy arrays, Python '
        f'builtins and OpenMDAO options (README, "Which files are safe to open")'
    )


def _check_pickles(con, f, what, fmt):
    """Unpickle every pickle of a metadata file with `SafeUnpickler` (the values are dropped)."""
    from scmdao.core.errors import InputError

    for table, (key, columns) in PICKLED.items():
        for row in con.execute(f'SELECT {key}, {", ".join(columns)} FROM {table}'):
            for blob in row[1:]:
                if blob is None:
                    continue
                try:
                    safe_loads(blob, compressed=fmt >= 14)
                except _Refused as err:
                    found = f'a pickle of {err.module}.{err.name}'
                    raise InputError(_refusal(what, f, table, row[0], found)) from None
                except Exception as err:
                    found = f'a corrupt pickle ({type(err).__name__}: {err})'
                    raise InputError(_refusal(what, f, table, row[0], found)) from None


def _check_npy_blobs(con, f, what, tables):
    """Check every blob of a recorder file that OpenMDAO reads with ``numpy.load``."""
    from scmdao.core.errors import InputError

    for table, column in NPY_BLOBS.items():
        if table not in tables:
            continue
        for rid, blob in con.execute(f'SELECT id, {column} FROM {table}'):
            if blob is None:
                continue
            try:
                _check_npy(blob)
            except Exception as err:
                found = (
                    f'a pickle of {err.module}.{err.name} in a {column} array'
                    if isinstance(err, _Refused)
                    else f'a {column} blob that is no numpy array ({err})'
                )
                raise InputError(_refusal(what, f, table, rid, found)) from None


def _format_version(con, f, what):
    """The format of a metadata file, checked to be one that pickles none of its data."""
    import json
    import zlib

    from openmdao.recorders.sqlite_recorder import format_version

    from scmdao.core.errors import InputError

    cols = ('format_version', 'abs2prom', 'prom2abs', 'abs2meta')
    rows = con.execute(f'SELECT {", ".join(cols)} FROM metadata').fetchall()
    allowed = f'allowed: a recorder of OpenMDAO format 3 to {format_version} (OpenMDAO >= 2.4)'
    if len(rows) != 1 or not isinstance(rows[0][0], int):
        raise InputError(f'{what} {str(f)!r} has no OpenMDAO format version; {allowed}')
    fmt = rows[0][0]
    if not 3 <= fmt <= format_version:  # formats 1 and 2 pickle the variables and every case
        raise InputError(f'{what} {str(f)!r} is of OpenMDAO recorder format {fmt}; {allowed}')
    try:
        for blob in rows[0][1:]:
            json.loads(zlib.decompress(blob) if fmt >= 14 else blob)
    except (TypeError, ValueError, zlib.error):
        raise InputError(
            f'{what} {str(f)!r} holds no complete variable metadata (its run stopped before it '
            f'recorded any case); allowed: a recorder file written by a run that began'
        ) from None
    return fmt


def validate_recorder(path, what='recorder file'):
    """
    Refuse a recorder file that holds anything an OpenMDAO recorder never holds; run nothing.

    Every file behind ``path`` (`recorder_files`) and its metadata file is opened read-only with
    sqlite3: its format must be one that pickles no data (OpenMDAO format >= 3), its variable
    metadata complete, every pickle (`PICKLED`) must unpickle with `SafeUnpickler`, and every
    blob that OpenMDAO reads with ``numpy.load`` (`NPY_BLOBS`) must be a plain ``.npy`` array.
    Only then may ``om.CaseReader`` open it (`open_reader`).

    Parameters
    ----------
    path : str or Path
        ``DIR/cases.sql`` or the stem of per-rank files.
    what : str
        How to name the file in messages (``plot``, ``--resume``).

    Raises
    ------
    InputError
        Naming the file and what was refused.
    """
    import sqlite3

    from scmdao.core.errors import InputError

    try:
        files = recorder_files(path)
    except FileNotFoundError as err:
        raise InputError(f'{what}: {err}') from None
    seen = set()
    for f in files:
        try:
            con = _connect_ro(f)
            try:
                tables = {r[0] for r in con.execute('SELECT name FROM sqlite_master')}
                missing = {'global_iterations', 'driver_iterations'} - tables
                if missing:
                    raise InputError(
                        f'{what} {str(f)!r} has no table {" nor ".join(sorted(missing))}; '
                        f'allowed: an OpenMDAO SqliteRecorder file'
                    )
                meta = metadata_file(f, tables)
                if meta not in seen:
                    seen.add(meta)
                    _check_metadata(meta, what)
                _check_npy_blobs(con, f, what, tables)
            finally:
                con.close()
        except sqlite3.DatabaseError as err:
            raise InputError(
                f'{what} {str(f)!r} is not a readable recorder file (corrupt or truncated: '
                f'{err}); allowed: an OpenMDAO SqliteRecorder file'
            ) from None


def _check_metadata(meta, what):
    """`validate_recorder` of a metadata file: format, variable metadata, pickles."""
    from scmdao.core.errors import InputError

    if not meta.is_file():
        raise InputError(
            f'{what}: {str(meta)!r}, the metadata of an MPI run, is missing; allowed: a recorder '
            f'file with its metadata'
        )
    con = _connect_ro(meta)
    try:
        tables = {r[0] for r in con.execute('SELECT name FROM sqlite_master')}
        need = {'metadata', 'driver_metadata', *PICKLED}
        if need - tables:
            raise InputError(
                f'{what} {str(meta)!r} has no table {" nor ".join(sorted(need - tables))}; '
                f'allowed: an OpenMDAO SqliteRecorder file'
            )
        fmt = _format_version(con, meta, what)
        _check_pickles(con, meta, what, fmt)
    finally:
        con.close()


def open_reader(path, what='recorder file', pre_load=True):
    """
    ``om.CaseReader`` of a recorder file, once `validate_recorder` has found it safe.

    Every read of a recorder file by scmdao goes through here.

    Parameters
    ----------
    path : str or Path
        One recorder file (a serial run's, or one rank's).
    what : str
        How to name the file in messages.
    pre_load : bool
        Read every case when the file is opened (OpenMDAO's default, the fastest way to read
        them all); False reads a case when it is asked for, what reading a few of a long run's
        costs (its last design: 0.04 s where reading 2,253 cases first took 30 s).

    Returns
    -------
    om.CaseReader
        The reader.

    Raises
    ------
    InputError
        If the file is refused, or OpenMDAO cannot read it.
    """
    from scmdao.core.errors import InputError

    validate_recorder(path, what)
    try:
        return om.CaseReader(str(path), pre_load=pre_load)
    except Exception as err:
        raise InputError(
            f'{what} {str(path)!r} is not a readable recorder file ({type(err).__name__}: '
            f'{" ".join(str(err).split())}); allowed: an OpenMDAO SqliteRecorder file'
        ) from None


def count_driver_cases(path):
    """
    The driver cases in a recorder file, counted with sqlite3 (nothing is unpickled).

    Parameters
    ----------
    path : str or Path
        One recorder file.

    Returns
    -------
    int
        The number of rows of its ``driver_iterations`` (0 for a file without them, or one that
        a run had no time to create).
    """
    import sqlite3

    try:
        con = _connect_ro(path)
        try:
            return int(con.execute('SELECT COUNT(*) FROM driver_iterations').fetchone()[0])
        finally:
            con.close()
    except (sqlite3.DatabaseError, OSError):
        return 0
