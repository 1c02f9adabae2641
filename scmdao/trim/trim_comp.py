"""OpenMDAO component: trim residuals and configurational constraints (SPEC sections 6, 8)."""

import casadi as ca

from scmdao.config import registry
from scmdao.config.options import (
    declare_environment,
    declare_load_factor,
    declare_model_options,
)
from scmdao.config.variables import add_registered_input, add_registered_output
from scmdao.core.casadi_component import CasadiExplicitComponent
from scmdao.dynamics.vehicle import Vehicle
from scmdao.geometry.design import DESIGN_INPUTS
from scmdao.trim.constraints import configuration_constraints
from scmdao.trim.residuals import trim_residuals, turn_rate

_GEOMETRY = [n for n in DESIGN_INPUTS if n != 'speed']

#: Trim unknowns as component inputs: name -> (shape, units, description).
TRIM_INPUTS = {q.name: (q.shape, q.units, q.desc) for q in registry.TRIM_UNKNOWNS}


def trim_outputs():
    """The outputs of `Trim`, as registry quantities: residuals, constraints, reports."""
    cons = [q for q in registry.CONFIGURATIONAL if q.component == 'trim']
    return (*registry.TRIM_RESIDUALS, *cons, *registry.TRIM_OUTPUTS)


class Trim(CasadiExplicitComponent):
    """
    Residuals of a steady level flight or level turn, and the configurational constraints there.

    The trim unknowns are inputs: the design problem makes them design variables and the
    residuals equality constraints, as the reference does (SPEC section 6). The mass properties
    come from the geometry component and the cavitation number at the design speed from the
    cavity component (inputs, so that OpenMDAO chains their partials); the loads at the trim
    state take sigma at the state's speed from it (`Vehicle.sigma`). The outputs are the
    registry's residuals, its configurational constraints computed by the trim (``fin_immersion``
    >= 0, S23, and ``planing_margin`` = h_p - 0.3 R_veh <= 0, S25, ...), the planing depth h_p
    (negative for a fin-supported vehicle, see docs/model.md on S24) and the turn rate.
    """

    def initialize(self):
        """Declare options."""
        declare_load_factor(self.options)
        declare_environment(self.options)
        declare_model_options(self.options)

    def setup(self):
        """Declare inputs and outputs."""
        for n in (*_GEOMETRY, *(q.name for q in registry.COUPLINGS), 'speed'):
            add_registered_input(self, n)
        for q in registry.TRIM_UNKNOWNS:
            add_registered_input(self, q.name)
        self._outputs_meta = trim_outputs()
        for q in self._outputs_meta:
            add_registered_output(self, q.name)

    def casadi_outputs(self, i):
        """Trim residual and constraint expressions."""
        env = self.options['environment']
        values = {n: i[n] for n in _GEOMETRY}
        values['speed'] = i['speed']
        mass_props = tuple(i[q.name] for q in registry.MASS_PROPERTIES)
        veh = Vehicle(
            values,
            env=env,
            opts=self.options['model_options'],
            mass_props=mass_props,
            cavitation_number=i['cavitation_number'],
        )
        z = [i[q.name][k] for q in registry.TRIM_UNKNOWNS for k in range(q.shape)]
        omega = turn_rate(i['speed'], float(self.options['load_factor']), env.gravity)
        res = trim_residuals(veh, i['speed'], omega, z)
        values = configuration_constraints(veh, z, context=None)
        values['turn_rate'] = omega
        out, start = {}, 0
        for q in registry.TRIM_RESIDUALS:
            out[q.name] = ca.vertcat(*res[start : start + q.shape])
            start += q.shape
        for q in self._outputs_meta[len(registry.TRIM_RESIDUALS) :]:
            v = values[q.name]
            out[q.name] = ca.vertcat(*v) if q.shape > 1 else v
        return out
