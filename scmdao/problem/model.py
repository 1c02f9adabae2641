"""
The model graph of a case, shared by the study and the maps.

`build_model` serves `scmdao.problem.builder` and `scmdao.maps.model`::

    design -> geometry -> cavity -> level_trim [-> turn_trim] -> performance (range)
                  |          |                                [-> maneuver (T_mocp)]
                  +----------+--> mass properties and cavitation number into the study's trims

Every design variable and fixed parameter is promoted under its physical name, and so are the
coupling variables of `scmdao.config.registry.COUPLINGS` (``mass``, ``x_cm``, ``inertia_*``,
``cavitation_number``): OpenMDAO connects them from the geometry and cavity components to the
study's trims (`Trim`, whose residuals take them as inputs) and chains their partials.

The components that solve an NLP of their own, the maneuver (`Maneuver`) and the trims of a map
(`TrimSolve`), take the design alone: their NLPs evaluate the mass model and the cavity inside,
by the functions of the geometry and cavity components, and their derivatives with respect to
the design are total derivatives through them. No coupling is drawn into them, since no value or
derivative flows along one (tests/problem/test_model_graph.py checks that both evaluations
agree).
"""

import openmdao.api as om

from scmdao.cavity.cavity_comp import Cavity
from scmdao.config import registry
from scmdao.config.limits import DEFAULT_LIMITS
from scmdao.config.model_options import DEFAULT_OPTIONS
from scmdao.config.options import declare_environment, declare_load_factor, declare_model_options
from scmdao.config.variables import add_registered_output
from scmdao.geometry.design import DESIGN_INPUTS
from scmdao.geometry.geometry_comp import GeometryMass
from scmdao.maneuver.maneuver_comp import Maneuver
from scmdao.maneuver.solve import DEFAULT_INTERVALS
from scmdao.performance.breguet import BreguetRange
from scmdao.trim.trim_comp import Trim
from scmdao.trim.trim_solve_comp import TrimSolve

#: Heading change of the maneuver of a case whose maneuver does not give one (deg).
DEFAULT_HEADING_CHANGE = 40.0
#: The inputs of the study's trims (`TrimGroup`): the design and the coupling variables.
COUPLED_INPUTS = (*DESIGN_INPUTS, *(q.name for q in registry.COUPLINGS))


class TrimGroup(om.Group):
    """A flight condition: its trim unknowns (an IVC) and its `Trim` component."""

    def initialize(self):
        """Declare options."""
        declare_load_factor(self.options)
        declare_environment(self.options)
        declare_model_options(self.options)

    def setup(self):
        """Add the unknowns and the residual component."""
        ivc = self.add_subsystem('unknowns', om.IndepVarComp(), promotes=['*'])
        for q in registry.TRIM_UNKNOWNS:
            add_registered_output(ivc, q.name)
        self.add_subsystem(
            'trim',
            Trim(
                load_factor=self.options['load_factor'],
                environment=self.options['environment'],
                model_options=self.options['model_options'],
            ),
            promotes=['*'],
        )


def flight_conditions(case):
    """The trims of a case, as (group name, load factor): the level trim, then the turn."""
    conditions = [(registry.LEVEL_TRIM, 1.0)]
    if case.turn_load_factor is not None:
        conditions.append((registry.TURN_TRIM, case.turn_load_factor))
    return conditions


def build_model(
    model,
    case,
    model_options=DEFAULT_OPTIONS,
    trims='driver',
    maneuver=None,
    warm_start=False,
    limits=DEFAULT_LIMITS,
):
    """
    Add the disciplines of a case to a group, connected through promoted names.

    Parameters
    ----------
    model : om.Group
        The group (the problem's model); the design inputs are left to the caller (an IVC in
        the study, the auto-IVC in a map).
    case : Case
        The case: environment, turn load factor.
    model_options : ModelOptions
        Modelling options.
    trims : str
        ``'driver'``: each trim's unknowns are independent variables for the driver, with its
        residuals as constraints (`TrimGroup`, the study); ``'solve'``: each trim is solved
        inside the model (`TrimSolve`, the maps).
    maneuver : dict or None
        ``heading_change_deg`` and optional ``intervals`` of a maneuver component; None: none.
    warm_start : bool
        Start each maneuver solve from the previous solution (default False: from the design's
        own cold starts, so that T_mocp is a function of the design alone; `Maneuver`).
    limits : ControlLimits
        Control bounds of solved trims.

    Returns
    -------
    list
        The flight conditions, as `flight_conditions` returns them.
    """
    if trims not in ('driver', 'solve'):
        raise ValueError(f"trims = {trims!r} must be 'driver' or 'solve'")
    env = case.environment
    model.add_subsystem('geometry', GeometryMass(), promotes=['*'])
    model.add_subsystem('cavity', Cavity(environment=env), promotes=['*'])
    conditions = flight_conditions(case)
    for group, n in conditions:
        if trims == 'driver':
            comp = TrimGroup(load_factor=n, environment=env, model_options=model_options)
            model.add_subsystem(group, comp, promotes_inputs=list(COUPLED_INPUTS))
        else:
            comp = TrimSolve(
                load_factor=n, environment=env, model_options=model_options, limits=limits
            )
            model.add_subsystem(group, comp, promotes_inputs=list(DESIGN_INPUTS))
    model.add_subsystem(
        'performance', BreguetRange(), promotes_inputs=['speed', 'mass'], promotes_outputs=['range']
    )
    model.connect(f'{registry.LEVEL_TRIM}.thrust', 'performance.thrust')
    if maneuver is not None:
        model.add_subsystem(
            'maneuver',
            Maneuver(
                heading_change_deg=maneuver.get('heading_change_deg', DEFAULT_HEADING_CHANGE),
                intervals=maneuver.get('intervals', DEFAULT_INTERVALS),
                warm_start=warm_start,
                environment=env,
                model_options=model_options,
                level_trim_guess=trims == 'driver',
            ),
            promotes_inputs=list(DESIGN_INPUTS),
            promotes_outputs=[registry.MANEUVER_TIME.name],
        )
        if trims == 'driver':
            # the study's level trim, a further start of the maneuver's own (no derivative)
            for q in registry.TRIM_UNKNOWNS:
                model.connect(f'{registry.LEVEL_TRIM}.{q.name}', f'maneuver.level_{q.name}')
    return conditions
