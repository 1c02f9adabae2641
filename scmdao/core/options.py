"""The shared option declarations, defined in `scmdao.config.options` (re-exported here)."""

from scmdao.config.options import (
    declare_control_limits,
    declare_environment,
    declare_load_factor,
    declare_model_options,
)

__all__ = [
    'declare_control_limits',
    'declare_environment',
    'declare_load_factor',
    'declare_model_options',
]
