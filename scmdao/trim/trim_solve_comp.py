"""
OpenMDAO component: the lowest-thrust trim of the design on the inputs, solved inside the model.

The design problem (`scmdao.problem.builder`) leaves the trim unknowns to the driver, with the
residuals as equality constraints. A design-space map evaluates designs without an optimizer, so
here the trim is solved in the component by the standalone trim NLP (`scmdao.trim.solve.trim`):
the lowest thrust under the residuals and the control limits only, so that the configurational
quantities S22 to S25 are reported (and can be drawn as boundaries) also where they are violated.

The inputs are the design variables and fixed parameters alone, not the mass properties and the
cavitation number that the geometry and cavity components compute: the NLP's parameters are the
design, and it evaluates the mass model and the cavity inside, by the same functions
(`scmdao.geometry.mass.mass_moments`, `scmdao.cavity.cavity.cavitation_number`), so that its
finite-difference partials with respect to the design are total derivatives through them.
Taking the couplings as inputs would draw, in the N2 and the XDSM, a data path that neither the
value nor the derivatives follow (their partials would be zero); that both evaluations agree is
checked by the tests of the model graph (tests/problem/test_model_graph.py). The study's trims
(`scmdao.trim.trim_comp.Trim`) do take the couplings as inputs of their residuals.
"""

import numpy as np
import openmdao.api as om

from scmdao.config import registry
from scmdao.config.options import (
    declare_control_limits,
    declare_environment,
    declare_load_factor,
    declare_model_options,
)
from scmdao.geometry.design import DESIGN_INPUTS, nominal_design
from scmdao.trim.residuals import TRIM_SLICES
from scmdao.trim.solve import feasible_or_unconstrained_trim
from scmdao.trim.trim_comp import TRIM_INPUTS


def trim_solve_outputs():
    """The constraint outputs of `TrimSolve`: the registry's, then the planing depth."""
    cons = registry.applying(registry.CONFIGURATIONAL, registry.TRIM_SOLVE)
    return (*cons, registry.by_name(registry.TRIM_OUTPUTS)['planing_depth'])


_NOM = nominal_design()


def trim_solution():
    """
    The outputs with derivatives: name -> (shape, units, description).

    The trim unknowns, then the registry's configurational constraints of the standalone trim
    and the planing depth (not the diagnostics).
    """
    return {**TRIM_INPUTS, **{q.name: (q.shape, q.units, q.desc) for q in trim_solve_outputs()}}


#: The outputs with derivatives of the registry as imported (see `trim_solution`).
TRIM_SOLUTION = trim_solution()
DIFFERENTIABLE = tuple(TRIM_SOLUTION)


class TrimSolve(om.ExplicitComponent):
    """
    The lowest-thrust level or turning trim of a design, solved by IPOPT at every evaluation.

    Every evaluation starts from the same initial guess, so that a point's result does not depend
    on which points were evaluated before it (a map evaluated in parallel equals the serial one).
    A trim that does not converge raises ``om.AnalysisError`` naming the IPOPT status and the
    design; the outputs are set to NaN first, so that no value of an earlier design is recorded.

    Partials are central finite differences of the re-solved NLP: the map drivers take none, and
    tests/maps/test_maps.py checks the thrust partials against the envelope theorem (-lam_p).
    """

    def initialize(self):
        """Declare options."""
        declare_load_factor(self.options)
        declare_environment(self.options)
        declare_model_options(self.options)
        declare_control_limits(self.options)

    def setup(self):
        """Declare inputs and outputs."""
        for n, (units, desc) in DESIGN_INPUTS.items():
            self.add_input(n, val=_NOM[n], units=units, desc=desc)
        for n, (size, units, desc) in trim_solution().items():
            self.add_output(n, val=np.zeros(size), units=units, desc=desc)
        self.add_output('trim_residual_norm', val=0.0, desc='norm of the 13 trim residuals')
        self.add_output('trim_iterations', val=0.0, desc='IPOPT iterations of the trim')

    def setup_partials(self):
        """Declare finite-difference partials of the solution (see the class docstring)."""
        self.declare_partials(
            list(trim_solution()),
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
        for name, sl in TRIM_SLICES.items():
            outputs[name] = r.vector[sl]
        for q in trim_solve_outputs():
            outputs[q.name] = [r.constraints[e] for e in q.elements]
        outputs['trim_residual_norm'] = r.residual_norm
        outputs['trim_iterations'] = r.iterations
