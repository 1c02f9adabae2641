"""OpenMDAO component: the margins of the maneuver time to a list of limits T_max."""

import numpy as np
import openmdao.api as om

from scmdao.config.variables import add_registered_input, add_registered_output


class ManeuverMargin(om.ExplicitComponent):
    """
    ``maneuver_margin[k] = max_time[k] - maneuver_time``: >= 0 where T_mocp meets the k-th limit.

    ``max_time`` is an input (not an option) so that the limits of a map are recorded with every
    case and the feasible regions can be re-drawn from the recorder file alone.
    """

    def initialize(self):
        """Declare options."""
        self.options.declare('n_limits', types=int, default=1, lower=1, desc='number of T_max')

    def setup(self):
        """Declare inputs and outputs."""
        k = self.options['n_limits']
        add_registered_input(self, 'maneuver_time')
        add_registered_input(self, 'max_time', val=np.full(k, 5.0))
        add_registered_output(self, 'maneuver_margin', val=np.zeros(k))

    def setup_partials(self):
        """Declare the constant sparse partials."""
        k = self.options['n_limits']
        r = np.arange(k)
        self.declare_partials('maneuver_margin', 'max_time', rows=r, cols=r, val=1.0)
        self.declare_partials(
            'maneuver_margin', 'maneuver_time', rows=r, cols=np.zeros(k, int), val=-1.0
        )

    def compute(self, inputs, outputs):
        """
        Compute the margins.

        Parameters
        ----------
        inputs : Vector
            Unscaled, dimensional input variables read via inputs[key].
        outputs : Vector
            Unscaled, dimensional output variables read via outputs[key].
        """
        outputs['maneuver_margin'] = inputs['max_time'] - inputs['maneuver_time']
