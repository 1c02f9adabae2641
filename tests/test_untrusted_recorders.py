"""
A recorder file runs none of its author's code: every read by scmdao refuses a planted pickle.

OpenMDAO's CaseReader unpickles ``system_metadata`` and ``solver_metadata`` and reads the
derivative blobs with ``numpy.load(allow_pickle=True)``; its restricted unpickler stops only
``eval``, ``exec`` and ``os.system``. scmdao reads every recorder through
`scmdao.core.recording.open_reader`, which validates the file first: a planted payload is refused
with exit status 2 and one line naming the file and what was refused, and never runs.
"""

import io
import pickle
import shutil
import sqlite3
import subprocess
import warnings
import zlib
from pathlib import Path

import numpy as np
import openmdao.api as om
import pytest

from scmdao.core.errors import InputError
from scmdao.core.recording import (
    IDENTITY_TABLE,
    SafeUnpickler,
    open_reader,
    safe_loads,
    validate_recorder,
)
from tests.cli import run_here

A1 = 'cases/a1_reduced.toml'


class Payload:
    """Unpickled, it creates the file ``marker`` (what a planted ``check_call`` would do)."""

    def __init__(self, marker, call=subprocess.check_call):
        self.marker, self.call = str(marker), call

    def __reduce__(self):
        if self.call is subprocess.check_call:
            return subprocess.check_call, (['touch', self.marker],)
        return self.call, (f'touch {self.marker}',)


def plant(rec, table, marker):
    """Put a payload into one table of a copy of a recorder file (in place)."""
    blob = pickle.dumps(Payload(marker))
    if table == 'problem_cases':  # as numpy saves an object array: a .npy header, then a pickle
        buf = io.BytesIO()
        np.save(buf, np.array(Payload(marker), dtype=object), allow_pickle=True)
        blob = buf.getvalue()
    con = sqlite3.connect(rec)
    with con:
        if table == 'system_metadata':
            con.execute(
                'UPDATE system_metadata SET component_metadata = ? WHERE rowid = '
                '(SELECT MIN(rowid) FROM system_metadata)',
                (zlib.compress(blob),),
            )
        elif table == 'solver_metadata':
            con.execute('UPDATE solver_metadata SET solver_options = ?', (zlib.compress(blob),))
        elif table == 'driver_derivatives':
            row = con.execute(
                'SELECT counter, iteration_coordinate, timestamp, success, msg '
                'FROM driver_iterations LIMIT 1'
            ).fetchone()
            con.execute(
                'INSERT INTO driver_derivatives(counter, iteration_coordinate, timestamp, '
                'success, msg, derivatives) VALUES (?, ?, ?, ?, ?, ?)',
                (*row, blob),
            )
        else:  # problem_cases
            con.execute(
                'INSERT INTO problem_cases(counter, case_name, timestamp, success, msg, inputs, '
                "outputs, residuals, jacobian) VALUES (1, 'final', 0, 1, '', '{}', '{}', '{}', ?)",
                (blob,),
            )
    con.close()


def foreign_recorder(path, identity=None):
    """The recorder of a small problem of another program, with a (forged) identity."""
    p = om.Problem(reports=False)
    p.model.add_subsystem('c', om.ExecComp('f = (x - 1)**2 + (y + 2)**2'), promotes=['*'])
    p.model.add_design_var('x', lower=-10.0, upper=10.0)
    p.model.add_design_var('y', lower=-10.0, upper=10.0)
    p.model.add_objective('f')
    p.driver = om.ScipyOptimizeDriver(optimizer='SLSQP', disp=False)
    p.driver.options['singular_jac_behavior'] = 'ignore'
    p.driver.add_recorder(om.SqliteRecorder(str(path)))
    p.setup()
    p.run_driver()
    p.cleanup()
    if identity is not None:
        con = sqlite3.connect(path)
        with con:
            con.execute(f'CREATE TABLE {IDENTITY_TABLE} (key TEXT PRIMARY KEY, value TEXT)')
            con.executemany(f'INSERT INTO {IDENTITY_TABLE} VALUES (?, ?)', identity.items())
        con.close()
    return path


def identity_of(rec):
    con = sqlite3.connect(rec)
    try:
        return dict(con.execute(f'SELECT key, value FROM {IDENTITY_TABLE}'))
    finally:
        con.close()


def assert_refused(p, *words):
    """Exit 2, one line on stderr naming every word, no traceback."""
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and 'Traceback' not in p.stderr, p.stderr
    for w in words:
        assert w in lines[0], lines[0]


@pytest.fixture
def a1_copy(a1_study, tmp_path):
    """A copy of the session's A1 study folder (its recorder and summary)."""
    out = tmp_path / 'a1'
    shutil.copytree(a1_study.out, out)
    return out


# ---------------------------------------------------------------------------------------------
# the unpickler


@pytest.mark.parametrize(
    'value',
    [
        Payload('m'),
        Payload('m', call=eval),
        Payload('m', call=getattr),
        Payload('m', call=__import__),
        Payload('m', call=shutil.rmtree),
    ],
    ids=['check_call', 'eval', 'getattr', '__import__', 'rmtree'],
)
def test_the_unpickler_refuses_every_global_it_does_not_know(value, tmp_path):
    value.marker = str(tmp_path / 'ran')
    for protocol in (2, 4, 5):
        with pytest.raises(pickle.UnpicklingError):
            safe_loads(pickle.dumps(value, protocol))
    assert not (tmp_path / 'ran').exists()


def test_the_unpickler_reads_what_an_openmdao_recorder_pickles():
    opts = om.Problem(reports=False).model.options
    opts.declare('array', default=np.arange(3.0))
    opts.declare('scalars', default=(np.float32(1.5), np.int64(2), 1 + 2j, {'a'}, b'x'))
    opts.declare('types', default=None, types=(int, float, np.ndarray, np.float64))
    for protocol in (2, 4, 5):
        blob = zlib.compress(pickle.dumps(opts, protocol))
        back = safe_loads(blob, compressed=True)
        assert back['array'].tolist() == [0.0, 1.0, 2.0] and back['scalars'][0] == 1.5
    with pytest.raises(pickle.UnpicklingError):  # a subclass of an allowed type is not allowed
        SafeUnpickler(io.BytesIO(pickle.dumps(InputError('x')))).load()


def test_openmdaos_own_components_and_solvers_record_only_allowed_pickles(tmp_path):
    p = om.Problem(reports=False)
    g = p.model.add_subsystem('g', om.Group(), promotes=['*'])
    g.add_subsystem(
        'e', om.ExecComp('y = 2 * x', x={'units': 'm'}, y={'units': 'm'}), promotes=['*']
    )
    g.add_subsystem('w', om.ExecComp('w = z**2'), promotes=['*'])
    g.add_subsystem('b', om.BalanceComp('z', val=1.0, lhs_name='w', rhs_name='y'), promotes=['*'])
    g.add_subsystem('k', om.KSComp(width=2))
    g.nonlinear_solver = om.NewtonSolver(solve_subsystems=False, iprint=-1)
    g.nonlinear_solver.linesearch = om.BoundsEnforceLS()
    g.linear_solver = om.DirectSolver()
    p.model.add_design_var('x', lower=0.5, upper=3.0, ref=2.0)
    p.model.add_objective('y', ref=3.0)
    p.driver = om.ScipyOptimizeDriver(optimizer='SLSQP', disp=False)
    p.driver.recording_options['record_derivatives'] = True
    rec = om.SqliteRecorder(str(tmp_path / 'cases.sql'))
    p.driver.add_recorder(rec)
    p.add_recorder(rec)
    with warnings.catch_warnings():  # units into a unitless balance, an atomic solver group
        warnings.simplefilter('ignore')
        p.setup()
        p.run_driver()
    p.record('final')
    p.cleanup()
    validate_recorder(tmp_path / 'cases.sql')
    assert open_reader(tmp_path / 'cases.sql').list_cases('driver', out_stream=None)


def test_the_studys_own_recorder_is_read(a1_study):
    validate_recorder(a1_study.out / 'cases.sql')
    con = sqlite3.connect(a1_study.out / 'cases.sql')
    assert con.execute('SELECT COUNT(*) FROM system_metadata').fetchone()[0] > 0
    con.close()


# ---------------------------------------------------------------------------------------------
# planted payloads: plot, --resume of a study and of a map


TABLES = ('system_metadata', 'solver_metadata', 'driver_derivatives', 'problem_cases')


def test_openmdao_alone_runs_a_planted_payload(a1_copy, tmp_path):
    # the threat this module guards against: still there in the installed OpenMDAO
    plant(a1_copy / 'cases.sql', 'system_metadata', tmp_path / 'ran')
    om.CaseReader(str(a1_copy / 'cases.sql'))
    assert (tmp_path / 'ran').exists()


@pytest.mark.parametrize('table', TABLES)
def test_plot_refuses_a_planted_payload(table, a1_copy, tmp_path):
    rec = a1_copy / 'cases.sql'
    plant(rec, table, tmp_path / 'ran')
    p = run_here('plot', rec, '--out', tmp_path / 'plots')
    assert_refused(p, str(rec), table, 'refused')
    if table != 'driver_derivatives':  # a raw pickle there: not even a .npy array
        assert 'subprocess.check_call' in p.stderr
    assert not (tmp_path / 'ran').exists()
    assert not (tmp_path / 'plots').exists()


def test_resume_of_a_study_refuses_a_planted_payload_and_renames_nothing(a1_copy, tmp_path):
    plant(a1_copy / 'cases.sql', 'solver_metadata', tmp_path / 'ran')
    before = sorted(p.name for p in a1_copy.iterdir())
    p = run_here('run', A1, '--out', a1_copy, '--quiet', '--n2-dir', tmp_path / 'n2', '--resume')
    assert_refused(p, '--resume', str(a1_copy / 'cases.sql'), 'subprocess.check_call')
    assert not (tmp_path / 'ran').exists()
    assert sorted(p.name for p in a1_copy.iterdir()) == before  # no cases.part1.sql


def test_resume_of_a_map_refuses_a_planted_payload_and_renames_nothing(tmp_path):
    from scmdao.core.identity import case_hash
    from scmdao.problem.case import load_case

    case = load_case('cases/b_active.toml')
    out = tmp_path / 'map'
    out.mkdir()
    ident = {'kind': 'map', 'case': case.name, 'case_hash': case_hash(case)}
    rec = foreign_recorder(out / 'cases.sql', ident)
    plant(rec, 'system_metadata', tmp_path / 'ran')
    p = run_here('map', 'cases/b_active.toml', '--grid', '2x2', '--out', out, '--resume')
    assert_refused(p, '--resume', str(rec), 'subprocess.check_call')
    assert not (tmp_path / 'ran').exists()
    assert sorted(f.name for f in out.iterdir()) == ['cases.sql']


def test_the_metadata_file_of_an_mpi_run_is_checked_too(a1_copy, tmp_path):
    # per-rank files keep their metadata in cases.sql_meta, which OpenMDAO opens by its name
    meta, rank = a1_copy / 'cases.sql_meta', a1_copy / 'cases.sql_0'
    shutil.copy(a1_copy / 'cases.sql', meta)
    (a1_copy / 'cases.sql').rename(rank)
    con = sqlite3.connect(rank)
    with con:
        for t in ('metadata', 'driver_metadata', 'system_metadata', 'solver_metadata'):
            con.execute(f'DROP TABLE {t}')
    con.close()
    validate_recorder(a1_copy / 'cases.sql')  # the clean pair reads
    plant(meta, 'system_metadata', tmp_path / 'ran')
    p = run_here('plot', a1_copy / 'cases.sql', '--out', tmp_path / 'plots')
    assert_refused(p, str(meta), 'subprocess.check_call')
    assert not (tmp_path / 'ran').exists()
    meta.unlink()
    p = run_here('plot', a1_copy / 'cases.sql', '--out', tmp_path / 'plots')
    assert_refused(p, str(meta), 'missing')


# ---------------------------------------------------------------------------------------------
# forged identities, old formats, incomplete files


def test_a_forged_identity_on_a_foreign_recorder_is_refused(a1_study, tmp_path):
    out = tmp_path / 'a1'
    out.mkdir()
    rec = foreign_recorder(out / 'cases.sql', identity_of(a1_study.out / 'cases.sql'))
    p = run_here('plot', rec, '--out', tmp_path / 'plots')
    assert_refused(p, str(rec), 'another problem')
    assert not (tmp_path / 'plots').exists()
    p = run_here('run', A1, '--out', out, '--quiet', '--n2-dir', tmp_path / 'n2', '--resume')
    assert_refused(p, '--resume', str(rec), 'design variables of another problem')
    assert sorted(f.name for f in out.iterdir()) == ['cases.sql']  # nothing renamed


def test_a_study_stamped_as_a_map_is_refused(a1_copy, tmp_path):
    con = sqlite3.connect(a1_copy / 'cases.sql')
    with con:
        con.execute(f"UPDATE {IDENTITY_TABLE} SET value = 'map' WHERE key = 'kind'")
    con.close()
    p = run_here('plot', a1_copy / 'cases.sql', '--out', tmp_path / 'plots')
    assert_refused(p, 'says it holds a map')


def test_a_recorder_format_that_pickles_its_cases_is_refused(a1_copy, tmp_path):
    # formats 1 and 2 (OpenMDAO < 2.4) pickle the variable maps and read every case with
    # numpy.load(allow_pickle=True)
    con = sqlite3.connect(a1_copy / 'cases.sql')
    with con:
        con.execute('UPDATE metadata SET format_version = 2')
    con.close()
    p = run_here('plot', a1_copy / 'cases.sql', '--out', tmp_path / 'plots')
    assert_refused(p, 'format 2', 'allowed: a recorder of OpenMDAO format 3 to')


def test_a_recorder_without_its_variable_metadata_is_refused(a1_copy, tmp_path):
    # what a run stopped (a full disk) before its recorder's set-up was complete leaves
    con = sqlite3.connect(a1_copy / 'cases.sql')
    with con:
        con.execute('UPDATE metadata SET abs2meta = NULL')
    con.close()
    p = run_here('plot', a1_copy / 'cases.sql', '--out', tmp_path / 'plots')
    assert_refused(p, 'no complete variable metadata')
    with pytest.raises(InputError, match='no complete variable metadata'):
        open_reader(a1_copy / 'cases.sql')


def test_no_recorder_is_opened_but_through_the_safe_reader():
    # om.CaseReader appears once in the package: in open_reader, after validate_recorder
    import scmdao

    root = Path(scmdao.__file__).parent
    hits = [
        f'{f.relative_to(root)}:{n}'
        for f in sorted(root.rglob('*.py'))
        for n, line in enumerate(f.read_text().splitlines(), 1)
        if 'CaseReader(' in line
    ]
    assert [h.split(':')[0] for h in hits] == ['core/recording.py'], hits
