"""
The XDSM of every case: each coupling of the model, the driver's variables, the files, the CLI.

The couplings are read here from the problem's own connection table (every input and the output
it is connected to, explicit or through promotion), apart from the way `scmdao.problem.xdsm`
reads them, and each must be an edge of the XDSM data into the discipline that reads it: from
the discipline that computes it, from the driver when its source is a design variable (the trim
unknowns are the driver's, so the level trim's thrust reaches the range from the driver), from
the user when it is a fixed value. The fast tier checks C-active (every discipline, the turn,
the maneuver, RandomRestart) and the nominal case (no turn, no maneuver, SLSQP); the integration
tier every case in ``cases/``.
"""

import json
import re
from pathlib import Path

import openmdao.api as om
import pytest

import scmdao.api as sc
from scmdao.core.errors import InputError, InputTypeError
from scmdao.problem.xdsm import DRIVER, USER
from tests.cli import run_here as cli

ROOT = Path(__file__).resolve().parents[1]
CASES = sorted(p.stem for p in (ROOT / 'cases').glob('*.toml'))
FAST = ('c_active', 'nominal')
A1 = 'cases/a1_reduced.toml'


def _case_param(name):
    marks = () if name in FAST else (pytest.mark.integration,)
    return pytest.param(name, marks=marks, id=name)


@pytest.fixture(scope='module')
def problems():
    """
    Each case's problem, built once for the module as `scmdao xdsm` builds it.

    Under a problem name of its own: OpenMDAO warns of a second problem of a name in a process,
    and the in-process commands of other tests print its warnings.
    """
    built = {}

    def get(name):
        if name not in built:
            case = sc.load_case(ROOT / 'cases' / f'{name}.toml')
            built[name] = sc.build_problem(case, name=f'test_xdsm_{name}')
        return built[name]

    return get


def _edges(data):
    """(from, to) -> the names an edge carries."""
    return {(e['from'], e['to']): e['name'].split(', ') for e in data['root']['edges']}


def _expected(prob):
    """
    What the XDSM must hold, from the problem's connections: ((from, to), name) pairs.

    Every connection into a discipline from outside it, and every objective and constraint into
    the driver; the design variables from the user (start) to the driver and back (optimum).
    """
    model = prob.model
    top = {s.name: s for s in model.system_iter(recurse=False)}
    disciplines = {n for n, s in top.items() if not isinstance(s, om.IndepVarComp)}
    io = model.get_io_metadata(return_rel_names=False)
    dvs = model.get_design_vars(get_sizes=False)
    dv_of = {m['source']: n for n, m in dvs.items()}
    want = []
    for target, source in model._conn_global_abs_in2out.items():
        t, s = target.split('.')[0], source.split('.')[0]
        assert t in disciplines, target  # only disciplines have inputs in this model
        if source in dv_of:
            want.append(((DRIVER, t), dv_of[source]))
        elif s not in disciplines:
            name = io[target if s == '_auto_ivc' else source]['prom_name']
            want.append(((USER, t), name))
        elif s != t:
            want.append(((s, t), io[source]['prom_name']))
    for name, m in {**model.get_objectives(), **model.get_constraints()}.items():
        want.append(((m['source'].split('.')[0], DRIVER), name))
    for name in dvs:
        want.append(((USER, DRIVER), f'{name}\u207d\u2070\u207e'))
        want.append(((DRIVER, USER), f'{name}*'))
    return want


def missing(prob, data):
    """The expected edges and names that the XDSM data lack."""
    edges = _edges(data)
    return [(pair, name) for pair, name in _expected(prob) if name not in edges.get(pair, ())]


@pytest.mark.parametrize('name', [_case_param(n) for n in CASES])
def test_every_coupling_and_driver_variable_is_in_the_xdsm(name, problems):
    prob = problems(name)
    data = sc.xdsm_data(prob)
    assert missing(prob, data) == []
    nodes = [n['id'] for n in data['root']['nodes']]
    disciplines = [
        s.name for s in prob.model.system_iter(recurse=False) if not isinstance(s, om.IndepVarComp)
    ]
    assert nodes == [DRIVER, *disciplines]
    assert data['root']['workflow'] == [DRIVER, disciplines]
    # the statement names every design variable and constraint, one a line, and the objective
    statement = data['root']['optpb']
    for key in (*prob.model.get_design_vars(), *prob.model.get_constraints()):
        assert re.search(rf'^    {re.escape(key)}( \(\d+\))? ', statement, re.M), key
    for key in prob.model.get_objectives():
        assert re.search(rf'^(maximize|minimize) {re.escape(key)}\b', statement, re.M), key


def test_c_active_reads_as_the_model(problems):
    # the disciplines a reader of the problem expects, and the couplings written out once
    data = sc.xdsm_data(problems('c_active'))
    root = data['root']
    assert [n['id'] for n in root['nodes']] == [
        DRIVER,
        'geometry',
        'cavity',
        'level_trim',
        'turn_trim',
        'performance',
        'maneuver',
    ]
    assert root['nodes'][0]['name'] == 'RandomRestart (SLSQP)'
    edges = _edges(data)
    assert edges[('geometry', 'cavity')] == ['afterbody_x']
    for trim in ('level_trim', 'turn_trim'):
        assert edges[('geometry', trim)] == ['mass', 'x_cm', 'inertia_axial', 'inertia_transverse']
        assert edges[('cavity', trim)] == ['cavitation_number']
    # the maneuver's NLP takes the design and evaluates its mass and cavity itself: no coupling
    assert ('geometry', 'maneuver') not in edges and ('cavity', 'maneuver') not in edges
    assert 'fin_span' in edges[(DRIVER, 'maneuver')]
    assert edges[('geometry', 'performance')] == ['mass']
    assert edges[('performance', DRIVER)] == ['range']
    assert edges[('maneuver', DRIVER)] == ['maneuver_time']
    assert 'level_trim.thrust' in edges[(DRIVER, 'performance')]
    assert 'level_trim.thrust' in edges[(DRIVER, 'maneuver')]  # the maneuver's further start
    assert edges[(USER, 'geometry')] == ['nose_radius', 'aft_radius']  # fixed in every case
    statement = root['optpb']
    assert 'driver: RandomRestartDriver (SLSQP)' in statement
    assert 'maximize range m' in statement
    assert 'cavitator_diameter in [0.04, 0.11] m' in statement
    assert 'maneuver_time <= 4.5 s' in statement
    assert 'mass in [140, 160] kg' in statement
    assert 'turn_trim.force_residual (3) = 0 N' in statement


def test_the_check_finds_a_lost_coupling(problems):
    # the check fails when an edge loses a name, or an edge is gone
    prob = problems('nominal')
    data = sc.xdsm_data(prob)
    assert missing(prob, data) == []
    for edge in data['root']['edges']:
        if (edge['from'], edge['to']) == ('geometry', 'cavity'):
            edge['name'] = ''
    data['root']['edges'] = [e for e in data['root']['edges'] if e['from'] != 'level_trim']
    lost = missing(prob, data)
    assert (('geometry', 'cavity'), 'afterbody_x') in lost
    assert (('level_trim', DRIVER), 'level_trim.force_residual') in lost


def _page_data(path):
    text = Path(path).read_text(encoding='utf-8')
    m = re.search(r'<script type="application/json" id="xdsm-data">\n(.*?)\n</script>', text, re.S)
    assert m, path
    assert 'xdsmjs' in text and '<div class="xdsm2">' in text
    return json.loads(m.group(1))


@pytest.mark.parametrize('name', [_case_param(n) for n in CASES])
def test_the_committed_xdsm_is_the_model_s(name, problems):
    path = ROOT / 'n2_diagrams' / f'{name}_xdsm.html'
    assert path.is_file(), f'{path.name} missing: scmdao xdsm cases/{name}.toml'
    assert _page_data(path) == sc.xdsm_data(problems(name)), (
        f'{path.name} is not the model: re-make it with scmdao xdsm cases/{name}.toml'
    )


def test_every_case_has_its_xdsm_committed():
    have = {p.name for p in (ROOT / 'n2_diagrams').glob('*_xdsm.html')}
    assert have == {f'{n}_xdsm.html' for n in CASES}


# ---------------------------------------------------------------------------------------------
# the command and the API


def _renamed(tmp_path, case, name):
    """A copy of a case under a name of its own (one problem of a name per process)."""
    text = (ROOT / 'cases' / f'{case}.toml').read_text()
    path = tmp_path / f'{name}.toml'
    path.write_text(text.replace(f'name = "{case}"', f'name = "{name}"', 1))
    return path


def test_xdsm_command_writes_the_page(tmp_path, problems):
    p = cli('xdsm', _renamed(tmp_path, 'nominal', 'test_xdsm_cli'), '--out', tmp_path / 'x')
    assert (p.returncode, p.stderr) == (0, ''), p.stderr
    page = tmp_path / 'x' / 'test_xdsm_cli_xdsm.html'
    assert p.stdout.splitlines() == [f'wrote {page}']
    assert _page_data(page) == sc.xdsm_data(problems('nominal'))  # the name is the title only
    assert '<title>scmdao: test_xdsm_cli (XDSM)</title>' in page.read_text(encoding='utf-8')
    assert not list((tmp_path / 'x').glob('.*'))  # no temporary file left


def test_n2_command_writes_the_xdsm_too(tmp_path, problems):
    p = cli('n2', _renamed(tmp_path, 'nominal', 'test_xdsm_n2'), '--out', tmp_path / 'n2')
    assert (p.returncode, p.stderr) == (0, ''), p.stderr
    assert p.stdout.splitlines() == [
        f'wrote {tmp_path / "n2" / "test_xdsm_n2.html"}',
        f'wrote {tmp_path / "n2" / "test_xdsm_n2_xdsm.html"}',
    ]
    assert _page_data(tmp_path / 'n2' / 'test_xdsm_n2_xdsm.html') == sc.xdsm_data(
        problems('nominal')
    )


@pytest.mark.parametrize(
    'argv, words',
    [
        (['nope.toml'], ['nope.toml', 'does not exist']),
        ([A1, '--out', '{file}'], ['--out', 'is a file']),
        ([A1, '--out', '{file}/below'], ['--out', 'which is a file']),
        ([A1, 'nope.toml'], ['nope.toml', 'does not exist']),
        ([], ['the following arguments are required', 'cases']),
        ([A1, '--bogus'], ['unrecognized arguments', '--bogus']),
        (['{dotdot}'], ["name = '..'", 'not a safe name']),
    ],
    ids=['no_case', 'out_file', 'out_below_file', 'second_case', 'no_argument', 'bogus', 'dotdot'],
)
def test_xdsm_command_refuses_bad_input(argv, words, tmp_path):
    a_file = tmp_path / 'a_file'
    a_file.write_text('x')
    dotdot = tmp_path / 'dotdot.toml'
    dotdot.write_text((ROOT / A1).read_text().replace('name = "a1_reduced"', 'name = ".."', 1))
    argv = [a.format(file=a_file, dotdot=dotdot) for a in argv]
    p = cli('xdsm', *argv)
    out, err = p.stdout, p.stderr.strip()
    assert p.returncode == 2, (p.returncode, out, err)
    assert 'Traceback' not in out + err
    assert len(err.splitlines()) == 1 and err.startswith('scmdao'), err
    for w in words:
        assert w in err, (w, err)
    assert out == ''
    assert not list(tmp_path.glob('**/*_xdsm.html'))


def test_api_refuses_what_is_not_a_set_up_problem(tmp_path):
    with pytest.raises(InputTypeError, match='prob = .* must be an openmdao Problem'):
        sc.xdsm_data('cases/a1_reduced.toml')
    with pytest.raises(InputError, match='prob: the problem has not been set up'):
        sc.xdsm_data(om.Problem())
    prob = om.Problem()
    prob.model.add_subsystem('c', om.ExecComp('y = 2 * x'), promotes=['*'])
    prob.setup()
    for name in ('..', 'a/b', '', '-x'):
        with pytest.raises(InputError, match='name = .* is not a safe name'):
            sc.write_xdsm(prob, tmp_path, name)
    with pytest.raises(InputTypeError, match='out_dir'):
        sc.write_xdsm(prob, None, 'x')
    assert list(tmp_path.iterdir()) == []


def test_any_set_up_problem_has_an_xdsm(tmp_path):
    # the reading is OpenMDAO's, not this model's: a two-discipline problem with a feedback
    prob = om.Problem()
    prob.model.add_subsystem('d1', om.ExecComp('y1 = x + 0.2 * y2'), promotes=['*'])
    prob.model.add_subsystem('d2', om.ExecComp('y2 = 2 * y1'), promotes=['*'])
    prob.model.add_design_var('x', lower=0.0, upper=1.0)
    prob.model.add_objective('y2')
    prob.setup()
    data = sc.xdsm_data(prob)
    assert missing(prob, data) == []
    edges = _edges(data)
    assert edges[('d1', 'd2')] == ['y1'] and edges[('d2', 'd1')] == ['y2']  # the feedback
    assert edges[(DRIVER, 'd1')] == ['x'] and edges[('d2', DRIVER)] == ['y2']
    path = sc.write_xdsm(prob, tmp_path, 'sellar_like')
    assert _page_data(path) == data
