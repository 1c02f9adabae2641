"""
Calibration of the maneuver model's one fitted scalar (SPEC sections 10-12; docs/model.md 5).

SPEC allows at most three maneuver scalars beside the fin wedge angle (which is calibrated on the
nominal thrust, `scmdao.trim.calibration`). The model uses one:

- ``max_memory_rotation``, the largest rotation of the body axis over the cavity memory time of
  the afterbody, calibrated on the nominal vehicle's 40 deg heading change in 4.9927 s (SPEC
  sections 10 and 12).

The cavitator deflection limit is not fitted: it is 4.5 deg, the angle at which the reference's
A2 level trim holds its cavitator (SPEC section 12, docs/identification.md 13.5). The other four
published turn times are predictions of the model, not data it was fitted to.
"""

from dataclasses import replace

from scipy.optimize import brentq

from scmdao.maneuver.limits import DEFAULT_MANEUVER_LIMITS
from scmdao.maneuver.solve import maneuver

#: The reference's nominal 40 deg heading change at 78 m/s (s), SPEC sections 10 and 12.
NOMINAL_MANEUVER_TIME = 4.9927


def calibrate_memory_rotation(
    limits=DEFAULT_MANEUVER_LIMITS, target=NOMINAL_MANEUVER_TIME, bracket=(0.004, 0.012), xtol=1e-9
):
    """
    The memory-rotation limit at which the nominal vehicle turns 40 deg in ``target`` seconds.

    Parameters
    ----------
    limits : ManeuverLimits
        The other limits.
    target : float
        Nominal maneuver time (s).
    bracket : tuple
        Search interval (rad).
    xtol : float
        Tolerance on the limit (rad).

    Returns
    -------
    float
        ``max_memory_rotation`` (rad).
    """

    def err(k):
        return maneuver(limits=replace(limits, max_memory_rotation=float(k))).time - target

    return brentq(err, *bracket, xtol=xtol)
