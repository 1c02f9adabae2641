"""
The registry is the only source of names, units, descriptions and scales.

Every variable of every case's model is a registered quantity with the registry's units and
description (the fast tier checks C-active, the nominal case and B-active's map; the integration
tier every case); no module of the package writes a unit, a variable name outside the registry
or a scale of its own; each name is registered once; and the maps count every registered
constraint, one added as docs/tutorial.md shows included.
"""

import ast
from pathlib import Path

import numpy as np
import pytest

import scmdao.api as sc
from scmdao.config import registry
from scmdao.config.quantity import Quantity
from scmdao.config.variables import add_registered_input, registered
from scmdao.maneuver import maneuver_comp
from scmdao.maps.model import build_map_problem, map_grid
from scmdao.maps.reader import map_constraints, read_map
from scmdao.maps.run import run_map
from scmdao.trim.constraints import add_constraint

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / 'scmdao'
CASES = sorted(p.stem for p in (ROOT / 'cases').glob('*.toml'))
FAST = ('c_active', 'nominal')
#: The OpenMDAO calls that declare a variable, a design variable or a response.
DECLARING = {'add_input', 'add_output', 'set_input_defaults'}
SCALED = {'add_design_var', 'add_constraint', 'add_objective'}


def _case_param(name):
    marks = () if name in FAST else (pytest.mark.integration,)
    return pytest.param(name, marks=marks, id=name)


def _variables(prob):
    """(absolute name, metadata) of every input and output of a problem's model."""
    keys = {'prom_name': True, 'units': True, 'desc': True, 'out_stream': None}
    return [*prob.model.list_inputs(**keys), *prob.model.list_outputs(**keys)]


def _unregistered(prob):
    """Every variable whose name, units or description is not the registry's."""
    bad = []
    for path, meta in _variables(prob):
        name = path.rsplit('.', 1)[-1]
        try:
            q = registered(name)
        except KeyError:
            bad.append(f'{path}: not a registered name')
            continue
        if meta['units'] != q.units:
            bad.append(f'{path}: units {meta["units"]!r}, registered {q.units!r}')
        # a component may say where the value comes from, after the registry's description
        if not meta['desc'].startswith(q.desc):
            bad.append(f'{path}: desc {meta["desc"]!r}, registered {q.desc!r}')
    return bad


def _unregistered_scales(prob):
    """Every design variable or constraint whose reference is not the registry's."""
    bad = []
    named = {**prob.model.get_design_vars(), **prob.model.get_constraints()}
    for name, meta in named.items():
        q = registered(name.rsplit('.', 1)[-1])
        if q.component == 'design' or q.name == registry.MANEUVER_TIME.name:
            continue  # scaled by the case's bounds and T_max
        # unscaled (ref None) is the registry's unit reference
        ref = 1.0 if meta['ref'] is None else meta['ref']
        if not np.array_equal(*(np.broadcast_to(r, (q.shape,)) for r in (ref, q.ref))):
            bad.append(f'{name}: ref {ref}, registered {q.ref}')
    return bad


@pytest.fixture(scope='module')
def problems():
    """Each case's problem, built once for the module as `scmdao run` builds it."""
    built = {}

    def get(name):
        if name not in built:
            case = sc.load_case(ROOT / 'cases' / f'{name}.toml')
            built[name] = sc.build_problem(case, driver=False, name=f'test_registry_{name}')
        return built[name]

    return get


@pytest.mark.parametrize('name', [_case_param(n) for n in CASES])
def test_every_variable_of_a_case_is_the_registry_s(name, problems):
    prob = problems(name)
    assert _unregistered(prob) == []
    assert _unregistered_scales(prob) == []


def test_every_variable_of_a_map_is_the_registry_s():
    case = sc.load_case(ROOT / 'cases' / 'b_active.toml')
    xs, ys = map_grid(case, 'cavitator_diameter', 'speed', 2, 2)
    prob = build_map_problem(case, 'cavitator_diameter', xs, 'speed', ys, name='test_registry_map')
    prob.final_setup()
    assert _unregistered(prob) == []


def test_each_name_is_registered_once():
    names = [q.name for q in registry.quantities()]
    assert len(names) == len(set(names))
    # one entry for a quantity that two tables list
    assert registry.lookup('mass') is registry.MASS
    assert (
        registry.MASS in registry.MASS_PROPERTIES and registry.MASS in registry.DESIGN_CONSTRAINTS
    )
    # the two sideslips are two quantities: the trim residual (a velocity), the path limit
    assert registry.lookup('sideslip').units == 'm/s'
    assert registry.lookup('sideslip_angle').units == 'rad'
    with pytest.raises(ValueError, match="'mass' is a registered quantity already"):
        registry.register(Quantity('mass', 'kg', 'another mass'))


def test_the_helpers_keep_the_registry_s_units_and_description():
    class Comp:
        def add_input(self, name, **kwargs):
            return name, kwargs

    comp = Comp()
    name, kw = add_registered_input(comp, 'speed')
    assert (name, kw['units'], kw['desc'], kw['val']) == (
        'speed',
        'm/s',
        registry.DESIGN[-1].desc,
        78.0,
    )
    assert add_registered_input(comp, 'thrust', prefix='level_')[0] == 'level_thrust'
    with pytest.raises(ValueError, match='units of a registered variable'):
        add_registered_input(comp, 'speed', units='km/h')
    with pytest.raises(ValueError, match="must begin with the registry's description"):
        add_registered_input(comp, 'speed', desc='the speed')
    with pytest.raises(KeyError, match="'speed_of_sound' is not a registered quantity"):
        add_registered_input(comp, 'speed_of_sound')


def _calls(path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
            yield node


def _literal(node):
    try:
        return ast.literal_eval(node)
    except ValueError:
        return None


def _modules():
    """The package's modules outside the registry (`scmdao/config/`)."""
    return [p for p in sorted(PACKAGE.rglob('*.py')) if p.parent.name != 'config']


def test_no_module_writes_a_unit_or_a_name_of_its_own():
    bad = []
    for path in _modules():
        rel = path.relative_to(ROOT)
        for call in _calls(path):
            kwargs = {k.arg: k.value for k in call.keywords}
            where = f'{rel}:{call.lineno} {call.func.attr}'
            if call.func.attr in DECLARING | SCALED and isinstance(
                kwargs.get('units'), ast.Constant
            ):
                bad.append(f'{where}: units {kwargs["units"].value!r}')
            if call.func.attr not in DECLARING or not call.args:
                continue
            name = _literal(call.args[0])
            if not isinstance(name, str):
                continue
            try:
                q = registered(name)
            except KeyError:
                bad.append(f'{where}: {name!r} is not registered')
                continue
            desc = _literal(kwargs['desc']) if 'desc' in kwargs else q.desc
            if isinstance(desc, str) and not desc.startswith(q.desc):
                bad.append(f'{where}: desc {desc!r} of {name!r}, registered {q.desc!r}')
    assert bad == []


def test_no_module_sets_a_scale_of_its_own():
    bad = []
    for path in _modules():
        rel = path.relative_to(ROOT)
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in tree.body:  # module-level tables of scales
            if isinstance(node, (ast.Assign, ast.AnnAssign)):
                targets = node.targets if isinstance(node, ast.Assign) else [node.target]
                for t in targets:
                    if isinstance(t, ast.Name) and t.id.endswith(('SCALE', '_REF')):
                        if _literal(node.value) is not None:
                            bad.append(f'{rel}:{node.lineno} {t.id} = a literal')
        for call in _calls(path):
            if call.func.attr in SCALED:
                for k in call.keywords:
                    if (
                        k.arg in ('ref', 'ref0', 'scaler', 'adder')
                        and _literal(k.value) is not None
                    ):
                        bad.append(f'{rel}:{call.lineno} {call.func.attr}({k.arg}=literal)')
    assert bad == []


def test_the_maneuver_scales_are_the_registry_s():
    from scmdao.maneuver import scaling

    assert scaling.TIME_SCALE == registry.MANEUVER_TIME.ocp_ref
    assert list(scaling.Y_SCALE) == registry.flat(registry.STATE_QUANTITIES, 'ocp_scale')
    assert list(scaling.U_SCALE) == registry.flat(registry.CONTROL_QUANTITIES, 'ocp_scale')
    assert list(scaling.RES_SCALE) == registry.flat(registry.STATE_QUANTITIES, 'equation_ref')


def test_the_map_s_constraints_are_the_registry_s():
    keys = {c.key: (c.variable, c.side, c.bound) for c in map_constraints(has_turn=True)}
    assert keys == {
        'cavity_clearance': ('level_trim.cavity_clearance', 'upper', 0.0),
        'fin_immersion_min': ('level_trim.fin_immersion', 'lower', 0.0),
        'planing_margin': ('level_trim.planing_margin', 'upper', 0.0),
        'fin_root_margin_min': ('fin_root_margin', 'lower', 0.0),
        'turn_fin_immersion_min': ('turn_trim.fin_immersion', 'lower', 0.0),
        'turn_planing_margin': ('turn_trim.planing_margin', 'upper', 0.0),
    }


class _Maneuver:
    """A maneuver result that takes no solve (the map's trims are what is tested)."""

    objective, iterations, status, solve_time, sensitivity = 4.9, 0, 'Solve_Succeeded', 0.0, {}

    def min_margin(self):
        return 0.0


def test_a_constraint_added_as_the_tutorial_shows_is_part_of_the_map(tmp_path, monkeypatch):
    # docs/tutorial.md section 7, with a bound the nominal vehicle misses: a clearance of 40 mm
    # at the fin station, where the cavity clears the fuselage by 36 mm
    clearance = Quantity(
        'fin_station_clearance',
        'm',
        'r_c(x_fin) - R_veh: the cavity at the fin station clears the fuselage, >= 0',
        lower=0.04,
        ref=0.01,
        applies=frozenset({registry.LEVEL_TRIM, registry.TURN_TRIM, registry.TRIM_SOLVE}),
        component='trim',
    )

    def fin_station_clearance(vehicle, ld, limits):
        return ld['cavity_radius_fin'] - vehicle.radius

    monkeypatch.setattr(maneuver_comp, 'maneuver', lambda design, **kw: _Maneuver())
    case = sc.load_case(ROOT / 'cases' / 'nominal.toml')
    remove = add_constraint(clearance, fin_station_clearance)
    try:
        run_map(
            case,
            grid=(2, 2),
            out_dir=tmp_path,
            quiet=True,
            x_range=(0.08, 0.082),
            y_range=(78.0, 79.0),
        )
        data = read_map(tmp_path / 'cases.sql')
    finally:
        remove()
    # the nominal vehicle is grid point (0, 0): trimmed, every other constraint met
    assert data['converged'].all()
    assert data['fin_station_clearance'][0, 0] == pytest.approx(0.036, abs=1e-3)
    assert data['fin_immersion_min'][0, 0] > 0 and data['cavity_clearance'][0, 0] < 0
    assert not data['config_feasible'][0, 0]
    assert 'fin_station_clearance' in {c.quantity.name for c in data['constraints']}
    # the same recorder read without the constraint: the nominal point is feasible
    without = read_map(tmp_path / 'cases.sql')
    assert 'fin_station_clearance' not in without
    assert without['config_feasible'][0, 0]
