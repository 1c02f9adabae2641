"""
Fuzz of what users hand scmdao: case files (TOML text and dicts) and every public function of
``scmdao.api``. Whatever comes in, nothing but `InputError` (or a result) comes out: no
TypeError, AttributeError, RecursionError, ZeroDivisionError or crash from deep inside.

About 2,100 examples in all (``max_examples`` per test), in the fast tier. The functions that
would start a solve or a run (trim, maneuver, a study, a map, building a problem) are called
with at least one invalid argument, so that each is refused at its door and nothing is solved;
the cheap ones (the physics core, the design helpers) are called with any mix of valid and
invalid arguments.
"""

import math
import os

import casadi as ca
import numpy as np
import openmdao.api as om
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import scmdao.api as sc
from scmdao.core.errors import InputError

SETTINGS = dict(deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
#: The physics core takes any float, and a zero speed or diameter gives inf or nan with numpy's
#: RuntimeWarning, as numpy does: a value, not an exception, so the fuzz does not print them.
pytestmark = pytest.mark.filterwarnings('ignore::RuntimeWarning')

# ---------------------------------------------------------------------------------------------
# case files: TOML text

KEYS = [
    'name',
    'description',
    'design',
    'design_variables',
    'constraints',
    'driver',
    'sweep',
    'environment',
    'speed',
    'lower',
    'upper',
    'maneuver',
    'turn',
    'max_time',
    'intervals',
    'load_factor',
    'maxiter',
    'radius',
    'n_samples',
    'max_samples',
    'depth',
    'mass',
    'x',
]
NAMES = ['..', '.', 'a/b', 'ok', '-rf', 'x' * 70, '', 'é', 'a b', 'c_active']

toml_scalar = st.one_of(
    st.integers(-(10**20), 10**20).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(['true', 'false', 'nan', 'inf', '-inf', '1e400', '0', '-0.0', '"90"']),
    st.sampled_from(NAMES).map(lambda s: '"' + s + '"'),
    st.text(max_size=8).map(lambda s: '"' + s.replace('\\', '').replace('"', '') + '"'),
)
toml_value = st.recursive(
    toml_scalar,
    lambda inner: st.one_of(
        st.lists(inner, max_size=3).map(lambda v: '[' + ', '.join(v) + ']'),
        st.dictionaries(st.sampled_from(KEYS), inner, max_size=3).map(
            lambda d: '{' + ', '.join(f'{k} = {v}' for k, v in d.items()) + '}'
        ),
    ),
    max_leaves=6,
)
toml_line = st.one_of(
    st.tuples(st.sampled_from(KEYS), toml_value).map(lambda kv: f'{kv[0]} = {kv[1]}'),
    st.lists(st.sampled_from(KEYS), min_size=1, max_size=3).map(lambda ks: f'[{".".join(ks)}]'),
    st.text(max_size=20),
)
toml_text = st.one_of(
    st.lists(toml_line, max_size=8).map('\n'.join),
    st.integers(1, 3000).map(lambda n: 'a = ' + '[' * n + ']' * n),
    st.integers(1, 3000).map(lambda n: 'a = ' + '{b = ' * n + '1' + '}' * n),
)


@settings(max_examples=400, **SETTINGS)
@given(text=toml_text)
def test_case_files_give_a_case_or_an_input_error(text, tmp_path_factory):
    path = tmp_path_factory.mktemp('fuzz') / 'case.toml'
    path.write_text(text, encoding='utf-8')
    try:
        sc.load_case(path)
    except InputError:
        pass


# ---------------------------------------------------------------------------------------------
# case dicts

leaf = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**30), 10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([np.float64(80.0), np.int64(3), np.bool_(True), np.float32(0.07), 1j]),
    st.sampled_from(NAMES),
    st.text(max_size=6),
    st.binary(max_size=4),
)
value = st.recursive(
    leaf,
    lambda inner: st.one_of(
        st.lists(inner, max_size=3),
        st.tuples(inner, inner),
        st.dictionaries(st.one_of(st.sampled_from(KEYS), st.integers(0, 3)), inner, max_size=3),
    ),
    max_leaves=8,
)
BASE = {'design_variables': {'speed': {'lower': 76.0, 'upper': 200.0}}}


@settings(max_examples=400, **SETTINGS)
@given(
    data=st.one_of(
        st.dictionaries(st.sampled_from(KEYS), value, max_size=4),
        st.dictionaries(st.sampled_from(KEYS), value, max_size=3).map(lambda d: {**BASE, **d}),
        value,
    ),
    name=st.one_of(st.sampled_from(NAMES), leaf),
)
def test_case_dicts_give_a_case_or_an_input_error(data, name):
    try:
        sc.case_from_dict(data, name=name)
    except InputError:
        pass


def test_a_case_nested_too_deep_is_an_input_error():
    data = 1.0
    for _ in range(100_000):
        data = [data]
    with pytest.raises(InputError, match='deeper than'):
        sc.case_from_dict({**BASE, 'design': {'speed': data}})


# ---------------------------------------------------------------------------------------------
# every public function: (valid values, invalid values) of each kind of argument

NAN, INF = math.nan, math.inf
JUNK = [None, True, False, '90', 'x', b'1', [78.0], {}, (), 1j, object(), np.array(['a'])]
VEHICLE = sc.vehicle_from_design(None)
CASE = sc.load_case('cases/a1_reduced.toml')
RESULT_LIKE = type('NotAResult', (), {'t': np.zeros(41)})()


def kind(valid, invalid):
    return st.sampled_from(valid), st.sampled_from(invalid)


POSITIVE = kind([0.05, 1.0, 78.0, np.float64(2.5), 1e3], [*JUNK, NAN, INF, -INF, -1.0, 0.0])
OPT_POSITIVE = kind([None, 80.0], [j for j in JUNK if j is not None] + [NAN, -5.0, 0.0])
ANY_REAL = kind([0.0, -1.5, 2.0, np.float64(0.3)], [*JUNK, NAN, INF])
QUANTITY = kind(
    [0.05, 78.0, np.array([0.5, 1.0]), ca.SX.sym('q'), ca.DM(2.0)],
    [*JUNK, NAN, INF, -1.0, 0.0, np.array([1.0, -1.0]), np.array([NAN])],
)
ANY_QUANTITY = kind([0.0, -0.5, 3.0, np.array([0.1, 2.0]), ca.SX.sym('x')], [*JUNK, NAN, INF])
LOAD_FACTOR = kind([1.0, 2.0], [*JUNK, NAN, 0.5, -1.0])
BOOL = kind([True, False], [None, 'yes', 1, 0.0, [], 'False'])
ENV = kind([sc.DEFAULT_ENVIRONMENT], ['water', None, 1.0, {}, sc.DEFAULT_OPTIONS])
OPTS = kind([sc.DEFAULT_OPTIONS], ['fast', None, 1.0, sc.DEFAULT_ENVIRONMENT])
CONTROL_LIMITS = kind([sc.DEFAULT_LIMITS], ['x', None, sc.DEFAULT_MANEUVER_LIMITS])
MAN_LIMITS = kind([sc.DEFAULT_MANEUVER_LIMITS], ['x', None, sc.DEFAULT_LIMITS])
DESIGN = kind(
    [None, sc.nominal_design(), {'speed': 90.0}, sc.make_design()],
    [
        'x',
        1.0,
        [1, 2],
        True,
        {'speed': 'x'},
        {'bogus': 1.0},
        {'speed': -1.0},
        {'speed': NAN},
        {'speed': True},
        {1: 2.0},
        {'fin_root_x': 100.0},
    ],
)
INTERVALS = kind([40], [3, 0, -1, 40.0, '40', True, None, 1001, 10**9])
STARTS = kind([1], [0, -2, 1.5, '1', True, None, 21, 10**6])
LOAD_FACTORS = kind([(1.5, 2.0)], ['1.5', 1.5, [0.5], ['x'], [NAN], [1.5] * 21, None])
HEADING = kind([40.0], [*JUNK, NAN, 0.0, -40.0])
WARM = kind([None], ['x', 1.0, RESULT_LIKE, {}])
GUESS15 = kind([None], ['x', [1.0] * 14, [NAN] * 15, ['a'] * 15, 1.0, np.zeros((3, 5), 'U1')])
STATE12 = kind([np.zeros(12), [0.0] * 12], ['x', None, [0.0] * 11, [NAN] * 12, ['a'] * 12])
CONTROL6 = kind([np.zeros(6), [0.0] * 6], ['x', None, [0.0] * 7, [INF] * 6, [True] * 6])
VEHICLE_ARG = kind([VEHICLE], [None, 'vehicle', sc.nominal_design(), 1.0])
SYM = kind([ca.SX], [None, 'SX', ca.DM, float])
RESULT = kind([RESULT_LIKE], [None, 'x', 1.0, {}])  # no valid result needed: always invalid
CASE_ARG = kind([CASE], [None, 'cases/a1_reduced.toml', {}, 1.0, BASE])
PATH = kind(['PLACEHOLDER'], [None, 1.0, '', 'a\x00b', b'x', ['a']])
OPT_PATH = kind([None], [1.0, '', 'a\x00b', b'x'])
NAME = kind(['speed', 'cavitator_diameter'], [None, 1.0, ['speed'], 'wingspan'])
COUNT = kind([3], [1, 0, -1, 2.5, '3', True, None, 10**9])
RANGE = kind([None, (0.03, 0.09)], ['x', (0.09, 0.03), (NAN, 1.0), [1.0], ('a', 'b'), 1.0])
GRID = kind([(3, 3)], [(1, 3), (3,), 'x', (2.5, 3), (True, 3), None, (10**5, 10**5)])
TIMES = kind([None, [5.0]], [[], [-1.0], 'x', [NAN], 5.0, ['5']])
KIND = kind(['study'], ['map', None, 1, 'x'])
TEXT = kind([None, 'title'], [1.0, ['x'], b'x'])
GRID_VECTOR = kind([np.array([0.05, 0.06])], [[0.05], 'x', None, [NAN, 1.0], ['a', 'b']])


def _small_problem():
    """A set-up two-component problem: what the XDSM functions take (any set-up problem)."""
    prob = om.Problem(name='fuzz_xdsm')
    prob.model.add_subsystem('d1', om.ExecComp('y = 2 * x'), promotes=['*'])
    prob.model.add_subsystem('d2', om.ExecComp('z = y + 1'), promotes=['*'])
    prob.model.add_design_var('x', lower=0.0, upper=1.0)
    prob.model.add_objective('z')
    prob.setup()
    return prob


PROBLEM = kind([_small_problem()], [None, 'x', CASE, om.Problem(name='fuzz_not_set_up'), 1.0])
SAFE_NAME = kind(['fuzz_xdsm'], [None, 1.0, '..', 'a/b', '', '-x', ['x']])

#: name -> (function, {argument: kind}, cheap): an expensive function is always called with at
#: least one invalid argument, so that it is refused before any work.
FUNCTIONS = {
    'cavitation_number': (sc.cavitation_number, {'speed': QUANTITY, 'env': ENV}, True),
    'drag_coefficient': (sc.drag_coefficient, {'sigma': ANY_QUANTITY}, True),
    'max_radius': (
        sc.max_radius,
        {'cavitator_diameter': QUANTITY, 'sigma': QUANTITY},
        True,
    ),
    'half_length': (sc.half_length, {'cavitator_diameter': QUANTITY, 'sigma': QUANTITY}, True),
    'section_radius': (
        sc.section_radius,
        {'cavitator_diameter': QUANTITY, 'sigma': QUANTITY, 'x': ANY_QUANTITY, 'smooth': BOOL},
        True,
    ),
    'section_radius_rate': (
        sc.section_radius_rate,
        {
            'cavitator_diameter': QUANTITY,
            'sigma': QUANTITY,
            'x': ANY_QUANTITY,
            'speed': QUANTITY,
            'smooth': BOOL,
        },
        True,
    ),
    'breguet_range': (
        sc.breguet_range,
        {'speed': POSITIVE, 'mass': POSITIVE, 'thrust': POSITIVE, 'a0': POSITIVE},
        True,
    ),
    'make_design': (sc.make_design, {'values': DESIGN}, True),
    'design_vector': (sc.design_vector, {'design': DESIGN}, True),
    'mass_properties': (sc.mass_properties, {'design': DESIGN}, True),
    'vehicle_from_design': (
        sc.vehicle_from_design,
        {'design': DESIGN, 'env': ENV, 'opts': OPTS},
        True,
    ),
    'state_derivative': (
        sc.state_derivative,
        {'design': DESIGN, 'state': STATE12, 'control': CONTROL6, 'env': ENV, 'opts': OPTS},
        True,
    ),
    'loads': (sc.loads, {'vehicle': VEHICLE_ARG, 'state': STATE12, 'control': CONTROL6}, True),
    'explicit': (
        sc.explicit,
        {'vehicle': VEHICLE_ARG, 'state': STATE12, 'control': CONTROL6},
        True,
    ),
    'implicit': (
        sc.implicit,
        {'vehicle': VEHICLE_ARG, 'state_rate': STATE12, 'state': STATE12, 'control': CONTROL6},
        True,
    ),
    'casadi_functions': (sc.casadi_functions, {'vehicle': VEHICLE_ARG, 'sym': SYM}, False),
    'trim': (
        sc.trim,
        {
            'design': DESIGN,
            'speed': OPT_POSITIVE,
            'load_factor': LOAD_FACTOR,
            'env': ENV,
            'opts': OPTS,
            'limits': CONTROL_LIMITS,
            'guess': GUESS15,
            'constrained': BOOL,
            'raise_on_failure': BOOL,
            'fallback': BOOL,
            'multistart': BOOL,
        },
        False,
    ),
    'maneuver': (
        sc.maneuver,
        {
            'design': DESIGN,
            'speed': OPT_POSITIVE,
            'heading_change_deg': HEADING,
            'intervals': INTERVALS,
            'env': ENV,
            'opts': OPTS,
            'limits': MAN_LIMITS,
            'fixed_time': OPT_POSITIVE,
            'warm_start': WARM,
            'start_load_factors': LOAD_FACTORS,
            'starts': STARTS,
            'raise_on_failure': BOOL,
            'max_wall_time': OPT_POSITIVE,
            'level_guess': GUESS15,
        },
        False,
    ),
    'maneuver_nlp': (
        sc.maneuver_nlp,
        {
            'intervals': INTERVALS,
            'env': ENV,
            'opts': OPTS,
            'limits': MAN_LIMITS,
            'max_iter': kind([500], [0, -1, 2.5, '500', True, None]),
            'max_wall_time': OPT_POSITIVE,
        },
        False,
    ),
    'performance': (sc.performance, {'design': DESIGN, 'env': ENV, 'opts': OPTS}, False),
    'result_to_dict': (sc.result_to_dict, {'result': RESULT}, False),
    'save_result': (sc.save_result, {'result': RESULT, 'path': PATH}, False),
    'plot_maneuver': (sc.plot_maneuver, {'result': RESULT, 'path': OPT_PATH, 'title': TEXT}, False),
    'read_map': (sc.read_map, {'path': PATH}, False),
    'write_map_plots': (sc.write_map_plots, {'cases_sql': PATH, 'out_dir': OPT_PATH}, False),
    'map_grid': (
        sc.map_grid,
        {
            'case': CASE_ARG,
            'x_name': NAME,
            'y_name': NAME,
            'nx': COUNT,
            'ny': COUNT,
            'x_range': RANGE,
            'y_range': RANGE,
        },
        True,
    ),
    'build_map_problem': (
        sc.build_map_problem,
        {
            'case': CASE_ARG,
            'x_name': NAME,
            'x_values': GRID_VECTOR,
            'y_name': NAME,
            'y_values': GRID_VECTOR,
            'run_parallel': BOOL,
            'model_options': OPTS,
        },
        False,
    ),
    'build_problem': (
        sc.build_problem,
        {'case': CASE_ARG, 'model_options': OPTS, 'limits': CONTROL_LIMITS, 'driver': BOOL},
        False,
    ),
    'xdsm_data': (sc.xdsm_data, {'prob': PROBLEM}, True),
    'write_xdsm': (sc.write_xdsm, {'prob': PROBLEM, 'out_dir': PATH, 'name': SAFE_NAME}, False),
    'load_case': (sc.load_case, {'path': PATH}, False),
    'case_from_dict': (sc.case_from_dict, {'data': kind([BASE], [None, 'x', 1.0, [BASE]])}, True),
    'run_study': (
        sc.run_study,
        {
            'case': CASE_ARG,
            'out_dir': PATH,
            'quiet': BOOL,
            'n2_dir': OPT_PATH,
            'opts': OPTS,
            'resume': BOOL,
            'kind': KIND,
            'allow_large': BOOL,
        },
        False,
    ),
    'run_map': (
        sc.run_map,
        {
            'case': CASE_ARG,
            'grid': GRID,
            'x_name': NAME,
            'max_times': TIMES,
            'out_dir': OPT_PATH,
            'quiet': BOOL,
            'x_range': RANGE,
            'resume': BOOL,
            'allow_large': BOOL,
        },
        False,
    ),
}


def test_every_public_function_is_fuzzed():
    public = {
        n for n in sc.__all__ if callable(getattr(sc, n)) and not isinstance(getattr(sc, n), type)
    }
    assert public - {'nominal_design'} <= set(FUNCTIONS), public - set(FUNCTIONS)


@pytest.mark.parametrize('name', FUNCTIONS)
@settings(max_examples=50, **SETTINGS)
@given(data=st.data())
def test_public_functions_refuse_with_an_input_error(name, data, tmp_path_factory):
    function, kinds, cheap = FUNCTIONS[name]
    bad = data.draw(
        st.sets(st.sampled_from(sorted(kinds)), min_size=0 if cheap else 1), label='invalid'
    )
    kwargs = {}
    for arg, (valid, invalid) in kinds.items():
        v = data.draw(invalid if arg in bad else valid, label=arg)
        if isinstance(v, str) and v == 'PLACEHOLDER':
            v = str(tmp_path_factory.mktemp('out') / 'x')
        kwargs[arg] = v
    try:
        function(**kwargs)
    except InputError:
        return
    assert cheap, f'{name}({kwargs}) ran with invalid {sorted(bad)}'
    if os.environ.get('SCMDAO_FUZZ_VERBOSE'):
        print(name, kwargs)
