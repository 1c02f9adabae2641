"""
OpenMDAO component: the lowest-thrust trim of the design on the inputs, solved inside the model.

The design problem (`scmdao.problem.builder`) leaves the trim unknowns to the driver, with the
residuals as equality constraints. A design-space map evaluates designs without an optimizer, so
here the trim is solved in the component by the standalone trim NLP (`scmdao.trim.solve.trim`):
the lowest thrust under the residuals and the control limits only, so that the configurational
quantities S22 to S25 are reported (and can be drawn as boundaries) also where they are violated.
"""

import numpy as np
import openmdao.api as om

from scmdao.config.limits import DEFAULT_LIMITS, ControlLimits
from scmdao.config.options import declare_environment, declare_load_factor, declare_model_options
from scmdao.geometry.design import DESIGN_INPUTS, nominal_design
from scmdao.trim.solve import feasible_or_unconstrained_trim
from scmdao.trim.trim_comp import TRIM_INPUTS

_NOM = nominal_design()

#: Outputs: name -> (shape, units, description): the trim unknowns, then S22 to S25.
TRIM_SOLUTION = {
    **TRIM_INPUTS,
    'fin_immersion': (4, 'm', 'immersed span of each fin (S23: >= 0)'),
    'cavity_clearance': (1, 'm', 'R_veh - r_c at the afterbody (S22: <= 0)'),
    'planing_depth': (1, 'm', 'planing immersion depth h_p'),
    'planing_margin': (1, 'm', 'h_p - 0.3 R_veh (S25: <= 0)'),
}
_SLICES = {
    'attitude': slice(0, 3),
    'body_velocity': slice(3, 6),
    'body_rates': slice(6, 9),
    'thrust': slice(9, 10),
    'cavitator_angle': slice(10, 11),
    'fin_angles': slice(11, 15),
}
#: Outputs with derivatives (the solution and the constraint values; not the diagnostics).
DIFFERENTIABLE = tuple(TRIM_SOLUTION)


class TrimSolve(om.ExplicitComponent):
    """
    The lowest-thrust level or turning trim of a design, solved by IPOPT at every evaluation.

    Every evaluation starts from the same initial guess, so that a point's result does not depend
    on which points were evaluated before it (a map evaluated in parallel equals the serial one).
    A trim that does not converge raises ``om.AnalysisError`` naming the IPOPT status and the
    design; the outputs are set to NaN first, so that no value of an earlier design is recorded.

    Partials are central finite differences of the re-solved NLP: the map drivers take none, and
    tests/test_maps.py checks the thrust partials against the envelope theorem (-lam_p).
    """

    def initialize(self):
        """Declare options."""
        declare_load_factor(self.options)
        declare_environment(self.options)
        declare_model_options(self.options)
        self.options.declare(
            'limits',
            types=ControlLimits,
            default=DEFAULT_LIMITS,
            desc='control bounds of the trim',
            recordable=False,
        )

    def setup(self):
        """Declare inputs and outputs."""
        for n, (units, desc) in DESIGN_INPUTS.items():
            self.add_input(n, val=_NOM[n], units=units, desc=desc)
        for n, (size, units, desc) in TRIM_SOLUTION.items():
            self.add_output(n, val=np.zeros(size), units=units, desc=desc)
        self.add_output('trim_residual_norm', val=0.0, desc='norm of the 13 trim residuals')
        self.add_output('trim_iterations', val=0.0, desc='IPOPT iterations of the trim')

    def setup_partials(self):
        """Declare finite-difference partials of the solution (see the class docstring)."""
        self.declare_partials(
            list(DIFFERENTIABLE),
            list(DESIGN_INPUTS),
            method='fd',
            form='central',
            step=1e-6,
            step_calc='rel_avg',
        )

    def compute(self, inputs, outputs):
        """
        Solve the trim.

        Parameters
        ----------
        inputs : Vector
            Unscaled, dimensional input variables read via inputs[key].
        outputs : Vector
            Unscaled, dimensional output variables read via outputs[key].
        """
        outputs.set_val(np.nan)
        design = {n: float(inputs[n][0]) for n in DESIGN_INPUTS}
        n = self.options['load_factor']
        try:
            # the lowest-thrust trim that meets S22-S25 where one exists; else the lowest-thrust
            # trim within the control limits alone, with its violations reported
            r = feasible_or_unconstrained_trim(
                design,
                load_factor=n,
                env=self.options['environment'],
                opts=self.options['model_options'],
                limits=self.options['limits'],
            )
        except ValueError as err:
            raise om.AnalysisError(f'{self.msginfo}: {err}') from None
        if not r.success:
            raise om.AnalysisError(
                f'{self.msginfo}: trim at n = {n:g} did not converge: IPOPT {r.status!r}, '
                f'residual norm {r.residual_norm:.3e}; design {design}'
            )
        for name, sl in _SLICES.items():
            outputs[name] = r.vector[sl]
        c = r.constraints
        outputs['fin_immersion'] = [c[f'fin_immersion_{k}'] for k in range(1, 5)]
        for name in ('cavity_clearance', 'planing_depth', 'planing_margin'):
            outputs[name] = c[name]
        outputs['trim_residual_norm'] = r.residual_norm
        outputs['trim_iterations'] = r.iterations
