"""
The assumptions of scmdao.drivers.openmdao_adapter hold on the installed OpenMDAO.

Every non-public OpenMDAO attribute scmdao relies on exists, and each use behaves as the adapter
assumes; a failure names the OpenMDAO version and the attribute.
"""

import warnings

import numpy as np
import openmdao.api as om
import pytest
from openmdao.core.driver import Driver

from scmdao.drivers.openmdao_adapter import (
    ASSUMED,
    DriverAdapter,
    assumption_error,
    set_analysis_values_nan,
)
from scmdao.drivers.random_restart import RecordingScipyOptimizeDriver
from scmdao.maps.driver import MapDriver


class Paraboloid(om.ExplicitComponent):
    """f = (x - 1)^2 + (y + 2)^2, g = x + y, h = x - y; z moves nothing; fails for x > 9."""

    def setup(self):
        self.add_input('x', 3.0)
        self.add_input('y', 3.0)
        self.add_input('z', 0.0)
        self.add_output('f')
        self.add_output('g')
        self.add_output('h')
        self.declare_partials('f', ['x', 'y'])
        self.declare_partials('g', ['x', 'y'], val=1.0)
        self.declare_partials('h', 'x', val=1.0)
        self.declare_partials('h', 'y', val=-1.0)

    def compute(self, i, o):
        if i['x'][0] > 9.0:
            raise om.AnalysisError('x > 9')
        o['f'] = (i['x'] - 1.0) ** 2 + (i['y'] + 2.0) ** 2
        o['g'] = i['x'] + i['y']
        o['h'] = i['x'] - i['y']

    def compute_partials(self, i, J):
        J['f', 'x'] = 2.0 * (i['x'] - 1.0)
        J['f', 'y'] = 2.0 * (i['y'] + 2.0)


def _problem(tmp_path, driver=None, z=False):
    p = om.Problem(reports=False)
    p.model.add_subsystem('c', Paraboloid(), promotes=['*'])
    p.model.add_design_var('x', lower=-10.0, upper=10.0, ref=2.0)
    p.model.add_design_var('y', lower=-10.0, upper=10.0)
    if z:
        p.model.add_design_var('z', lower=-1.0, upper=1.0)
    p.model.add_objective('f')
    p.model.add_constraint('g', lower=0.5, ref=10.0)
    p.model.add_constraint('h', upper=1.0)
    p.driver = driver or RecordingScipyOptimizeDriver(optimizer='SLSQP', tol=1e-10, disp=False)
    p.driver.add_recorder(om.SqliteRecorder(str(tmp_path / 'cases.sql')))
    p.setup()
    p.final_setup()
    return p


def _check(ok, owner, attribute, why=''):
    assert ok, assumption_error(owner, attribute, why or 'see the adapter')


@pytest.mark.parametrize(
    'owner, attribute, why', [a for a in ASSUMED if isinstance(a[0], type)], ids=lambda a: str(a)
)
def test_every_class_attribute_exists(owner, attribute, why):
    _check(hasattr(owner, attribute), owner, attribute, why)


def test_every_instance_attribute_exists(tmp_path):
    p = _problem(tmp_path)
    m = om.Problem(reports=False)
    m.model.add_subsystem('c', om.ExecComp('y = 2 * x'), promotes=['*'])
    m.driver = MapDriver(samples=[{'x': {'val': 1.0}}])
    m.setup()
    m.final_setup()
    m.run_driver()
    holders = {'driver': p.driver, 'analysis driver': m.driver, 'system': p.model}
    for owner, attribute, why in ASSUMED:
        if not isinstance(owner, type):
            _check(hasattr(holders[owner], attribute), owner, attribute, why)


def test_the_model_accessors_return_the_drivers_metadata(tmp_path):
    p = _problem(tmp_path)
    d = p.driver
    assert list(p.model.get_constraints()) == d.active_constraint_names() == ['g', 'h']
    _check(p.model.get_constraints()['g'] is d._cons['g'], 'driver', '_cons')
    _check(p.model.get_design_vars()['x'] is d._designvars['x'], 'driver', '_designvars')
    # bounds unscaled in the metadata (OpenMDAO >= 3.44)
    _check(d._designvars['x']['upper'] == 10.0, 'driver', '_designvars', 'unscaled bounds')


def test_restricted_constraints_read_right_and_are_restored(tmp_path):
    p = _problem(tmp_path)
    d = p.driver
    p.set_val('x', 4.0)
    p.set_val('y', 1.0)
    p.run_model()
    with d.restricted(constraints=['h']):
        _check(list(d.get_constraint_values()) == ['h'], 'driver', '_cons')
        # the constraint vector is laid out over the restricted set: h reads h, scaled or not
        _check(d.get_constraint_values(driver_scaling=False)['h'] == 3.0, 'driver', '_vectors')
        _check(d.get_constraint_values()['h'] == 3.0, 'driver', '_vectors')
        every = d.all_constraint_values()
        _check(every['g'] == 5.0 and every['h'] == 3.0, 'driver', '_vectors')
        _check(list(d.get_constraint_values()) == ['h'], 'driver', '_vectors')
    _check(d.get_constraint_values()['g'] == 0.5, 'driver', '_vectors', 'g scaled by ref 10')
    assert d.active_constraint_names() == ['g', 'h']


def test_restricted_bounds_reach_the_optimizer_and_are_restored(tmp_path):
    p = _problem(tmp_path)
    d = p.driver
    scaled = d.autoscaler.get_bounds_scaling('design_var')
    assert scaled['x'].upper[0] == pytest.approx(5.0)  # 10 / ref 2
    with d.restricted(bounds={'x': (np.array([2.0]), np.array([3.0]))}):
        scaled = d.autoscaler.get_bounds_scaling('design_var')
        _check(scaled['x'].lower[0] == pytest.approx(1.0), 'driver', '_designvars')
        p.set_val('x', 2.5)
        p.set_val('y', 0.0)
        p.run_driver()
        # the optimum of f would be x = 1, held at the restricted bound
        _check(p.get_val('x')[0] == pytest.approx(2.0), 'driver', '_designvars')
    scaled = d.autoscaler.get_bounds_scaling('design_var')
    assert scaled['x'].lower[0] == pytest.approx(-5.0)
    assert d._designvars['x']['lower'] == -10.0


def test_prefix_failure_status_and_design_var_setting(tmp_path):
    p = _problem(tmp_path)
    d = p.driver
    d.set_design_var_value('x', np.array([2.0]))
    _check(p.get_val('x')[0] == 2.0, Driver, '_set_design_var')
    with d.case_prefix('stage'):
        assert d.recorded_evaluation()
        d.iter_count += 1
        d.set_design_var_value('x', np.array([9.5]))
        assert not d.recorded_evaluation()
    p.cleanup()
    cr = om.CaseReader(str(tmp_path / 'cases.sql'))
    cases = cr.get_cases('driver', recurse=False)
    names = [c.name for c in cases]
    _check(all(n.startswith('stage') for n in names), 'driver', '_recording_iter', names)
    _check([c.success for c in cases] == [True, False], 'driver', '_get_recorder_metadata')
    assert 'x > 9' in cases[1].msg


def test_jacobian_check_waits_for_the_block_that_allows_it(tmp_path):
    p = _problem(tmp_path, z=True)  # z moves nothing: OpenMDAO warns at the first gradient
    # run() within one run_driver (whose final_setup re-arms the check), as the stages run
    with warnings.catch_warnings():
        warnings.simplefilter('error', om.DerivativesWarning)
        with p.driver.jacobian_check(enabled=False):
            p.driver.run()
    _check(p.driver._check_jac, 'driver', '_check_jac', 'still pending after the block')
    with pytest.warns(om.DerivativesWarning, match='z'):
        with p.driver.jacobian_check(enabled=True):
            p.driver.run()
    assert not p.driver._check_jac


def test_analysis_values_set_to_nan(tmp_path):
    p = om.Problem(reports=False)
    ivc = p.model.add_subsystem('ivc', om.IndepVarComp('a', 2.0), promotes=['*'])
    p.model.add_subsystem('c', om.ExecComp('b = 3 * a'), promotes=['*'])
    p.setup()
    p.run_model()
    set_analysis_values_nan(p.model)
    assert p.get_val('a')[0] == 2.0
    _check(np.isnan(p.get_val('b')[0]), 'system', '_outputs')
    inputs = dict(p.model.list_inputs(out_stream=None))
    _check(np.isnan(inputs['c.a']['val'][0]), 'system', '_inputs')
    assert ivc is not None


def test_adapter_hooks_are_called(tmp_path):
    calls = []

    class Named(DriverAdapter, om.ScipyOptimizeDriver):
        def declare_options(self):
            calls.append('declare')
            self.options.declare('extra', default=1, types=int, desc='an extra option')

        def driver_name(self):
            return 'Named'

        def model_comm(self, comm):
            calls.append('comm')
            return comm

    d = Named(optimizer='SLSQP', extra=2, disp=False)
    _check(d.options['extra'] == 2, Driver, '_declare_options')
    _problem(tmp_path, driver=d)
    _check('comm' in calls, Driver, '_setup_comm')
    _check(d._get_name() == 'Named', Driver, '_get_name')


def test_the_optimizer_message_of_the_last_run(tmp_path):
    from scmdao.drivers.openmdao_adapter import optimizer_message

    p = _problem(tmp_path)
    _check(optimizer_message(p.driver) is None, 'driver', '_scipy_optimize_result', 'before a run')
    p.driver.options['maxiter'] = 1
    p.run_driver()
    message = optimizer_message(p.driver)
    _check('Iteration limit' in (message or ''), 'driver', '_scipy_optimize_result', message)


def _openmdao_private_names(tmp_path):
    """Every ``_name`` of OpenMDAO's classes, and of set-up and run instances of them."""
    from openmdao.core.component import Component
    from openmdao.core.system import System
    from openmdao.recorders.case_recorder import CaseRecorder
    from openmdao.solvers.solver import Solver

    p = _problem(tmp_path)
    p.run_driver()
    m = om.Problem(reports=False)
    m.model.add_subsystem('c', om.ExecComp('y = 2 * x'), promotes=['*'])
    m.driver = om.AnalysisDriver(samples=[{'x': {'val': 1.0}}])
    m.setup()
    m.run_driver()
    holders = [Driver, System, Component, om.ExplicitComponent, om.ImplicitComponent, om.Group]
    holders += [om.Problem, om.ScipyOptimizeDriver, om.AnalysisDriver, Solver, CaseRecorder]
    holders += [om.SqliteRecorder, p, p.driver, p.model, m.driver, m.model.c]
    holders += [p.model.nonlinear_solver, p.driver._rec_mgr._recorders[0], p.model._outputs]
    names = set()
    for h in holders:
        names |= {n for n in (*dir(h), *vars(h)) if n.startswith('_') and not n.startswith('__')}
    return names


def test_no_openmdao_private_attribute_outside_the_adapter(tmp_path):
    # every attribute access (obj._name) in the package whose name is a private name of
    # OpenMDAO's main classes or of set-up instances of them (drivers, systems, solvers,
    # recorders, vectors) is the adapter's; scmdao's own attributes use names OpenMDAO does not.
    # Not seen by this scan: names in strings (getattr), and overridden private hooks, which
    # the adapter's ASSUMED table lists
    import ast
    from pathlib import Path

    import scmdao

    private = _openmdao_private_names(tmp_path)
    assert {'_cons', '_problem', '_var_rel2meta', '_outputs'} <= private  # the scan sees them
    root = Path(scmdao.__file__).parent
    hits = []
    for f in sorted(root.rglob('*.py')):
        if f.name == 'openmdao_adapter.py':
            continue
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.Attribute) and node.attr in private:
                hits.append(f'{f.relative_to(root)}:{node.lineno} {ast.unparse(node)}')
    assert not hits, 'OpenMDAO private attributes outside the adapter:\n' + '\n'.join(hits)
