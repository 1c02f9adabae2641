"""
A vehicle ready for the equations of motion: design, mass properties, environment, options.

`Vehicle` holds scalars that may be floats or CasADi symbols, so that the optimal control
problem can take the design as NLP parameters and differentiate through the mass model.
"""

from scmdao.config.environment import DEFAULT_ENVIRONMENT, Environment
from scmdao.config.model_options import DEFAULT_OPTIONS, FIN_WEDGE_HALF_ANGLE, ModelOptions
from scmdao.geometry.design import DESIGN_VARIABLES, FIXED_PARAMETERS, Design, make_design
from scmdao.geometry.mass import mass_moments

__all__ = [
    'DEFAULT_OPTIONS',
    'FIN_WEDGE_HALF_ANGLE',
    'ModelOptions',
    'Vehicle',
    'vehicle_from_design',
]


class Vehicle:
    """
    Everything the loads and equations of motion need about one vehicle.

    Parameters
    ----------
    values : Mapping
        Design variables and fixed parameters by name (floats or CasADi symbols). Missing
        entries are not filled in: use `vehicle_from_design` for validated numeric designs.
    env : Environment
        Operating environment.
    opts : ModelOptions
        Modelling options.
    mass_props : tuple or None
        ``(mass, x_cm, inertia_axial, inertia_transverse)`` to use instead of the mass model
        (for instance values coming from an upstream OpenMDAO component).

    Attributes
    ----------
    env : Environment
        Operating environment.
    opts : ModelOptions
        Modelling options.
    mass, x_cm, inertia_axial, inertia_transverse : float or expression
        Mass properties about the nose.
    """

    def __init__(self, values, env=DEFAULT_ENVIRONMENT, opts=DEFAULT_OPTIONS, mass_props=None):
        if not isinstance(env, Environment):
            raise TypeError(f'env must be an Environment, got {type(env).__name__}')
        if not isinstance(opts, ModelOptions):
            raise TypeError(f'opts must be ModelOptions, got {type(opts).__name__}')
        for name in (*DESIGN_VARIABLES, *FIXED_PARAMETERS):
            setattr(self, name, values[name])
        self.env = env
        self.opts = opts
        if mass_props is None:
            mass_props = mass_moments(
                self.cone_length,
                self.length,
                self.aft_length,
                self.radius,
                self.nose_radius,
                self.aft_radius,
            )
        self.mass, self.x_cm, self.inertia_axial, self.inertia_transverse = mass_props

    @property
    def fuselage_length(self):
        """L_veh - L_cone - L_aft (m)."""
        return self.length - self.cone_length - self.aft_length

    @property
    def afterbody_x(self):
        """Station of the afterbody (aft end of the fuselage) (m)."""
        return self.length - self.aft_length


def vehicle_from_design(design=None, env=DEFAULT_ENVIRONMENT, opts=DEFAULT_OPTIONS):
    """
    Build a `Vehicle` from a validated numeric design.

    Parameters
    ----------
    design : Design, Mapping or None
        The design; None is the nominal vehicle.
    env : Environment
        Operating environment.
    opts : ModelOptions
        Modelling options.

    Returns
    -------
    Vehicle
        The vehicle.
    """
    d = design if isinstance(design, Design) else make_design(design)
    return Vehicle(d.as_dict(), env=env, opts=opts)
