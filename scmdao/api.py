"""
The public namespace of scmdao: ``import scmdao.api as sc``.

Physics core (floats and CasADi symbols alike), the standalone trim, the OpenMDAO components,
case files and the problem builder, and the studies.
"""

from scmdao.cavity.cavity import (
    cavitation_number,
    drag_coefficient,
    half_length,
    max_radius,
    section_radius,
    section_radius_rate,
)
from scmdao.cavity.cavity_comp import Cavity
from scmdao.config import (
    BREGUET_A0,
    DEFAULT_ENVIRONMENT,
    DEFAULT_LIMITS,
    DEFAULT_OPTIONS,
    PLANING_DEPTH_RATIO,
    ControlLimits,
    Environment,
    ModelOptions,
)
from scmdao.dynamics.eom import casadi_functions, explicit, implicit
from scmdao.dynamics.eom import state_derivative as _state_derivative
from scmdao.dynamics.loads import loads
from scmdao.dynamics.states import (
    CONTROL_INDEX,
    CONTROL_NAMES,
    CONTROLS,
    STATE_INDEX,
    STATE_NAMES,
    STATES,
)
from scmdao.dynamics.vehicle import Vehicle, vehicle_from_design
from scmdao.geometry.design import (
    DESIGN_VARIABLES,
    FIXED_PARAMETERS,
    Design,
    design_vector,
    make_design,
    nominal_design,
)
from scmdao.geometry.geometry_comp import GeometryMass
from scmdao.geometry.mass import MassProperties, mass_properties
from scmdao.maneuver.io import plot_maneuver, result_to_dict, save_result
from scmdao.maneuver.limits import DEFAULT_MANEUVER_LIMITS, ManeuverLimits
from scmdao.maneuver.maneuver_comp import Maneuver
from scmdao.maneuver.solve import maneuver, maneuver_nlp
from scmdao.maneuver.transcription import ManeuverError, ManeuverNLP, ManeuverResult
from scmdao.maps.driver import MapDriver
from scmdao.maps.margin_comp import ManeuverMargin
from scmdao.maps.model import MapError, build_map_problem, map_grid
from scmdao.maps.plots import write_map_plots
from scmdao.maps.reader import read_map
from scmdao.maps.run import run_map
from scmdao.maps.trim_solve_comp import TrimSolve
from scmdao.performance.breguet import BreguetRange, breguet_range
from scmdao.problem.builder import build_problem
from scmdao.problem.case import Case, CaseError, case_from_dict, load_case
from scmdao.problem.progress import ProgressRecorder
from scmdao.problem.study import performance, run_study
from scmdao.trim.solve import TrimError, TrimResult, trim
from scmdao.trim.trim_comp import Trim


def state_derivative(design, state, control, env=DEFAULT_ENVIRONMENT, opts=DEFAULT_OPTIONS):
    """
    State derivative y' = F(y, u) of a design (numpy floats).

    Parameters
    ----------
    design : Design, Mapping or None
        The vehicle (nominal if None); validated.
    state : array_like
        The 12 states in `STATE_NAMES` order (SI units, angles in rad).
    control : array_like
        The 6 controls in `CONTROL_NAMES` order.
    env : Environment
        Operating environment.
    opts : ModelOptions
        Model options.

    Returns
    -------
    ndarray
        Shape (12,).
    """
    return _state_derivative(vehicle_from_design(design, env, opts), state, control)


__all__ = [
    'DEFAULT_MANEUVER_LIMITS',
    'Maneuver',
    'ManeuverError',
    'ManeuverLimits',
    'ManeuverNLP',
    'ManeuverResult',
    'maneuver',
    'maneuver_nlp',
    'plot_maneuver',
    'result_to_dict',
    'save_result',
    'BREGUET_A0',
    'CONTROLS',
    'CONTROL_INDEX',
    'CONTROL_NAMES',
    'Case',
    'CaseError',
    'Cavity',
    'ControlLimits',
    'DEFAULT_ENVIRONMENT',
    'DEFAULT_LIMITS',
    'DEFAULT_OPTIONS',
    'DESIGN_VARIABLES',
    'Design',
    'Environment',
    'FIXED_PARAMETERS',
    'GeometryMass',
    'BreguetRange',
    'MassProperties',
    'ModelOptions',
    'PLANING_DEPTH_RATIO',
    'ProgressRecorder',
    'STATES',
    'STATE_INDEX',
    'STATE_NAMES',
    'ManeuverMargin',
    'MapDriver',
    'MapError',
    'Trim',
    'TrimError',
    'TrimSolve',
    'build_map_problem',
    'map_grid',
    'read_map',
    'run_map',
    'write_map_plots',
    'TrimResult',
    'Vehicle',
    'breguet_range',
    'build_problem',
    'casadi_functions',
    'cavitation_number',
    'case_from_dict',
    'design_vector',
    'drag_coefficient',
    'explicit',
    'half_length',
    'implicit',
    'load_case',
    'loads',
    'make_design',
    'mass_properties',
    'max_radius',
    'nominal_design',
    'performance',
    'run_study',
    'section_radius',
    'section_radius_rate',
    'state_derivative',
    'trim',
    'vehicle_from_design',
]
