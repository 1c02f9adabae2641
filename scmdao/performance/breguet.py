"""Breguet range at constant speed and lift-to-drag ratio (SPEC equations S20, S21)."""

import numpy as np
import openmdao.api as om

from scmdao.config import registry
from scmdao.config.model_options import BREGUET_A0
from scmdao.config.variables import add_registered_input, add_registered_output

_THRUST = registry.lookup('thrust')

__all__ = ['BREGUET_A0', 'BreguetRange', 'breguet_range']


def breguet_range(speed, mass, thrust, a0=BREGUET_A0):
    """
    Range D = a_0 V m / delta_T (m), S21, with F_L / F_D = W / delta_T in level flight.

    Parameters
    ----------
    speed : float
        V (m/s).
    mass : float
        m (kg).
    thrust : float
        Level-trim thrust delta_T (N).
    a0 : float
        Breguet constant (m/s).

    Returns
    -------
    float
        D (m).
    """
    return a0 * speed * mass / thrust


class BreguetRange(om.ExplicitComponent):
    """Range of straight level flight from the level-trim thrust (S21), analytic partials."""

    def initialize(self):
        """Declare options."""
        self.options.declare(
            'a0',
            types=float,
            default=BREGUET_A0,
            desc='Breguet constant I_sp g ln(1/(1 - r_mp)) (m/s)',
        )

    def setup(self):
        """Declare inputs and outputs."""
        add_registered_input(self, 'speed')
        add_registered_input(self, 'mass')
        # the nominal level-trim thrust: a finite range before the input is connected
        add_registered_input(self, 'thrust', val=18317.6, desc=f'{_THRUST.desc}, of the level trim')
        add_registered_output(self, registry.RANGE.name)

    def setup_partials(self):
        """Declare partials."""
        self.declare_partials('range', ['speed', 'mass', 'thrust'])

    def compute(self, inputs, outputs):
        """
        Evaluate the range.

        Parameters
        ----------
        inputs : Vector
            Unscaled, dimensional input variables read via inputs[key].
        outputs : Vector
            Unscaled, dimensional output variables read via outputs[key].
        """
        thrust = inputs['thrust']
        if not np.all(thrust > 0.0):
            raise om.AnalysisError(f'{self.msginfo}: thrust = {thrust} N must be > 0')
        outputs['range'] = breguet_range(
            inputs['speed'], inputs['mass'], thrust, self.options['a0']
        )

    def compute_partials(self, inputs, partials):
        """
        Evaluate the partials.

        Parameters
        ----------
        inputs : Vector
            Unscaled, dimensional input variables read via inputs[key].
        partials : Jacobian
            Sub-jac components written to partials[output_name, input_name].
        """
        a0 = self.options['a0']
        v, m, t = inputs['speed'], inputs['mass'], inputs['thrust']
        partials['range', 'speed'] = a0 * m / t
        partials['range', 'mass'] = a0 * v / t
        partials['range', 'thrust'] = -a0 * v * m / t**2
