"""
OpenMDAO component: the minimum time of the maneuver, with post-optimal sensitivities.

``maneuver_time`` is the optimal objective J* = T* + (a control-variation penalty of about 1e-5 s)
of the maneuver NLP for the design on the inputs. Its partials come from
the same solve: by the envelope theorem dT*/dp = -lam_p (CasADi's ``calc_lam_p``), exact at a
KKT point, because every design-dependent limit of the NLP is a constraint g(x, p) and none is a
bound. A failed solve raises ``om.AnalysisError`` with IPOPT's status and the design.

The value is a function of the design alone: each new design is solved from the fixed cold
starts of `scmdao.maneuver.solve.maneuver`, not from the previous solution. A warm start from
the previous design can land in another local minimum of the maneuver NLP (at the reference's A1
design a warm chain from the nominal ends at 4.604 s, every cold start at 4.703 s), which would
make the constraint's value, and so the optimum, depend on the path the driver took
(docs/solver_notes.md 12.5). ``warm_start=True`` is kept for exploration where speed matters more.

The inputs are the design variables and fixed parameters alone, not the mass properties and the
cavitation number that the geometry and cavity components compute: the NLP's parameters are the
design, and the optimal control problem evaluates the mass model and the cavity inside, by the
same functions (`scmdao.geometry.mass.mass_moments`, `scmdao.cavity.cavity.cavitation_number`),
so that its -lam_p are total derivatives through them. Taking the couplings as inputs would
draw, in the N2 and the XDSM, a data path that neither the value nor the derivatives follow
(their partials would be zero); that both evaluations agree is checked by the tests of the
model graph (tests/problem/test_model_graph.py).
"""

import numpy as np
import openmdao.api as om

from scmdao.config import registry
from scmdao.config.options import declare_environment, declare_model_options
from scmdao.config.reported import DIAGNOSTICS as _DIAGNOSTICS
from scmdao.config.variables import add_registered_input, add_registered_output
from scmdao.geometry.design import DESIGN_INPUTS
from scmdao.maneuver.limits import DEFAULT_MANEUVER_LIMITS, ManeuverLimits
from scmdao.maneuver.result import ManeuverError
from scmdao.maneuver.solve import DEFAULT_INTERVALS, maneuver

#: The maneuver's diagnostics (outputs besides the maneuver time).
DIAGNOSTICS = tuple(q for q in _DIAGNOSTICS if q.component == 'maneuver')
#: How many recent solves the component keeps, to answer a design it has just solved again:
#: enough for a central difference over the 8 design variables and its base point (17).
RECENT = 20
_INPUTS = DESIGN_INPUTS


class Maneuver(om.ExplicitComponent):
    """
    Minimum time T_mocp of the heading-change maneuver of the design on the inputs.

    Attributes
    ----------
    result : ManeuverResult or None
        The last successful solution (the next warm start, with ``warm_start=True``).
    n_solves : int
        Number of maneuver solves so far (including failed ones).
    active : bool
        Solve the maneuver (default). A driver stage that does not use the maneuver constraint
        (the first stage of `RandomRestartDriver`) sets it False: the outputs are then NaN (not
        evaluated, never a value of another design) and the partials zero.
    """

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.result = None
        self.n_solves = 0
        self._solved_at = None
        self._recent = {}  # design (sorted items) -> result, the last RECENT solves
        self.active = True

    def reset(self):
        """Forget the last solution: the next evaluation solves from a cold start."""
        self.result = None
        self._solved_at = None
        self._recent = {}

    def initialize(self):
        """Declare options."""
        self.options.declare(
            'heading_change_deg',
            types=(int, float),
            default=40.0,
            desc='heading change of the maneuver (deg)',
        )
        self.options.declare(
            'intervals',
            types=int,
            default=DEFAULT_INTERVALS,
            lower=4,
            desc='number of grid intervals of the transcription',
        )
        self.options.declare(
            'warm_start',
            types=bool,
            default=False,
            desc='start each solve from the previous solution: faster, but T_mocp is then the '
            'local minimum nearest the path that reached the design, not a function of the design '
            '(default False: the cold starts of scmdao.maneuver.solve.maneuver)',
        )
        declare_environment(self.options)
        declare_model_options(self.options)
        self.options.declare(
            'level_trim_guess',
            types=bool,
            default=False,
            desc="take the study's level-trim unknowns as inputs (level_<name>): a further start "
            "of the maneuver's own level trim, tried when its default starts fail",
        )
        self.options.declare(
            'limits',
            types=ManeuverLimits,
            default=DEFAULT_MANEUVER_LIMITS,
            desc='control and path limits of the maneuver',
            recordable=False,
        )

    def setup(self):
        """Declare inputs and outputs."""
        for n in _INPUTS:
            add_registered_input(self, n)
        if self.options['level_trim_guess']:
            for q in registry.TRIM_UNKNOWNS:
                add_registered_input(
                    self,
                    q.name,
                    prefix='level_',
                    desc=f"{q.desc} of the study's level trim: a start of the maneuver's own "
                    'level trim (no derivative: the trim it reaches is a function of the design)',
                )
        for n in (registry.MANEUVER_TIME.name, *(q.name for q in DIAGNOSTICS)):
            add_registered_output(self, n)

    def setup_partials(self):
        """Declare the partials of the maneuver time (from -lam_p)."""
        self.declare_partials('maneuver_time', list(_INPUTS))
        self.set_check_partial_options(
            wrt='*', method='fd', form='central', step=1e-5, step_calc='rel_avg'
        )

    def _values(self, inputs):
        vals = {n: float(inputs[n][0]) for n in _INPUTS}
        bad = {n: v for n, v in vals.items() if not np.isfinite(v)}
        if bad:
            raise om.AnalysisError(f'{self.msginfo}: non-finite design inputs {bad}')
        return vals

    def compute(self, inputs, outputs):
        """
        Solve the maneuver.

        Parameters
        ----------
        inputs : Vector
            Unscaled, dimensional input variables read via inputs[key].
        outputs : Vector
            Unscaled, dimensional output variables read via outputs[key].
        """
        if not self.active:
            outputs.set_val(np.nan)
            return
        vals = self._values(inputs)
        # a design solved a moment ago, the last one included (OpenMDAO re-runs every component
        # of the model, e.g. for finite differences on other variables), is not solved again;
        # to 12 significant digits: finite differences come back to their base point with a
        # rounding error (x + h - h), between the perturbations of the design and those of the
        # trim unknowns; T* differs by that much relative, far inside the solver's tolerance
        key = tuple(sorted((k, float(f'{v:.11e}')) for k, v in vals.items()))
        if key in self._recent:
            self.result, self._solved_at = self._recent[key], vals
            self._write(self.result, outputs)
            return
        warm = self.result if self.options['warm_start'] else None
        guess = None
        if self.options['level_trim_guess']:
            guess = np.concatenate(
                [
                    np.asarray(inputs[f'level_{q.name}'], float).ravel()
                    for q in registry.TRIM_UNKNOWNS
                ]
            )
        self.n_solves += 1
        try:
            r = maneuver(
                vals,
                heading_change_deg=self.options['heading_change_deg'],
                intervals=self.options['intervals'],
                env=self.options['environment'],
                opts=self.options['model_options'],
                limits=self.options['limits'],
                warm_start=warm,
                level_guess=guess,
            )
        except (ManeuverError, ValueError) as err:
            # no value of an earlier design may be recorded with this failed one
            outputs.set_val(np.nan)
            raise om.AnalysisError(f'{self.msginfo}: {err}') from None
        self.result = r
        self._solved_at = vals
        self._recent[key] = r
        while len(self._recent) > RECENT:
            self._recent.pop(next(iter(self._recent)))
        self._write(r, outputs)

    @staticmethod
    def _write(r, outputs):
        outputs['maneuver_time'] = r.objective
        outputs['maneuver_iterations'] = r.iterations
        outputs['maneuver_status'] = 0.0 if r.status == 'Solve_Succeeded' else 1.0
        outputs['maneuver_solve_time'] = r.solve_time
        outputs['maneuver_min_margin'] = r.min_margin()

    def compute_partials(self, inputs, partials):
        """
        Post-optimal sensitivities dT*/dp = -lam_p of the last solve.

        Parameters
        ----------
        inputs : Vector
            Unscaled, dimensional input variables read via inputs[key].
        partials : Jacobian
            Sub-jac components written to partials[output_name, input_name].
        """
        if not self.active:
            for n in _INPUTS:
                partials['maneuver_time', n] = 0.0
            return
        if self.result is None or self._values(inputs) != self._solved_at:
            # solve at these inputs for the sensitivities; the model's outputs stay as they are
            self.compute(inputs, _Discarded())
        for n in _INPUTS:
            partials['maneuver_time', n] = self.result.sensitivity[n]


class _Discarded(dict):
    """Outputs of a solve made for its sensitivities only: what is written is kept aside."""

    def set_val(self, val):
        """Set every output (kept aside)."""
        self['*'] = val
