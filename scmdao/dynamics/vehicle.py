"""
A vehicle ready for the equations of motion: design, mass properties, environment, options.

`Vehicle` holds scalars that may be floats or CasADi symbols, so that the optimal control
problem can take the design as NLP parameters and differentiate through the mass model.
"""

import math
from dataclasses import dataclass, fields

from scmdao.cavity.environment import DEFAULT_ENVIRONMENT, Environment
from scmdao.geometry.design import DESIGN_VARIABLES, FIXED_PARAMETERS, Design, make_design
from scmdao.geometry.mass import mass_moments

#: Calibrated fin wedge half-angle (rad); see docs/model.md, "Calibration".
FIN_WEDGE_HALF_ANGLE = 0.09281556


@dataclass(frozen=True)
class ModelOptions:
    """
    Modelling choices that are not design variables (docs/model.md gives their sources).

    Attributes
    ----------
    smooth : bool
        Smooth the wet/dry and contact switches (for gradient-based use) or keep them sharp.
    fin_wedge_half_angle : float
        Half-angle epsilon of the wedge fin section (rad); calibrated on the nominal thrust.
    fin_span_width : float
        Softplus width of the fin wetted-span clip (m).
    fin_face_width : float
        Softplus width of the fin face ventilation switch (rad).
    planing_depth_width : float
        Softplus width of the planing contact switch h_p > 0 (m).
    planing_angle_width : float
        Softplus width of the floor sin(alpha_p) >= 0.
    planing_offset_width : float
        Regularization of |e| near a concentric cavity (m).
    """

    smooth: bool = True
    fin_wedge_half_angle: float = FIN_WEDGE_HALF_ANGLE
    fin_span_width: float = 1.0e-3
    fin_face_width: float = 2.0e-3
    planing_depth_width: float = 2.0e-4
    planing_angle_width: float = 1.0e-3
    planing_offset_width: float = 1.0e-5

    def __post_init__(self):
        for f in fields(self):
            if f.name == 'smooth':
                continue
            v = getattr(self, f.name)
            if not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0.0:
                raise ValueError(f'model option {f.name!r} = {v!r} must be a finite number > 0')


DEFAULT_OPTIONS = ModelOptions()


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
