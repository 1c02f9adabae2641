"""
The public namespace of scmdao: ``import scmdao.api as sc``.

Physics core (floats and CasADi symbols alike), the standalone trim, the OpenMDAO components,
case files and the problem builder, the studies, and the XDSM of a problem (`xdsm_data`,
`write_xdsm`).

Every function here checks its arguments at its door, before any work, and refuses a wrong type
or value with `InputError` (`InputTypeError` for a type; both are ``ValueError``) naming the
argument and what is allowed: a numeric string (``'90'``) or a bool is not a number. The
functions that check inside themselves (`trim`, `maneuver`, `maneuver_nlp`, `make_design`,
`load_case`, `case_from_dict`, the studies) are the modules' own; the others are the modules'
functions behind `scmdao.core.arguments.checked`.
"""

from scmdao.api_doors import (
    breguet_range,
    build_map_problem,
    build_problem,
    casadi_functions,
    cavitation_number,
    design_vector,
    drag_coefficient,
    explicit,
    half_length,
    implicit,
    loads,
    map_grid,
    mass_properties,
    max_radius,
    performance,
    plot_maneuver,
    read_map,
    result_to_dict,
    run_map,
    run_study,
    save_result,
    section_radius,
    section_radius_rate,
    state_derivative,
    vehicle_from_design,
    write_map_plots,
    write_xdsm,
    xdsm_data,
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
from scmdao.core.errors import InputError, InputTypeError
from scmdao.dynamics.states import (
    CONTROL_INDEX,
    CONTROL_NAMES,
    CONTROLS,
    STATE_INDEX,
    STATE_NAMES,
    STATES,
)
from scmdao.dynamics.vehicle import Vehicle
from scmdao.geometry.design import (
    DESIGN_VARIABLES,
    FIXED_PARAMETERS,
    Design,
    make_design,
    nominal_design,
)
from scmdao.geometry.geometry_comp import GeometryMass
from scmdao.geometry.mass import MassProperties
from scmdao.maneuver.limits import DEFAULT_MANEUVER_LIMITS, ManeuverLimits
from scmdao.maneuver.maneuver_comp import Maneuver
from scmdao.maneuver.result import ManeuverError, ManeuverResult
from scmdao.maneuver.solve import maneuver, maneuver_nlp
from scmdao.maneuver.transcription import ManeuverNLP
from scmdao.maps.driver import MapDriver
from scmdao.maps.margin_comp import ManeuverMargin
from scmdao.maps.model import MapError
from scmdao.performance.breguet import BreguetRange
from scmdao.problem.case import Case, CaseError, case_from_dict, load_case
from scmdao.problem.progress import ProgressRecorder
from scmdao.trim.solve import TrimError, TrimResult, trim
from scmdao.trim.trim_comp import Trim
from scmdao.trim.trim_solve_comp import TrimSolve

__all__ = [
    'InputError',
    'InputTypeError',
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
    'write_xdsm',
    'xdsm_data',
]
