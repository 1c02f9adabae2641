"""OpenMDAO component: geometry and mass properties of the vehicle (SPEC section 1)."""

from scmdao.config import registry
from scmdao.config.variables import add_registered_input, add_registered_output
from scmdao.core.casadi_component import CasadiExplicitComponent
from scmdao.geometry.design import afterbody_x, fuselage_length
from scmdao.geometry.mass import DENSITY, mass_moments

#: Inputs of the geometry component (registered names).
GEOMETRY_INPUTS = (
    'length',
    'cone_length',
    'aft_length',
    'radius',
    'nose_radius',
    'aft_radius',
    'fin_root_x',
)
#: Outputs of the geometry component (registered names): the mass properties, the stations and
#: the design constraints.
GEOMETRY_OUTPUTS = (
    *(q.name for q in registry.MASS_PROPERTIES),
    'fuselage_length',
    'afterbody_x',
    *(q.name for q in registry.DESIGN_CONSTRAINTS if q.name != registry.MASS.name),
)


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
        for name in GEOMETRY_INPUTS:
            add_registered_input(self, name)
        for name in GEOMETRY_OUTPUTS:
            add_registered_output(self, name)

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
        fus = fuselage_length(i['length'], i['cone_length'], i['aft_length'])
        return {
            'mass': m,
            'x_cm': xcm,
            'inertia_axial': iax,
            'inertia_transverse': itr,
            'fuselage_length': fus,
            'afterbody_x': afterbody_x(i['length'], i['aft_length']),
            'fin_root_margin': ca.vertcat(
                i['fin_root_x'] - i['cone_length'], i['cone_length'] + fus - i['fin_root_x']
            ),
            'cone_length_ratio': i['cone_length'] / i['length'],
            'aft_length_ratio': i['aft_length'] / i['length'],
        }
