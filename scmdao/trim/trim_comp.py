"""OpenMDAO component: trim residuals and configurational constraints (SPEC sections 6, 8)."""

import casadi as ca
import numpy as np

from scmdao.config.options import (
    declare_environment,
    declare_load_factor,
    declare_model_options,
)
from scmdao.core.casadi_component import CasadiExplicitComponent
from scmdao.dynamics.vehicle import Vehicle
from scmdao.geometry.design import DESIGN_INPUTS, nominal_design
from scmdao.trim.residuals import trim_residuals, turn_rate
from scmdao.trim.solve import configuration_constraints

_NOM = nominal_design()
_GEOMETRY = [n for n in DESIGN_INPUTS if n != 'speed']
_MASS = {
    'mass': ('kg', 150.0, 'vehicle mass'),
    'x_cm': ('m', 2.3, 'mass-centre station aft of the nose'),
    'inertia_axial': ('kg*m**2', 0.7, 'moment of inertia about the axis'),
    'inertia_transverse': ('kg*m**2', 937.0, 'transverse moment of inertia about the nose'),
}

#: Trim unknowns as component inputs: name -> (shape, units, description).
TRIM_INPUTS = {
    'attitude': (3, 'rad', 'roll, pitch (nose up), yaw'),
    'body_velocity': (3, 'm/s', 'velocity of the nose in body axes (u, v, w)'),
    'body_rates': (3, 'rad/s', 'angular velocity in body axes (p, q, r)'),
    'thrust': (1, 'N', 'thrust delta_T'),
    'cavitator_angle': (1, 'rad', 'cavitator deflection delta_N'),
    'fin_angles': (4, 'rad', 'fin deflections delta_F1..delta_F4'),
}


class Trim(CasadiExplicitComponent):
    """
    Residuals of a steady level flight or level turn, and the configurational constraints there.

    The trim unknowns are inputs: the design problem makes them design variables and the
    residuals equality constraints, as the reference does (SPEC section 6). Outputs
    ``fin_immersion`` (>= 0, S23) and ``planing_margin`` = h_p - 0.3 R_veh (<= 0, S25) are the
    configurational constraints of this flight condition; ``planing_depth`` h_p is reported
    (negative for a fin-supported vehicle, see docs/model.md on S24).
    """

    def initialize(self):
        """Declare options."""
        declare_load_factor(self.options)
        declare_environment(self.options)
        declare_model_options(self.options)

    def setup(self):
        """Declare inputs and outputs."""
        for n in _GEOMETRY:
            units, desc = DESIGN_INPUTS[n]
            self.add_input(n, val=_NOM[n], units=units, desc=desc)
        for n, (units, val, desc) in _MASS.items():
            self.add_input(n, val=val, units=units, desc=desc)
        self.add_input('speed', val=_NOM['speed'], units='m/s', desc='flight speed V')
        for n, (size, units, desc) in TRIM_INPUTS.items():
            self.add_input(n, val=np.zeros(size), units=units, desc=desc)
        self.add_output(
            'force_residual', shape=3, units='N', desc='resultant force in body axes (S1a, steady)'
        )
        self.add_output(
            'moment_residual',
            shape=3,
            units='N*m',
            desc='resultant moment about the nose in body axes (S1b, steady)',
        )
        self.add_output('velocity_residual', shape=3, units='m/s', desc='v^B - R^T v^E (desired)')
        self.add_output('rate_residual', shape=3, units='rad/s', desc='w^B - R^T w^E (desired)')
        self.add_output('sideslip', units='m/s', desc='body lateral velocity v . b2')
        self.add_output(
            'fin_immersion',
            shape=4,
            units='m',
            desc='span of each fin outside the cavity, >= 0 (S23)',
        )
        self.add_output('planing_depth', units='m', desc='afterbody immersion h_p')
        self.add_output('planing_margin', units='m', desc='h_p - 0.3 R_veh, <= 0 (S25)')
        self.add_output('turn_rate', units='rad/s', desc='turn rate (g/V) sqrt(n^2 - 1)')

    def casadi_outputs(self, i):
        """Trim residual and constraint expressions."""
        env = self.options['environment']
        values = {n: i[n] for n in _GEOMETRY}
        values['speed'] = i['speed']
        mass_props = tuple(i[n] for n in _MASS)
        veh = Vehicle(values, env=env, opts=self.options['model_options'], mass_props=mass_props)
        z = [i['attitude'][k] for k in range(3)] + [i['body_velocity'][k] for k in range(3)]
        z += [i['body_rates'][k] for k in range(3)] + [i['thrust'], i['cavitator_angle']]
        z += [i['fin_angles'][k] for k in range(4)]
        omega = turn_rate(i['speed'], float(self.options['load_factor']), env.gravity)
        res = trim_residuals(veh, i['speed'], omega, z)
        cc = configuration_constraints(veh, z)
        return {
            'force_residual': ca.vertcat(*res[0:3]),
            'moment_residual': ca.vertcat(*res[3:6]),
            'velocity_residual': ca.vertcat(*res[6:9]),
            'rate_residual': ca.vertcat(*res[9:12]),
            'sideslip': res[12],
            'fin_immersion': ca.vertcat(*cc['fin_immersion']),
            'planing_depth': cc['planing_depth'],
            'planing_margin': cc['planing_margin'],
            'turn_rate': omega,
        }
