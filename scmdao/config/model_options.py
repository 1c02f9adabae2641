"""
Modelling options that are not design variables, and the vehicle constants of the model.

The bottom of the package: every discipline imports its configuration from `scmdao.config`.
"""

import math
from dataclasses import dataclass, fields

#: Breguet constant a_0 = I_sp g ln(1 / (1 - r_mp)) (m/s), S21; the reference's nominal figures
#: give 999.97 m/s.
BREGUET_A0 = 1000.0

#: Calibrated fin wedge half-angle (rad); see docs/model.md, "Calibration".
FIN_WEDGE_HALF_ANGLE = 0.09281556


@dataclass(frozen=True)
class ModelOptions:
    """
    Modelling choices that are not design variables (docs/model.md gives their sources).

    Attributes
    ----------
    smooth : bool
        Smooth the wet/dry and contact switches (for gradient-based use) or keep them sharp.
    fin_wedge_half_angle : float
        Half-angle epsilon of the wedge fin section (rad); calibrated on the nominal thrust.
    fin_span_width : float
        Softplus width of the fin wetted-span clip (m).
    fin_face_width : float
        Softplus width of the fin face ventilation switch (rad).
    planing_depth_width : float
        Softplus width of the planing contact switch h_p > 0 (m).
    planing_angle_width : float
        Softplus width of the floor sin(alpha_p) >= 0.
    planing_offset_width : float
        Regularization of |e| near a concentric cavity (m).
    """

    smooth: bool = True
    fin_wedge_half_angle: float = FIN_WEDGE_HALF_ANGLE
    fin_span_width: float = 1.0e-3
    fin_face_width: float = 2.0e-3
    planing_depth_width: float = 2.0e-4
    planing_angle_width: float = 1.0e-3
    planing_offset_width: float = 1.0e-5

    def __post_init__(self):
        for f in fields(self):
            if f.name == 'smooth':
                continue
            v = getattr(self, f.name)
            if not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0.0:
                raise ValueError(f'model option {f.name!r} = {v!r} must be a finite number > 0')


DEFAULT_OPTIONS = ModelOptions()
