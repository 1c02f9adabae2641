"""The operating environment, defined in `scmdao.config.environment` (re-exported here)."""

from scmdao.config.environment import DEFAULT_ENVIRONMENT, GRAVITY, Environment

__all__ = ['DEFAULT_ENVIRONMENT', 'GRAVITY', 'Environment']
