"""OpenMDAO component: geometry and mass properties of the vehicle (SPEC section 1)."""

from scmdao.core.casadi_component import CasadiExplicitComponent
from scmdao.geometry.design import nominal_design
from scmdao.geometry.mass import DENSITY, mass_moments

_NOM = nominal_design()

#: Inputs of the geometry component: name -> description (all in m).
GEOMETRY_INPUTS = {
    'length': 'overall vehicle length L_veh',
    'cone_length': 'nose cone length L_cone',
    'aft_length': 'aft tube length L_aft',
    'radius': 'fuselage radius R_veh',
    'nose_radius': 'nose radius R_nose',
    'aft_radius': 'aft tube radius R_aft',
    'fin_root_x': 'fin root station x_fin, aft of the nose',
}


class GeometryMass(CasadiExplicitComponent):
    """
    Mass, mass centre and inertia of the uniform-density body; derived stations and ratios.

    The ``fin_root_margin`` output carries the bound L_cone <= x_fin <= L_cone + L_fuselage as
    two values that must be >= 0; ``cone_length_ratio`` and ``aft_length_ratio`` carry the
    bounds of the full design set that are relative to L_veh.
    """

    def initialize(self):
        """Declare options."""
        self.options.declare(
            'density', types=float, default=DENSITY, desc='uniform density of the solid (kg/m**3)'
        )

    def setup(self):
        """Declare inputs and outputs."""
        for name, desc in GEOMETRY_INPUTS.items():
            self.add_input(name, val=_NOM[name], units='m', desc=desc)
        self.add_output('mass', val=150.0, units='kg', desc='vehicle mass m')
        self.add_output('x_cm', val=2.3, units='m', desc='mass-centre station aft of the nose')
        self.add_output(
            'inertia_axial',
            val=1.0,
            units='kg*m**2',
            desc='moment of inertia about the vehicle axis',
        )
        self.add_output(
            'inertia_transverse',
            val=900.0,
            units='kg*m**2',
            desc='moment of inertia about a transverse axis through the nose',
        )
        self.add_output(
            'fuselage_length',
            val=2.7,
            units='m',
            desc='cylindrical fuselage length L_veh - L_cone - L_aft',
        )
        self.add_output(
            'afterbody_x', val=3.9, units='m', desc='afterbody (planing) station L_veh - L_aft'
        )
        self.add_output(
            'fin_root_margin',
            shape=2,
            units='m',
            desc='x_fin - L_cone and L_cone + L_fuselage - x_fin, both >= 0',
        )
        self.add_output('cone_length_ratio', val=0.3, desc='L_cone / L_veh')
        self.add_output('aft_length_ratio', val=0.02, desc='L_aft / L_veh')

    def casadi_outputs(self, i):
        """Geometry and mass expressions."""
        import casadi as ca

        m, xcm, iax, itr = mass_moments(
            i['cone_length'],
            i['length'],
            i['aft_length'],
            i['radius'],
            i['nose_radius'],
            i['aft_radius'],
            density=self.options['density'],
        )
        fus = i['length'] - i['cone_length'] - i['aft_length']
        return {
            'mass': m,
            'x_cm': xcm,
            'inertia_axial': iax,
            'inertia_transverse': itr,
            'fuselage_length': fus,
            'afterbody_x': i['length'] - i['aft_length'],
            'fin_root_margin': ca.vertcat(
                i['fin_root_x'] - i['cone_length'], i['cone_length'] + fus - i['fin_root_x']
            ),
            'cone_length_ratio': i['cone_length'] / i['length'],
            'aft_length_ratio': i['aft_length'] / i['length'],
        }
