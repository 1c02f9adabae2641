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
    'name-with-space': ('name = "a b"\n' + SPEED, ['name', 'spaces']),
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
    return rec


@pytest.mark.parametrize('kind', RECORDERS)
def test_plot_refuses_a_bad_recorder(kind, a1_run, tmp_path):
    rec = _recorder(kind, a1_run, tmp_path)
    assert_refused(cli('plot', rec), RECORDERS[kind])
    assert not (rec.parent / 'history.png').exists()


@pytest.mark.parametrize('kind', [k for k in RECORDERS if k != 'missing'])
def test_resume_refuses_a_bad_recorder(kind, a1_run, tmp_path):
    rec = _recorder(kind, a1_run, tmp_path)
    before = rec.read_bytes()
    words = ['does not record which case'] if kind == 'foreign-problem' else RECORDERS[kind]
    proc = cli('run', A1, '--out', rec.parent, '--resume', '--quiet', '--n2-dir', tmp_path)
    assert_refused(proc, words)
    assert rec.read_bytes() == before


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
            ['--tmax', '> 0'],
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
