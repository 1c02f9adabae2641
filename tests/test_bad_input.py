"""
Bad input: exit code 2 and one line naming the input, never a traceback, never a lost recorder.

Each CLI case calls ``scmdao.cli.main`` in the test process, with its own stdout and stderr, as
the ``scmdao`` command does (an exception escaping ``main`` is printed as Python prints it);
the entry point itself is checked in a process of its own, ``python -m scmdao.cli``. None of
them runs an optimization: everything is checked before a model is built. The output-path and
recorder cases use the recorder of one real A1 run, the session's (tests/conftest.py).
"""

import json
import os
import shutil
import sqlite3
from pathlib import Path

import numpy as np
import openmdao.api as om
import pytest

from scmdao.core.recording import write_identity
from scmdao.problem.case import CaseError, case_from_dict, check_case, load_case
from tests.cli import run_here as cli
from tests.cli import run_process as cli_process

A1 = 'cases/a1_reduced.toml'
ROOT = os.geteuid() == 0


def assert_refused(proc, words):
    err = proc.stderr.strip()
    assert proc.returncode == 2, (proc.returncode, proc.stdout[-500:], err[-2000:])
    assert 'Traceback' not in proc.stderr + proc.stdout
    assert len(err.splitlines()) == 1, err
    assert err.startswith('scmdao'), err
    for w in words:
        assert w in err, (w, err)


def n_cases(path):
    return len(om.CaseReader(str(path)).list_cases('driver', recurse=False, out_stream=None))


@pytest.fixture
def a1_run(a1_study):
    """A finished A1 run, the session's: its directory (cases.sql, summary.json), read only."""
    assert a1_study.summary['status'] == 'complete'
    return a1_study.out


@pytest.fixture
def existing_run(a1_run, tmp_path):
    """A copy of the A1 run to run into again (its recorder must survive every refusal)."""
    out = tmp_path / 'existing'
    shutil.copytree(a1_run, out)
    return out, n_cases(out / 'cases.sql')


# ---------------------------------------------------------------------------------------------
# case files


def _write(tmp_path, name, content):
    p = tmp_path / name
    if isinstance(content, bytes):
        p.write_bytes(content)
    else:
        p.write_text(content)
    return p


FILES = {
    'empty': ('', ['[design_variables]', 'at least one']),
    'binary': (b'\x00\x01\x02SQLite format 3\x00', ['binary']),
    'non-utf8': ('name = "x"\n# caf\xe9\n'.encode('latin-1'), ['not UTF-8']),
    'malformed': ('[design\nspeed = 78', ['not valid TOML']),
    'duplicate-key': ('[design]\nspeed = 78.0\nspeed = 80.0\n', ['not valid TOML', 'speed']),
    'duplicate-table': (
        '[driver]\nname = "SLSQP"\n[driver]\nmaxiter = 3\n',
        ['not valid TOML', 'driver'],
    ),
}


@pytest.mark.parametrize('kind', [*FILES, 'missing', 'directory'])
def test_case_file_cli(kind, tmp_path):
    if kind == 'missing':
        path, words = tmp_path / 'nope.toml', ['nope.toml', 'does not exist']
    elif kind == 'directory':
        path, words = tmp_path, ['is a directory']
    else:
        content, words = FILES[kind]
        path = _write(tmp_path, f'{kind}.toml', content)
    assert_refused(cli('run', path, '--out', tmp_path / 'o'), words)
    assert not (tmp_path / 'o').exists()


@pytest.mark.parametrize('kind', [*FILES, 'missing', 'directory'])
def test_case_file_api(kind, tmp_path):
    if kind == 'missing':
        path = tmp_path / 'nope.toml'
    elif kind == 'directory':
        path = tmp_path
    else:
        path = _write(tmp_path, f'{kind}.toml', FILES[kind][0])
    with pytest.raises(CaseError):
        load_case(path)


# ---------------------------------------------------------------------------------------------
# case contents: (TOML text, words of the message)

SPEED = '[design_variables.speed]\nlower = 76.0\nupper = 200.0\n'
CASES = {
    'string': ('[design]\nspeed = "fast"\n' + SPEED, ['design.speed', "'fast'", 'number']),
    'list': ('[design]\nspeed = [78.0]\n' + SPEED, ['design.speed', 'number']),
    'bool': ('[design]\nspeed = true\n' + SPEED, ['design.speed', 'True', 'number']),
    'nan': ('[design]\nspeed = nan\n' + SPEED, ['design.speed', 'nan', 'finite']),
    'inf': ('[design]\nspeed = inf\n' + SPEED, ['design.speed', 'inf', 'finite']),
    '1e400': ('[design]\nspeed = 1e400\n' + SPEED, ['design.speed', 'finite']),
    'zero': ('[design]\nradius = 0.0\n' + SPEED, ['design.radius', '0.0', '> 0']),
    'negative': ('[design]\nfin_span = -0.2\n' + SPEED, ['design.fin_span', '-0.2', '> 0']),
    'lower>upper': (
        '[design_variables.speed]\nlower = 100.0\nupper = 90.0\n',
        ['design_variables.speed', 'lower 100.0 > upper 90.0'],
    ),
    'lower==upper': (
        '[design_variables.speed]\nlower = 78.0\nupper = 78.0\n',
        ['design_variables.speed', 'lower 78.0 == upper 78.0', 'design.speed'],
    ),
    'start-outside': (
        '[design_variables.speed]\nlower = 80.0\nupper = 90.0\n',
        ['design.speed = 78.0', 'outside its bounds [80.0, 90.0]'],
    ),
    'bound-nan': (
        '[design_variables.speed]\nlower = nan\nupper = 90.0\n',
        ['design_variables.speed.lower', 'finite'],
    ),
    'bound-string': (
        '[design_variables.speed]\nlower = "a"\nupper = 90.0\n',
        ['design_variables.speed.lower', 'number'],
    ),
    'unknown-variable': ('[design_variables.mass]\nlower = 1.0\nupper = 2.0\n', ['mass']),
    'tmax-zero': (
        SPEED + '[constraints.maneuver]\nmax_time = 0.0\n',
        ['constraints.maneuver.max_time', '> 0'],
    ),
    'tmax-negative': (
        SPEED + '[constraints.maneuver]\nmax_time = -1.0\n',
        ['constraints.maneuver.max_time', '-1.0'],
    ),
    'n<1': (
        SPEED + '[constraints.turn]\nload_factor = 0.5\n',
        ['constraints.turn.load_factor', '0.5', '>= 1'],
    ),
    'intervals-float': (
        SPEED + '[constraints.maneuver]\nmax_time = 5.0\nintervals = 40.5\n',
        ['constraints.maneuver.intervals', 'integer'],
    ),
    'unknown-driver': (SPEED + '[driver]\nname = "NEWTON"\n', ['driver.name', 'NEWTON', 'SLSQP']),
    'driver-name-number': (SPEED + '[driver]\nname = 3\n', ['driver.name', 'allowed']),
    'unknown-driver-key': (SPEED + '[driver]\nmaxiters = 3\n', ['maxiters', 'allowed']),
    'restart-key-under-slsqp': (
        SPEED + '[driver]\nname = "SLSQP"\nradius = 0.2\n',
        ['radius', 'RandomRestart', 'SLSQP'],
    ),
    'maxiter-zero': (SPEED + '[driver]\nmaxiter = 0\n', ['driver.maxiter', '>= 1']),
    'maxiter-float': (SPEED + '[driver]\nmaxiter = 2.5\n', ['driver.maxiter', 'integer']),
    'tol-negative': (SPEED + '[driver]\ntol = -1e-6\n', ['driver.tol', '> 0']),
    'radius-zero': (
        SPEED + '[driver]\nname = "RandomRestart"\nradius = 0.0\n',
        ['driver.radius', '> 0'],
    ),
    'sweep-empty': (
        SPEED + '[constraints.maneuver]\nmax_time = 5.0\n[sweep]\nmax_time = []\n',
        ['sweep.max_time'],
    ),
    'sweep-negative': (
        SPEED + '[constraints.maneuver]\nmax_time = 5.0\n[sweep]\nmax_time = [5.0, -1.0]\n',
        ['sweep.max_time[1]', '> 0'],
    ),
    'env-negative-depth': (SPEED + '[environment]\ndepth = -1.0\n', ['depth', '-1.0']),
    'unknown-top-key': (SPEED + 'speedd = 1\n', ['speedd', 'allowed']),
    'name-with-space': ('name = "a b"\n' + SPEED, ['name', "'a b'", 'not a safe name']),
}


@pytest.mark.parametrize('key', CASES)
def test_case_content_cli(key, tmp_path):
    text, words = CASES[key]
    path = _write(tmp_path, 'c.toml', text)
    assert_refused(cli('run', path, '--out', tmp_path / 'o'), words)
    assert not (tmp_path / 'o').exists()


BASE = {'design_variables': {'speed': {'lower': 76.0, 'upper': 200.0}}}


@pytest.mark.parametrize(
    'data, error, words',
    [
        ({'design': {'speed': 'fast'}}, TypeError, ['design.speed', 'number']),
        ({'design': {'speed': [78.0]}}, TypeError, ['design.speed']),
        ({'design': {'speed': True}}, TypeError, ['design.speed']),
        ({'design': {'speed': None}}, TypeError, ['design.speed', 'None']),
        ({'design': {'speed': float('nan')}}, ValueError, ['design.speed', 'finite']),
        ({'driver': {'maxiter': np.float64(3.0)}}, TypeError, ['driver.maxiter', 'integer']),
        ({'driver': {'maxiter': None}}, TypeError, ['driver.maxiter']),
        ({'driver': {'maxiter': np.bool_(True)}}, TypeError, ['driver.maxiter']),
        (
            {'design_variables': {'speed': {'lower': 78.0, 'upper': 78.0}}},
            ValueError,
            ['lower 78.0 == upper 78.0'],
        ),
    ],
)
def test_case_types_api(data, error, words):
    with pytest.raises(error) as err:
        case_from_dict({**BASE, **data})
    assert isinstance(err.value, CaseError)
    for w in words:
        assert w in str(err.value)


@pytest.mark.parametrize(
    'data',
    [
        {'driver': {'maxiter': np.int64(50)}},
        {'driver': {'maxiter': np.int32(50), 'tol': np.float32(1e-6)}},
        {'design': {'speed': np.float64(80.0)}},
        {'design': {'cavitator_diameter': np.float32(0.07)}},
        {'design_variables': {'speed': {'lower': np.int64(76), 'upper': np.float64(200.0)}}},
        {
            'constraints': {'maneuver': {'max_time': np.float64(5.0), 'intervals': np.int64(40)}},
        },
    ],
)
def test_numpy_scalars_are_numbers(data):
    case = case_from_dict({**BASE, **data})
    check_case(case)


@pytest.mark.parametrize(
    'edit, words',
    [
        (lambda c: c.bounds.update(speed=(100.0, 90.0)), ['lower 100.0 > upper 90.0']),
        (lambda c: c.bounds.update(speed=(78.0, 78.0)), ['lower 78.0 == upper 78.0']),
        (lambda c: c.driver.update(name='NEWTON'), ['driver.name', 'NEWTON']),
        (lambda c: c.driver.update(radius=0.1), ['RandomRestart']),
        (lambda c: c.driver.update(maxiter=0), ['driver.maxiter']),
        (lambda c: c.bounds.clear(), ['at least one']),
    ],
)
def test_hand_edited_case_is_refused(edit, words):
    from scmdao.problem.builder import build_problem

    case = load_case(A1)
    edit(case)
    for fn in (check_case, build_problem):
        with pytest.raises(CaseError) as err:
            fn(case)
        for w in words:
            assert w in str(err.value)


# ---------------------------------------------------------------------------------------------
# options of every subcommand: (argv after the case, words)

OPTIONS = [
    ('trim', ['--speed', 'abc'], ['--speed', 'abc', 'number']),
    ('trim', ['--speed', '0'], ['--speed', '> 0']),
    ('trim', ['--speed', '-5'], ['--speed', '-5', '> 0']),
    ('trim', ['--speed', 'nan'], ['--speed', 'nan', 'finite']),
    ('trim', ['--speed', 'inf'], ['--speed', 'finite']),
    ('trim', ['--speed', '1e400'], ['--speed', 'finite']),
    ('trim', ['--load-factor', '0.5'], ['--load-factor', '0.5', '>= 1']),
    ('trim', ['--load-factor', 'x'], ['--load-factor', 'number']),
    ('trim', ['--load-factor', 'nan'], ['--load-factor', 'finite']),
    ('trim', ['--load-factor', '-2'], ['--load-factor', '>= 1']),
    ('trim', ['--json', '{tmp}/missing/t.json'], ['--json', 'does not exist']),
    ('trim', ['--json', '{tmp}'], ['--json', 'is a directory']),
    ('trim', ['--json', '{file}/t.json'], ['--json', 'which is a file']),
    ('maneuver', ['--heading', '0'], ['--heading', '> 0']),
    ('maneuver', ['--heading', '-40'], ['--heading', '> 0']),
    ('maneuver', ['--heading', 'nan'], ['--heading', 'finite']),
    ('maneuver', ['--heading', 'left'], ['--heading', 'number']),
    ('maneuver', ['--intervals', '0'], ['--intervals', '>= 4']),
    ('maneuver', ['--intervals', '2'], ['--intervals', '>= 4']),
    ('maneuver', ['--intervals', '-1'], ['--intervals', '>= 4']),
    ('maneuver', ['--intervals', '4.5'], ['--intervals', 'integer']),
    ('maneuver', ['--intervals', 'x'], ['--intervals', 'integer']),
    ('maneuver', ['--out', '{file}'], ['--out', 'is a file']),
    ('maneuver', ['--out', '{file}/sub'], ['--out', 'which is a file']),
    ('map', ['--grid', 'abc'], ['--grid', 'NxM']),
    ('map', ['--grid', '21'], ['--grid', 'NxM']),
    ('map', ['--grid', '1x5'], ['--grid', '>= 2']),
    ('map', ['--grid', '0x0'], ['--grid', '>= 2']),
    ('map', ['--grid=-3x3'], ['--grid', '>= 2']),
    ('map', ['--grid', '3x3x3'], ['--grid', 'NxM']),
    ('map', ['--tmax', 'abc'], ['--tmax', 'number']),
    ('map', ['--tmax', '-1'], ['--tmax', '> 0']),
    ('map', ['--tmax', '0'], ['--tmax', '> 0']),
    ('map', ['--tmax', 'nan'], ['--tmax', 'finite']),
    ('map', ['--tmax', ''], ['--tmax', 'comma-separated']),
    ('map', ['--tmax', '5,,4'], ['--tmax', 'comma-separated']),
    ('map', ['--x-range', '0.05'], ['--x-range', 'LOWER,UPPER']),
    ('map', ['--x-range', 'a,b'], ['--x-range', 'number']),
    ('map', ['--x-range', '0.09,0.03'], ['--x-range', 'LOWER < UPPER']),
    ('map', ['--x-range', '0.05,0.05'], ['--x-range', 'LOWER < UPPER']),
    ('map', ['--y-range', 'nan,100'], ['--y-range', 'finite']),
    ('map', ['--y-range', '1,2,3'], ['--y-range', 'LOWER,UPPER']),
    ('map', ['--procs-per-model', '0'], ['--procs-per-model', '>= 1']),
    ('map', ['--procs-per-model', '-1'], ['--procs-per-model', '>= 1']),
    ('map', ['--procs-per-model', 'two'], ['--procs-per-model', 'integer']),
    ('map', ['--x', 'wingspan'], ['wingspan', 'not a design variable']),
    ('map', ['--x', 'speed'], ['must differ', 'speed']),
    ('map', ['--x', 'fin_span'], ['fin_span', 'no bounds']),
    ('map', ['--out', '{file}'], ['--out', 'is a file']),
    ('run', ['--out', '{file}'], ['--out', 'is a file']),
    ('run', ['--out', '{file}/below'], ['--out', 'which is a file']),
    ('run', ['--n2-dir', '{file}'], ['--n2-dir', 'is a file']),
    ('run', ['--n2-dir', '{file}/below'], ['--n2-dir', 'which is a file']),
    ('run', ['--resume', '--out', '{tmp}/never'], ['--resume', 'no recorder file']),
    ('run', ['--bogus'], ['unrecognized arguments', '--bogus']),
    ('n2', ['--out', '{file}'], ['--out', 'is a file']),
    ('plot', ['--out', '{file}'], ['--out', 'is a file']),
]


@pytest.mark.parametrize(
    'command, argv, words', OPTIONS, ids=[f'{c}{"_".join(a)}' for c, a, _ in OPTIONS]
)
def test_option_cli(command, argv, words, tmp_path, a1_run):
    a_file = tmp_path / 'a_file'
    a_file.write_text('x')
    argv = [a.format(tmp=tmp_path, file=a_file) for a in argv]
    case = 'cases/b_active.toml' if command == 'map' else A1
    first = a1_run / 'cases.sql' if command == 'plot' else case
    more = ['--out', tmp_path / 'o'] if command == 'map' and '--out' not in argv else []
    assert_refused(cli(command, first, *argv, *more), words)


def test_unknown_command():
    assert_refused(cli_process('optimize', A1), ['invalid choice', 'optimize'])


@pytest.mark.integration
@pytest.mark.parametrize(
    'argv, words',
    [
        (['trim', A1, '--speed', 'nan'], ['--speed', 'finite']),
        (['maneuver', A1, '--intervals', '2'], ['--intervals', '>= 4']),
        (['map', 'cases/b_active.toml', '--grid', '1x5'], ['--grid', '>= 2']),
        (['front', 'cases/c_active.toml', '--tmax', '5:4:3'], ['--tmax']),
        (['n2', 'nope.toml'], ['nope.toml', 'does not exist']),
        (['plot', 'nope.sql'], ['nope.sql']),
        (['info', '--debug', '--bogus'], ['--bogus']),
    ],
    ids=lambda v: v[0] if isinstance(v, list) else None,
)
def test_every_command_refuses_in_a_process_of_its_own(argv, words, tmp_path):
    # what the in-process cases cannot see: import-time output, once-per-process notices and
    # writes to the file descriptors themselves
    assert_refused(cli_process(*argv, cwd=Path.cwd()), words)


# ---------------------------------------------------------------------------------------------
# output paths: a run refused for any reason leaves an existing run's recorder as it was


@pytest.mark.parametrize(
    'argv, words',
    [
        (['run', 'BAD', '--out', '{out}'], ['lower 78.0 == upper 78.0']),
        (['run', A1, '--out', '{out}', '--n2-dir', '{file}'], ['--n2-dir']),
        (['run', A1, '--out', '{out}', '--n2-dir', '{file}/x'], ['--n2-dir']),
        (['map', 'cases/b_active.toml', '--out', '{out}', '--tmax', '-1'], ['--tmax']),
        (['map', 'cases/b_active.toml', '--out', '{out}', '--procs-per-model', '0'], ['--procs']),
        (['map', 'cases/b_active.toml', '--out', '{out}', '--grid', '1x1'], ['--grid']),
        (['map', 'cases/b_active.toml', '--out', '{out}', '--x', 'mass'], ['mass']),
        (['run', 'cases/nominal.toml', '--out', '{out}', '--resume'], ['holds case']),
    ],
)
def test_refused_run_keeps_the_existing_recorder(argv, words, existing_run, tmp_path):
    out, n = existing_run
    bad = _write(tmp_path, 'bad.toml', '[design_variables.speed]\nlower = 78.0\nupper = 78.0\n')
    a_file = _write(tmp_path, 'a_file', 'x')
    argv = [bad if a == 'BAD' else a.format(out=out, file=a_file) for a in argv]
    assert_refused(cli(*argv), words)
    assert n_cases(out / 'cases.sql') == n
    assert json.loads((out / 'summary.json').read_text())['status'] == 'complete'


@pytest.mark.skipif(ROOT, reason='root writes into read-only directories')
def test_read_only_out(tmp_path):
    ro = tmp_path / 'ro'
    ro.mkdir()
    ro.chmod(0o500)
    try:
        assert_refused(cli('run', A1, '--out', ro / 'x'), ['--out', 'read-only'])
    finally:
        ro.chmod(0o700)


def test_unwritable_out():
    # /proc takes no new directories, even for root
    assert_refused(cli('run', A1, '--out', '/proc/scmdao-test-out'), ['/proc/scmdao-test-out'])


def test_locked_out_names_the_other_run(existing_run):
    out, n = existing_run
    (out / '.scmdao.lock').write_text(
        json.dumps(
            {
                'pid': os.getppid(),  # a live process that is not this one
                'host': os.uname().nodename,
                'started': 'now',
                'command': 'scmdao run other',
            }
        )
    )
    import socket

    if socket.gethostname() != os.uname().nodename:
        pytest.skip('host names differ')
    proc = cli('run', A1, '--out', out, '--quiet', '--n2-dir', out / 'n2')
    assert_refused(proc, ['in use by another run', f'pid {os.getppid()}', 'scmdao run other'])
    assert n_cases(out / 'cases.sql') == n


# ---------------------------------------------------------------------------------------------
# recorders


def _foreign(path):
    prob = om.Problem(reports=False)
    prob.model.add_subsystem('p', om.ExecComp('f = (x - 3) ** 2'), promotes=['*'])
    prob.model.add_design_var('x', lower=-10, upper=10)
    prob.model.add_objective('f')
    prob.driver = om.ScipyOptimizeDriver(optimizer='SLSQP')
    prob.driver.add_recorder(om.SqliteRecorder(str(path)))
    prob.setup()
    prob.run_driver()
    prob.cleanup()
    return path


RECORDERS = {
    'corrupt': ['not a readable recorder file'],
    'truncated': ['not a readable recorder file'],
    'empty': ['is empty'],
    'not-sqlite': ['not a readable recorder file'],
    'sqlite-without-cases': ['holds no OpenMDAO driver cases'],
    'foreign-problem': ['another problem'],
    'missing': ['no recorder file'],
    # a recorder that would run its author's code when OpenMDAO unpickles it (issue of the
    # untrusted files; tests/test_untrusted_recorders.py has every table and the MPI file)
    'payload-system-metadata': ['system_metadata', 'subprocess.check_call', 'refused'],
    'payload-solver-metadata': ['solver_metadata', 'subprocess.check_call', 'refused'],
}


def _recorder(kind, a1_run, tmp_path):
    rec = tmp_path / kind / 'cases.sql'
    rec.parent.mkdir()
    src = (a1_run / 'cases.sql').read_bytes()
    if kind == 'corrupt':
        rec.write_bytes(src[:100] + os.urandom(4096) + src[4196:])
    elif kind == 'truncated':
        rec.write_bytes(src[: len(src) // 3])
    elif kind == 'empty':
        rec.write_bytes(b'')
    elif kind == 'not-sqlite':
        rec.write_text('hello\n')
    elif kind == 'sqlite-without-cases':
        con = sqlite3.connect(rec)
        con.execute('CREATE TABLE t (a)')
        con.commit()
        con.close()
    elif kind == 'foreign-problem':
        _foreign(rec)
    elif kind.startswith('payload-'):
        from tests.test_untrusted_recorders import plant

        rec.write_bytes(src)
        plant(rec, kind.removeprefix('payload-').replace('-', '_'), tmp_path / 'ran')
    return rec


@pytest.mark.parametrize('kind', RECORDERS)
def test_plot_refuses_a_bad_recorder(kind, a1_run, tmp_path):
    rec = _recorder(kind, a1_run, tmp_path)
    assert_refused(cli('plot', rec), RECORDERS[kind])
    assert not (rec.parent / 'history.png').exists()
    assert not (tmp_path / 'ran').exists()  # no planted payload ran


@pytest.mark.parametrize('kind', [k for k in RECORDERS if k != 'missing'])
def test_resume_refuses_a_bad_recorder(kind, a1_run, tmp_path):
    rec = _recorder(kind, a1_run, tmp_path)
    before = rec.read_bytes()
    words = ['does not record which case'] if kind == 'foreign-problem' else RECORDERS[kind]
    if kind.startswith('payload-'):
        words = ['--resume', 'subprocess.check_call']
    proc = cli('run', A1, '--out', rec.parent, '--resume', '--quiet', '--n2-dir', tmp_path)
    assert_refused(proc, words)
    assert rec.read_bytes() == before
    assert not (rec.parent / 'cases.part1.sql').exists()
    assert not (tmp_path / 'ran').exists()


@pytest.mark.parametrize(
    'kind, case, words',
    [
        ('map', A1, ['holds a map', 'allowed: the recorder of a study']),
        ('study', 'cases/nominal.toml', ["holds case 'a1_reduced'", "case 'nominal'"]),
        ('edited', A1, ['before an edit']),
    ],
)
def test_resume_refuses_another_run(kind, case, words, a1_run, tmp_path):
    out = tmp_path / 'r'
    shutil.copytree(a1_run, out)
    n = n_cases(out / 'cases.sql')
    if kind == 'map':
        write_identity(out / 'cases.sql', 'map', load_case(A1))
    if kind == 'edited':
        text = Path(A1).read_text().replace('tol = 1e-10', 'tol = 1e-9')
        case = _write(tmp_path, 'a1_reduced.toml', text)
    proc = cli('run', case, '--out', out, '--resume', '--quiet', '--n2-dir', tmp_path)
    assert_refused(proc, words)
    assert n_cases(out / 'cases.sql') == n
    assert not (out / 'cases.part1.sql').exists()


@pytest.mark.integration
def test_plot_of_a_study_recorder_still_works(a1_run, tmp_path):
    proc = cli('plot', a1_run / 'cases.sql', '--out', tmp_path / 'p')
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / 'p' / 'history.png').is_file()


# ---------------------------------------------------------------------------------------------
# the API raises the same family


@pytest.mark.parametrize(
    'call, error, words',
    [
        (lambda sc: sc.trim(None, speed=float('nan')), ValueError, ['speed', 'nan']),
        (lambda sc: sc.trim(None, speed=-5.0), ValueError, ['speed', '-5']),
        (lambda sc: sc.trim(None, load_factor=0.5), ValueError, ['load_factor', '0.5']),
        (lambda sc: sc.maneuver(None, heading_change_deg=0.0), ValueError, ['heading']),
        (lambda sc: sc.maneuver(None, heading_change_deg='x'), TypeError, ['heading']),
        (lambda sc: sc.maneuver(None, intervals=2), ValueError, ['intervals', '>= 4']),
        (lambda sc: sc.maneuver(None, intervals=0), ValueError, ['intervals', '>= 4']),
        (lambda sc: sc.maneuver(None, intervals=40.0), TypeError, ['intervals', 'integer']),
        (lambda sc: sc.make_design(speed=float('inf')), ValueError, ['speed']),
        (
            lambda sc: sc.run_map(sc.load_case('cases/b_active.toml'), procs_per_model=0),
            ValueError,
            ['--procs-per-model', '>= 1'],
        ),
        (
            lambda sc: sc.run_map(sc.load_case('cases/b_active.toml'), max_times=[-1.0]),
            ValueError,
            ['max_times', '> 0'],
        ),
        (
            lambda sc: sc.run_map(sc.load_case('cases/b_active.toml'), grid=(1, 3)),
            ValueError,
            ['grid', '>= 2'],
        ),
        (
            lambda sc: sc.run_study(sc.load_case(A1), 'README.md'),
            ValueError,
            ['--out', 'is a file'],
        ),
    ],
)
def test_api_raises_the_input_error_family(call, error, words):
    import scmdao.api as sc

    with pytest.raises(error) as err:
        call(sc)
    for w in words:
        assert w in str(err.value)


@pytest.mark.parametrize(
    'args',
    [
        ['--debug', 'run', 'nope.toml'],
        ['run', '--debug', 'nope.toml'],
        ['--debug', 'map', 'nope.toml', '--grid', '2x2'],
        ['maneuver', 'nope.toml', '--debug'],
    ],
)
def test_debug_before_or_after_the_subcommand_shows_the_traceback(args, tmp_path):
    proc = cli(*args, cwd=tmp_path)
    assert proc.returncode != 0
    assert 'Traceback' in proc.stderr and 'CaseError' in proc.stderr, proc.stderr


def test_without_debug_no_traceback(tmp_path):
    assert_refused(cli_process('run', 'nope.toml', cwd=tmp_path), ['nope.toml', 'does not exist'])


# ---------------------------------------------------------------------------------------------
# names are names: a case name is one safe path component, and no output leaves its folder

# TOML text of the name (its escapes), and what the message shows of it
BAD_NAMES = {
    'dotdot': ('..', "'..'"),
    'dot': ('.', "'.'"),
    'slash': ('a/b', "'a/b'"),
    'backslash': ('a\\\\b', "'a\\\\b'"),
    'nul': ('a\\u0000b', "'a\\x00b'"),
    'empty': ('', "''"),
    'overlong': ('x' * 65, 'xxxxxxxx'),
    'leading-dash': ('-rf', "'-rf'"),
    'hidden': ('.hidden', "'.hidden'"),
    'space': ('a b', "'a b'"),
    'non-ascii': ('caf\\u00e9', "'café'"),
}
NAME_RULE = 'allowed: one path component of 1 to 64 ASCII letters'


def _precious(folder):
    for name in ('summary.json', 'report.md', 'cases.sql'):
        (folder / name).write_text('precious\n')


def _untouched(folder):
    for name in ('summary.json', 'report.md', 'cases.sql'):
        assert (folder / name).read_text() == 'precious\n', name
    assert not (folder / 'out').exists() and not (folder / 'n2_diagrams').exists()


@pytest.mark.parametrize('kind', BAD_NAMES)
def test_bad_name_cli(kind, tmp_path):
    text, shown = BAD_NAMES[kind]
    path = _write(tmp_path, 'c.toml', f'name = "{text}"\n' + SPEED)
    _precious(tmp_path)
    assert_refused(cli('run', path, cwd=tmp_path), ['name = ', shown, 'not a safe name', NAME_RULE])
    _untouched(tmp_path)


@pytest.mark.parametrize(
    'argv',
    [['run'], ['maneuver'], ['map', '--grid', '2x2'], ['front', '--tmax', '4:5:2'], ['n2']],
    ids=lambda a: a[0],
)
def test_dotdot_name_refused_by_every_command(argv, tmp_path):
    # the finding: name = ".." made `scmdao run` write summary.json, report.md and cases.sql
    # into the working directory (out/..)
    text = Path(A1).read_text().replace('name = "a1_reduced"', 'name = ".."', 1)
    path = _write(tmp_path, 'dotdot.toml', text)
    _precious(tmp_path)
    assert_refused(cli(argv[0], path, *argv[1:], cwd=tmp_path), ["name = '..'", NAME_RULE])
    _untouched(tmp_path)


def test_name_from_the_file_name_is_checked_too(tmp_path):
    path = _write(tmp_path, '.hidden.toml', SPEED)
    assert_refused(cli('run', path), ['name (from the file name', "'.hidden'", NAME_RULE])


@pytest.mark.parametrize('kind', BAD_NAMES)
def test_bad_name_api(kind):
    name = json.loads(f'"{BAD_NAMES[kind][0]}"')  # the same escapes as TOML's
    with pytest.raises(CaseError, match='not a safe name'):
        case_from_dict({**BASE, 'name': name})


@pytest.mark.parametrize('name', [3, None, ['a'], b'a'])
def test_name_of_another_type_api(name):
    with pytest.raises(CaseError) as err:
        case_from_dict({**BASE, 'name': name})
    assert isinstance(err.value, TypeError) and 'must be a string' in str(err.value)


def test_an_edited_name_is_refused_before_anything_is_written(tmp_path):
    from scmdao.problem.study import run_study

    case = load_case(A1)
    case.name = '..'
    with pytest.raises(CaseError, match="case.name = '..' is not a safe name"):
        run_study(case, tmp_path / 'o', quiet=True, n2_dir=None)
    assert not (tmp_path / 'o').exists()


@pytest.mark.parametrize('what', ['summary.json', 'cases.sql', 'n2'])
def test_an_output_linked_out_of_its_folder_is_refused(what, existing_run, tmp_path):
    out, n = existing_run
    victim = _write(tmp_path, 'victim.txt', 'precious\n')
    n2 = tmp_path / 'n2'
    n2.mkdir()
    if what == 'n2':
        (n2 / 'a1_reduced.html').symlink_to(victim)
        words = ['--n2-dir', 'a1_reduced.html', 'outside the output folder']
    else:
        (out / what).unlink()
        (out / what).symlink_to(victim)
        words = ['--out', what, 'outside the output folder']
    assert_refused(cli('run', A1, '--out', out, '--n2-dir', n2, '--quiet'), words)
    assert victim.read_text() == 'precious\n'
    if what != 'cases.sql':
        assert n_cases(out / 'cases.sql') == n


def test_inside_refuses_what_resolves_outside(tmp_path):
    from scmdao.core.errors import InputError
    from scmdao.core.paths import inside

    assert inside(tmp_path, 'a', '..', 'b') == tmp_path / 'a' / '..' / 'b'
    for parts in (['..'], ['a', '..', '..', 'x'], ['/etc/passwd']):
        with pytest.raises(InputError, match='outside the output folder'):
            inside(tmp_path, *parts)


# ---------------------------------------------------------------------------------------------
# work is bounded before it starts: each limit active at its documented value


def _documented_limits():
    """The limits table of docs/studies.md: name -> (soft, hard)."""
    rows = {}
    for line in Path('docs/studies.md').read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip('|').split('|')]
        if len(cells) >= 4 and cells[0].startswith('`') and cells[0].endswith('`'):
            try:
                rows[cells[0].strip('`')] = (
                    int(cells[2].replace(',', '')),
                    int(cells[3].replace(',', '')),
                )
            except ValueError:
                continue
    return rows


def test_every_limit_is_documented_at_its_value():
    from scmdao.core.work import LIMITS

    documented = _documented_limits()
    assert documented == {k: (v.soft, v.hard) for k, v in LIMITS.items()}


@pytest.mark.parametrize('name', sorted(_documented_limits()))
def test_each_limit_is_active_at_its_documented_value(name, capsys, monkeypatch):
    from scmdao.core import work
    from scmdao.core.errors import InputError
    from scmdao.core.work import check

    monkeypatch.setattr(work, '_announced', set())

    soft, hard = _documented_limits()[name]
    assert check(name, soft, 'k') == soft  # at the soft limit: runs, without a word
    assert capsys.readouterr().err == ''
    if soft < hard:
        with pytest.raises(InputError, match=f'above the soft limit of {soft} .*--yes'):
            check(name, soft + 1, 'k')
        assert check(name, hard, 'k', allow_large=True) == hard
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and 'large run' in err[0] and ' GB' in err[0], err
    for allow in (False, True):
        with pytest.raises(InputError, match=f'above the hard limit of {hard} .*nothing was'):
            check(name, hard + 1, 'k', allow_large=allow)


MANEUVER = '[constraints.maneuver]\nmax_time = 5.0\n'
LIMIT_CLI = [
    (['map', 'cases/b_active.toml', '--grid', '51x50'], ['--grid 51x50', 'soft limit of 2500']),
    (['map', 'cases/b_active.toml', '--grid', '201x200', '--yes'], ['hard limit of 40000']),
    (['map', 'cases/b_active.toml', '--grid', '2000x2000'], ['4000000', 'hard limit of 40000']),
    (['map', 'cases/b_active.toml', '--grid', '100000x100000'], ['hard limit of 40000']),
    (['maneuver', A1, '--intervals', '201'], ['--intervals = 201', 'soft limit of 200']),
    (['maneuver', A1, '--intervals', '1001', '--yes'], ['hard limit of 1000']),
    (['maneuver', A1, '--intervals', '20000'], ['--intervals = 20000', 'hard limit of 1000']),
    (
        ['front', 'cases/c_sweep.toml', '--tmax', '3:8:21', '--refine', '0'],
        ['--tmax', '= 21', 'soft limit of 20'],
    ),
    # the limits the refinement may add count before anything runs
    (
        ['front', 'cases/c_sweep.toml', '--tmax', '3:8:13', '--refine', '8'],
        ['--tmax (K) + --refine = 21', 'soft limit of 20'],
    ),
    (['front', 'cases/c_sweep.toml', '--tmax', '3:8:101', '--yes'], ['hard limit of 100']),
    (['front', 'cases/c_sweep.toml', '--tmax', '3:8:1000000000'], ['hard limit of 100']),
    (['run', SPEED + MANEUVER + 'intervals = 201\n'], ['intervals = 201', 'soft limit of 200']),
    (['run', SPEED + MANEUVER + 'intervals = 1001\n'], ['intervals = 1001', 'hard limit']),
    (['run', SPEED + MANEUVER + f'[sweep]\nmax_time = {[5.0] * 21}\n'], ['soft limit of 20']),
    (['run', SPEED + MANEUVER + f'[sweep]\nmax_time = {[5.0] * 101}\n'], ['hard limit of 100']),
    (
        ['run', SPEED + '[driver]\nname = "RandomRestart"\nmax_samples = 501\n'],
        ['soft limit of 500'],
    ),
    (['run', SPEED + '[driver]\nname = "RandomRestart"\nmax_samples = 10001\n'], ['hard']),
    (['run', SPEED + '[driver]\nname = "RandomRestart"\nsearch_batch = 501\n'], ['soft limit']),
    (['run', SPEED + '[driver]\nname = "GlobalSearch"\nn_samples = 1025\n'], ['soft limit']),
    (['run', SPEED + '[driver]\nname = "GlobalSearch"\nn_samples = 16385\n'], ['hard limit']),
    (['run', SPEED + '[driver]\nname = "GlobalSearch"\nn_screen = 65\n'], ['soft limit of 64']),
    (['run', SPEED + '[driver]\nname = "GlobalSearch"\nn_starts = 17\n'], ['soft limit of 16']),
    (['run', SPEED + '[driver]\nname = "GlobalSearch"\nn_starts = 129\n'], ['hard limit of 128']),
]


@pytest.mark.parametrize(
    'argv, words', LIMIT_CLI, ids=[f'{a[0]}-{i}' for i, (a, _) in enumerate(LIMIT_CLI)]
)
def test_a_run_above_a_limit_is_refused_before_it_starts(argv, words, tmp_path):
    if argv[0] == 'run':
        argv = ['run', _write(tmp_path, 'big.toml', argv[1]), '--n2-dir', tmp_path / 'n2']
    assert_refused(cli(*argv, '--out', tmp_path / 'o', cwd=Path.cwd()), words)
    assert not (tmp_path / 'o').exists()


def test_yes_starts_a_large_run_after_its_estimate(tmp_path, monkeypatch):
    from scmdao.core import work

    monkeypatch.setattr(work, '_announced', set())
    # past the soft limit with --yes: the estimate is printed before anything starts (here the
    # run is then refused for another reason, so that nothing runs)
    proc = cli(
        'map',
        'cases/b_active.toml',
        '--grid',
        '51x50',
        '--yes',
        '--x',
        'wingspan',
        '--out',
        tmp_path / 'o',
    )
    err = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(err) == 2, err
    assert err[0].startswith('scmdao: large run: --grid 51x50') and 'min and' in err[0], err
    assert 'wingspan' in err[1]


@pytest.mark.parametrize(
    'call, words',
    [
        (lambda sc: sc.run_map(sc.load_case('cases/b_active.toml'), grid=(51, 50)), ['soft']),
        (
            lambda sc: sc.run_map(
                sc.load_case('cases/b_active.toml'), grid=(201, 200), allow_large=True
            ),
            ['hard limit of 40000'],
        ),
        (lambda sc: sc.maneuver(None, intervals=1001), ['intervals = 1001', 'hard limit']),
        (lambda sc: sc.maneuver_nlp(20000), ['intervals = 20000', 'hard limit']),
        (lambda sc: sc.maneuver(None, starts=21), ['starts = 21', 'hard limit of 20']),
        (lambda sc: sc.maneuver(None, start_load_factors=[1.5] * 21), ['start_load_factors']),
        (
            lambda sc: sc.map_grid(sc.load_case(A1), 'speed', 'cavitator_diameter', 10**9, 2),
            ['hard limit'],
        ),
    ],
)
def test_api_limits(call, words):
    import scmdao.api as sc

    with pytest.raises(sc.InputError) as err:
        call(sc)
    for w in words:
        assert w in str(err.value)


# ---------------------------------------------------------------------------------------------
# the API refuses what it cannot use, at the door (the findings' calls first)

D = {'cavitator_diameter': 0.08, 'speed': 78.0}


@pytest.mark.parametrize(
    'call, words',
    [
        (lambda sc: sc.load_case(None), ['case file = None', 'path']),
        (lambda sc: sc.load_case('a\x00b.toml'), ['not a path']),
        (lambda sc: sc.trim(D, speed=[78, 80]), ['speed = [78, 80]', 'number']),
        (lambda sc: sc.trim(D, load_factor=None), ['load_factor = None', 'number']),
        (lambda sc: sc.trim(D, speed='90'), ["speed = '90'", 'number']),
        (lambda sc: sc.trim(D, speed=True), ['speed = True', 'number']),
        (lambda sc: sc.trim(D, guess=[0.0] * 14), ['guess has 14 entries', '15']),
        (lambda sc: sc.trim(D, constrained='no'), ["constrained = 'no'", 'True or False']),
        (lambda sc: sc.maneuver(D, env='water'), ["env = 'water'", 'Environment']),
        (lambda sc: sc.maneuver(D, warm_start='x'), ["warm_start = 'x'", 'ManeuverResult']),
        (lambda sc: sc.maneuver(D, speed='90'), ["speed = '90'", 'number']),
        (lambda sc: sc.maneuver(D, limits=sc.DEFAULT_LIMITS), ['limits', 'ManeuverLimits']),
        (lambda sc: sc.maneuver(D, start_load_factors=[0.5]), ['start_load_factors[0]', '>= 1']),
        (lambda sc: sc.maneuver(D, level_guess='x'), ['level_guess']),
        (lambda sc: sc.make_design({'speed': '90'}), ["'speed' = '90'", 'not a number']),
        (lambda sc: sc.make_design({'speed': True}), ["'speed' = True", 'not a number']),
        (lambda sc: sc.make_design('x'), ['design', 'mapping']),
        (lambda sc: sc.cavitation_number('90', sc.DEFAULT_ENVIRONMENT), ["speed = '90'"]),
        (lambda sc: sc.cavitation_number(0.0, sc.DEFAULT_ENVIRONMENT), ['speed = 0.0', '> 0']),
        (lambda sc: sc.max_radius(0.08, 0.0), ['sigma = 0.0', '> 0']),
        (lambda sc: sc.breguet_range(78.0, 150.0, 0.0), ['thrust = 0.0', '> 0']),
        (lambda sc: sc.loads(None, [0.0] * 12, [0.0] * 6), ['vehicle = None', 'Vehicle']),
        (lambda sc: sc.state_derivative(None, [0.0] * 11, [0.0] * 6), ['state has 11']),
        (lambda sc: sc.casadi_functions(sc.vehicle_from_design(), 'SX'), ['casadi.SX']),
        (lambda sc: sc.vehicle_from_design(None, env='water'), ["env = 'water'"]),
        (lambda sc: sc.performance(None, sc.DEFAULT_ENVIRONMENT), ['design = None']),
        (lambda sc: sc.read_map('nope.sql'), ['nope.sql']),
        (lambda sc: sc.run_study(sc.load_case(A1), 'o', quiet='yes'), ["quiet = 'yes'"]),
        (lambda sc: sc.run_map(sc.load_case(A1), grid=(3, True)), ['grid[1] = True']),
        (lambda sc: sc.build_problem('cases/a1_reduced.toml'), ['case', 'Case']),
        (lambda sc: sc.map_grid(sc.load_case(A1), 'speed', 'speed', 3, 3), ['must differ']),
        (lambda sc: sc.case_from_dict(None), ['case = None', 'dict']),
    ],
)
def test_api_refuses_at_the_door(call, words):
    import scmdao.api as sc

    with pytest.raises(sc.InputError) as err:
        call(sc)
    for w in words:
        assert w in str(err.value), (w, str(err.value))


def _deep(tmp_path, n=5000):
    return _write(tmp_path, 'deep.toml', 'a = ' + '[' * n + ']' * n + '\n')


def test_deep_case_file_cli(tmp_path):
    assert_refused(cli('run', _deep(tmp_path)), ['deep.toml', 'nests', 'at most 16 levels'])


def test_deep_case_file_api(tmp_path):
    with pytest.raises(CaseError, match='nests'):
        load_case(_deep(tmp_path))
    with pytest.raises(CaseError, match='deeper than 16 levels'):
        load_case(_deep(tmp_path, 30))


def test_huge_case_file_is_refused_unread(tmp_path):
    path = _write(tmp_path, 'huge.toml', '# ' + 'x' * (1 << 20) + '\n')
    assert_refused(cli('run', path), ['huge.toml', 'bytes', 'at most 1048576'])


# ---------------------------------------------------------------------------------------------
# a broken compile cache is never trusted: the maneuver in a process of its own, its cache
# entry broken (tests/core/test_compile_cache.py breaks it every other way, in this process)


def _maneuver_process(out, cache):
    import subprocess
    import sys

    from tests.cli import ENV

    return subprocess.run(
        [sys.executable, '-m', 'scmdao.cli', 'maneuver', A1, '--out', out],
        env=dict(ENV, SCMDAO_CACHE_DIR=str(cache)),
        capture_output=True,
        text=True,
        timeout=600,
    )


@pytest.fixture(scope='module')
def maneuver_cache(tmp_path_factory):
    """A cache holding the one entry that `scmdao maneuver` builds, built by a run of its own."""
    from scmdao.core import compile as cc

    if cc.compiler() is None:
        pytest.skip('no C compiler on this machine')
    root = tmp_path_factory.mktemp('maneuver_cache')
    proc = _maneuver_process(root / 'o', root / 'cache')
    assert proc.returncode == 0 and proc.stderr == '', proc.stderr[-2000:]
    (marker,) = (root / 'cache').glob('*.json.sha256')
    return root / 'cache', marker.name[: -len('.json.sha256')]


@pytest.mark.integration
@pytest.mark.parametrize('kind', ['truncated', 'json-not-json'])
def test_broken_compile_cache_is_rebuilt_not_trusted(kind, maneuver_cache, tmp_path):
    cache = tmp_path / 'cache'
    shutil.copytree(maneuver_cache[0], cache)
    lib, side = cache / f'{maneuver_cache[1]}.so', cache / f'{maneuver_cache[1]}.json'
    if kind == 'truncated':
        lib.write_bytes(lib.read_bytes()[: lib.stat().st_size // 2])
    else:
        side.write_text('not json {')
    proc = _maneuver_process(tmp_path / 'o', cache)
    err = proc.stderr.strip().splitlines()
    assert proc.returncode == 0, (proc.returncode, proc.stderr[-2000:])  # SIGBUS was -7
    assert len(err) == 1 and 'warning: compile cache entry' in err[0], err
    assert 'rebuilding it' in err[0] and 'Traceback' not in proc.stderr
    assert (tmp_path / 'o' / 'maneuver.json').is_file()
