"""
The configuration of the model, at the bottom of the package.

Environment, model options, limits and the declarations of the options that carry them.

Every discipline imports its configuration from here; nothing here imports from a discipline.
"""

from scmdao.config.environment import DEFAULT_ENVIRONMENT, GRAVITY, Environment
from scmdao.config.limits import DEFAULT_LIMITS, PLANING_DEPTH_RATIO, ControlLimits
from scmdao.config.model_options import (
    BREGUET_A0,
    DEFAULT_OPTIONS,
    FIN_WEDGE_HALF_ANGLE,
    ModelOptions,
)
from scmdao.config.options import (
    declare_control_limits,
    declare_environment,
    declare_load_factor,
    declare_model_options,
)

__all__ = [
    'BREGUET_A0',
    'DEFAULT_ENVIRONMENT',
    'DEFAULT_LIMITS',
    'DEFAULT_OPTIONS',
    'FIN_WEDGE_HALF_ANGLE',
    'GRAVITY',
    'PLANING_DEPTH_RATIO',
    'ControlLimits',
    'Environment',
    'ModelOptions',
    'declare_control_limits',
    'declare_environment',
    'declare_load_factor',
    'declare_model_options',
]
