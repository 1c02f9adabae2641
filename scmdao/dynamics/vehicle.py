"""
A vehicle ready for the equations of motion: design, mass properties, environment, options.

`Vehicle` holds scalars that may be floats or CasADi symbols, so that the optimal control
problem can take the design as NLP parameters and differentiate through the mass model.
"""

from scmdao.cavity.cavity import cavitation_number
from scmdao.config.environment import DEFAULT_ENVIRONMENT, Environment
from scmdao.config.model_options import DEFAULT_OPTIONS, FIN_WEDGE_HALF_ANGLE, ModelOptions
from scmdao.core.errors import InputTypeError, shown
from scmdao.geometry.design import (
    DESIGN_VARIABLES,
    FIXED_PARAMETERS,
    BodyStations,
    Design,
    make_design,
)
from scmdao.geometry.mass import mass_moments

__all__ = [
    'DEFAULT_OPTIONS',
    'FIN_WEDGE_HALF_ANGLE',
    'ModelOptions',
    'Vehicle',
    'vehicle_from_design',
]


class Vehicle(BodyStations):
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
    cavitation_number : float, expression or None
        Cavitation number sigma_V at the design speed ``values['speed']`` to use instead of the
        environment's (the output of an upstream cavity component); see `sigma`.

    Attributes
    ----------
    env : Environment
        Operating environment.
    opts : ModelOptions
        Modelling options.
    mass, x_cm, inertia_axial, inertia_transverse : float or expression
        Mass properties about the nose.
    fuselage_length, afterbody_x : float or expression
        Stations of the body (`BodyStations`).
    """

    def __init__(
        self,
        values,
        env=DEFAULT_ENVIRONMENT,
        opts=DEFAULT_OPTIONS,
        mass_props=None,
        cavitation_number=None,
    ):
        if not isinstance(env, Environment):
            raise InputTypeError(f'env = {shown(env)} must be an Environment')
        if not isinstance(opts, ModelOptions):
            raise InputTypeError(f'opts = {shown(opts)} must be a ModelOptions')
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
        self.cavitation_number = cavitation_number

    def sigma(self, speed):
        """
        Cavitation number at a speed through the water, (S4).

        With a given sigma_V at the design speed V it is sigma_V (V / speed)^2, equal to
        (p_inf - p_c) / (0.5 rho_w speed^2) because sigma is proportional to 1 / speed^2.

        Parameters
        ----------
        speed : float or expression
            Speed of the cavitator (m/s).

        Returns
        -------
        float or expression
            sigma.
        """
        if self.cavitation_number is None:
            return cavitation_number(speed, self.env)
        return self.cavitation_number * (self.speed / speed) ** 2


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
