"""The one constraint-violation function, against hand values."""

import math

import numpy as np
import openmdao.api as om
import pytest

from scmdao.core.violation import (
    ViolationTable,
    bound_array,
    constraint_margin,
    constraint_violation,
    metadata_violation,
    worst_violation,
)
from scmdao.problem.progress import constraint_violations


def test_margin_of_each_kind_of_bound():
    # lower only: lower - v
    assert constraint_margin([1.0, 3.0], lower=2.0) == pytest.approx([1.0, -1.0])
    # upper only: v - upper
    assert constraint_margin([1.0, 3.0], upper=2.0) == pytest.approx([-1.0, 1.0])
    # both: the nearer bound; a vector lower bound with a scalar upper bound
    g = constraint_margin([-12.0, 0.0, 4.0, 11.0], lower=[-10.0, -5.0, 3.0, -5.0], upper=10.0)
    assert g == pytest.approx([2.0, -5.0, -1.0, 1.0])
    # equality: |v - target|, never negative
    assert constraint_margin([0.5, -0.25, 2.0], equals=[0.0, 0.0, 2.0]) == pytest.approx(
        [0.5, 0.25, 0.0]
    )


def test_infinite_bounds_are_no_bounds():
    # OpenMDAO's INF_BOUND (1e30) and inf are no bound; an entry with no bound is never violated
    g = constraint_margin([5.0, 5.0, 5.0], lower=[-1e30, -np.inf, 6.0], upper=[1e30, 4.0, np.inf])
    assert g[0] == -np.inf
    assert g[1:] == pytest.approx([1.0, 1.0])
    assert constraint_violation([1e40], lower=-1e30, upper=1e30) == 0.0
    assert np.isnan(bound_array(None, 3)).all()
    assert bound_array(2.0, 3) == pytest.approx([2.0, 2.0, 2.0])


def test_nan_is_violated_never_zero():
    g = constraint_margin([np.nan, 1.0], lower=0.0)
    assert np.isnan(g[0]) and g[1] == pytest.approx(-1.0)
    # a NaN entry makes the constraint violated, whatever the other entries and the bounds
    assert constraint_violation([np.nan, 1.0], lower=0.0) == math.inf
    assert constraint_violation(np.nan, equals=0.0) == math.inf
    assert constraint_violation(np.nan) == math.inf
    assert not constraint_violation([np.nan], upper=1.0) <= 1e-6


def test_worst_violation_and_scaling():
    assert constraint_violation([1.0, 3.0], lower=2.0) == 1.0
    assert constraint_violation([2.5, 3.0], lower=2.0) == 0.0  # feasible: 0, not the margin
    assert constraint_violation([], lower=2.0) == 0.0
    # relative to |ref|, entry by entry
    assert constraint_violation([0.03, 0.5], upper=0.0, ref=[0.01, 1.0]) == pytest.approx(3.0)
    assert constraint_violation([0.03, 0.5], upper=0.0, ref=-0.1) == pytest.approx(5.0)


def test_metadata_and_worst_over_constraints():
    meta = {
        'a': {'lower': 0.0, 'upper': None, 'equals': None, 'ref': 0.01, 'ref0': None},
        'b': {'lower': None, 'upper': None, 'equals': 1.0, 'ref': None},
        'c': {'lower': 1.0, 'upper': 3.0, 'equals': None, 'ref': 4.0, 'ref0': 2.0},
    }
    values = {'a': np.array([-0.02, 0.3]), 'b': np.array([1.5]), 'c': np.array([3.5])}
    assert metadata_violation(values['a'], meta['a']) == pytest.approx(0.02)
    assert metadata_violation(values['a'], meta['a'], relative=True) == pytest.approx(2.0)
    assert metadata_violation(values['b'], meta['b'], relative=True) == pytest.approx(0.5)
    # ref0: scaled by |ref - ref0| = 2
    assert metadata_violation(values['c'], meta['c'], relative=True) == pytest.approx(0.25)
    # b and c are violated by 0.5 each: the first one in order
    assert worst_violation(values, meta) == pytest.approx((0.5, 'b'))
    assert worst_violation(values, meta, names=['a', 'c']) == pytest.approx((0.5, 'c'))
    assert worst_violation(values, meta, relative=True) == pytest.approx((2.0, 'a'))
    assert worst_violation({'a': [1.0]}, meta, names=['a']) == (0.0, None)
    values['a'][1] = np.nan
    assert worst_violation(values, meta) == (math.inf, 'a')


def test_driver_violations_read_openmdao_metadata():
    p = om.Problem(reports=False)
    ivc = p.model.add_subsystem('ivc', om.IndepVarComp(), promotes=['*'])
    ivc.add_output('x', 1.0)
    ivc.add_output('y', np.array([1.0, 5.0]))
    p.model.add_subsystem('f', om.ExecComp(['z = 2 * x', 'w = 2 * x']), promotes=['*'])
    p.model.add_design_var('x', lower=-10.0, upper=10.0)
    p.model.add_objective('z')
    p.model.add_constraint('x', upper=0.5, ref=0.1)
    p.model.add_constraint('y', lower=[0.0, 6.0], upper=10.0, ref=2.0)
    p.model.add_constraint('w', equals=2.0)
    p.setup()
    p.run_model()
    v = constraint_violations(p.driver)
    assert v['x'] == pytest.approx((0.5, 5.0))
    assert v['y'] == pytest.approx((1.0, 0.5))
    assert v['w'] == (0.0, 0.0)


def test_stacked_table_equals_the_per_constraint_violation():
    rng = np.random.default_rng(7)
    kinds = [
        {'lower': 0.0},
        {'upper': 1.0, 'ref': 10.0},
        {'lower': -1.0, 'upper': 1.0, 'ref': 2.0, 'ref0': 1.0},
        {'equals': 0.5, 'ref': 0.1},
        {'lower': None, 'upper': 1e30},  # no bound at all
        {'lower': [0.0, -1.0, 2.0], 'upper': None},
        {'upper': 0.0},  # empty constraint
    ]
    sizes = [4, 1, 3, 2, 2, 3, 0]
    meta = {f'c{i}': dict(k) for i, k in enumerate(kinds)}
    table = ViolationTable(meta)
    for trial in range(5):
        values = {f'c{i}': rng.normal(scale=2.0, size=s) for i, s in enumerate(sizes)}
        if trial == 3:
            values['c2'][1] = np.nan
        for relative in (False, True):
            got = table.violations(values, relative=relative)
            want = {n: metadata_violation(values[n], meta[n], relative) for n in meta}
            assert got == pytest.approx(want, rel=1e-15, abs=0.0)
            assert table.worst(values, relative=relative) == worst_violation(
                values, meta, relative=relative
            )
    assert math.isinf(table.violations({**values, 'c2': np.array([0.0, np.nan, 0.0])})['c2'])
    # a changed constraint set is seen: the table is rebuilt, not reused
    meta['c1'] = {'upper': -10.0}
    assert table.violations(values)['c1'] == pytest.approx(values['c1'][0] + 10.0)
