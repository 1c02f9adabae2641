"""
Limits shared by the trims and the maneuver (values and reasons in docs/model.md).

The bottom of the package: every discipline imports its configuration from `scmdao.config`.
"""

import math
from dataclasses import dataclass, fields

import numpy as np


@dataclass(frozen=True)
class ControlLimits:
    """
    Bounds of the six controls.

    Attributes
    ----------
    thrust_max : float
        Largest thrust (N).
    cavitator_angle_max : float
        Largest cavitator deflection magnitude (rad).
    fin_angle_max : float
        Largest fin deflection magnitude (rad).
    """

    #: leaves room for the reference's reduced-set optima (1.45 x the nominal 18.3 kN in level
    #: trim) to turn at n = 2 (+35 %) and maneuver: docs/model.md, section 3.5
    thrust_max: float = 40000.0
    #: 4.5 deg, the angle at which the reference's A2 level trim holds its cavitator (SPEC
    #: section 12); not fitted (docs/model.md 3.5, docs/identification.md 13.5)
    cavitator_angle_max: float = float(np.deg2rad(4.5))
    fin_angle_max: float = np.deg2rad(15.0)

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0.0:
                raise ValueError(f'control limit {f.name!r} = {v!r} must be a finite number > 0')

    def bounds(self):
        """Lower and upper bounds of the control vector, as two arrays of shape (6,)."""
        upper = np.array([self.thrust_max, self.cavitator_angle_max] + [self.fin_angle_max] * 4)
        lower = -upper
        lower[0] = 0.0
        return lower, upper


DEFAULT_LIMITS = ControlLimits()

#: Ratio of the largest allowed planing depth to the fuselage radius, h_p <= 0.3 R_veh (S25):
#: the one value of the trims (`scmdao.trim.constraints`) and the default of the maneuver's
#: `ManeuverLimits.planing_depth_ratio`.
PLANING_DEPTH_RATIO = 0.3
