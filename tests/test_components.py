"""check_partials of every OpenMDAO component, and their values against the physics core."""

import numpy as np
import pytest

from scmdao.cavity import cavity as cav
from scmdao.cavity.cavity_comp import Cavity
from scmdao.cavity.environment import Environment
from scmdao.config import registry
from scmdao.geometry.geometry_comp import GeometryMass
from scmdao.geometry.mass import mass_properties
from scmdao.performance.breguet import BreguetRange
from scmdao.trim.residuals import TRIM_SLICES
from scmdao.trim.solve import trim
from scmdao.trim.trim_comp import Trim
from tests.partials import check_component_partials

OTHER = {'length': 4.3, 'cone_length': 0.9, 'aft_length': 0.2, 'radius': 0.09, 'fin_root_x': 3.5}


@pytest.mark.parametrize('values', [{}, OTHER])
def test_geometry_partials_and_values(values):
    prob = check_component_partials(GeometryMass(), values)
    mp = mass_properties(values)
    assert prob.get_val('mass')[0] == pytest.approx(mp.mass, rel=1e-12)
    assert prob.get_val('x_cm')[0] == pytest.approx(mp.x_cm, rel=1e-12)
    length = values.get('length', 4.0)
    assert prob.get_val('cone_length_ratio')[0] == pytest.approx(
        values.get('cone_length', 1.2) / length
    )


@pytest.mark.parametrize('dc, speed', [(0.08, 78.0), (0.05, 110.0)])
def test_cavity_partials_and_values(dc, speed):
    prob = check_component_partials(
        Cavity(), {'cavitator_diameter': dc, 'speed': speed, 'afterbody_x': 3.92}
    )
    env = Environment()
    sigma = (env.atmospheric_pressure + 1000 * 9.81 * env.depth - env.cavity_pressure) / (
        0.5 * 1000 * speed**2
    )
    assert prob.get_val('cavitation_number')[0] == pytest.approx(sigma, rel=1e-12)
    r_aft = cav.section_radius(dc, sigma, 3.92)
    assert prob.get_val('cavity_clearance')[0] == pytest.approx(0.1 - r_aft, rel=1e-10)


def test_breguet_partials_and_nominal_figure():
    prob = check_component_partials(BreguetRange(), method='cs', atol=1e-10, rtol=1e-10)
    # S21 with the reference's nominal figures: 1000 * 78 * 150 / 18317.6 = 638.73 m
    assert prob.get_val('range')[0] == pytest.approx(638.7, abs=0.05)


def _trim_values(z, design=None):
    mp = mass_properties(design)
    vals = dict(design or {})
    vals.update({name: z[sl] for name, sl in TRIM_SLICES.items()})
    vals.update({q.name: getattr(mp, q.name) for q in registry.MASS_PROPERTIES})
    speed = (design or {}).get('speed', 78.0)
    vals['cavitation_number'] = cav.cavitation_number(speed, Environment())
    return vals


@pytest.mark.parametrize('load_factor', [1.0, 2.0])
def test_trim_partials_at_trim(load_factor):
    z = trim(load_factor=load_factor).vector
    prob = check_component_partials(
        Trim(load_factor=load_factor), _trim_values(z), atol=1e-4, rtol=1e-5
    )
    assert np.linalg.norm(prob.get_val('force_residual')) < 1e-6
    assert prob.get_val('turn_rate')[0] == pytest.approx(
        9.81 / 78.0 * np.sqrt(load_factor**2 - 1.0)
    )


def test_trim_partials_while_planing():
    """Nose up by 1.5 deg: the afterbody planes, so the planing partials are exercised."""
    z = trim().vector.copy()
    z[1] = np.deg2rad(1.5)
    z[5] = -78.0 * np.sin(z[1])
    prob = check_component_partials(Trim(), _trim_values(z), atol=1e-3, rtol=1e-5)
    assert prob.get_val('planing_depth')[0] > 0.0
