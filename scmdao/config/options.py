"""Declarations of the options shared by the scmdao components and groups."""

from scmdao.config.environment import DEFAULT_ENVIRONMENT, Environment
from scmdao.config.limits import DEFAULT_LIMITS, ControlLimits
from scmdao.config.model_options import DEFAULT_OPTIONS, ModelOptions


def declare_environment(options):
    """Declare the ``environment`` option (an `Environment`, not recorded)."""
    options.declare(
        'environment',
        types=Environment,
        default=DEFAULT_ENVIRONMENT,
        desc='depth, pressures and water properties',
        recordable=False,
    )


def declare_model_options(options):
    """Declare the ``model_options`` option (`ModelOptions`, not recorded)."""
    options.declare(
        'model_options',
        types=ModelOptions,
        default=DEFAULT_OPTIONS,
        desc='modelling options (smoothing, fin wedge angle)',
        recordable=False,
    )


def declare_load_factor(options):
    """Declare the ``load_factor`` option: n of a level turn, 1 for straight level flight."""
    options.declare(
        'load_factor',
        types=(int, float),
        default=1.0,
        lower=1.0,
        desc='load factor n of the level turn; 1 for straight level flight',
    )


def declare_control_limits(options):
    """Declare the ``limits`` option (`ControlLimits` of a trim, not recorded)."""
    options.declare(
        'limits',
        types=ControlLimits,
        default=DEFAULT_LIMITS,
        desc='control bounds of the trim',
        recordable=False,
    )
