"""The control limits, defined in `scmdao.config.limits` (re-exported here)."""

from scmdao.config.limits import DEFAULT_LIMITS, ControlLimits

__all__ = ['DEFAULT_LIMITS', 'ControlLimits']
