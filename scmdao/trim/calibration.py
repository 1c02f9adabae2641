"""
Calibration of the one free parameter of the level-flight model (SPEC section 10).

The nominal vehicle at 78 m/s must need 18,317.6 N of thrust in level trim; with a_0 = 1000 m/s
the range 638.7 m then follows from S21 (mass 150 kg comes from the mass model). The
cavitator drag is fixed by S5 with C_do = 0.815, so the only unpublished term that sets the
thrust is the drag of the fins, whose section the reference does not give: the wedge half-angle
epsilon is the calibrated parameter. Nothing else is tuned, and only the nominal vehicle is used.
"""

from dataclasses import replace

from scipy.optimize import brentq

from scmdao.config.environment import DEFAULT_ENVIRONMENT
from scmdao.config.model_options import DEFAULT_OPTIONS
from scmdao.trim.solve import trim

#: The reference's level-trim thrust of the nominal vehicle at 78 m/s (N).
NOMINAL_THRUST = 18317.6
#: The reference's range of the nominal vehicle (m).
NOMINAL_RANGE = 638.7


def calibrate_fin_wedge(
    target_thrust=NOMINAL_THRUST, env=DEFAULT_ENVIRONMENT, opts=DEFAULT_OPTIONS, bracket=(0.02, 0.2)
):
    """
    Solve for the fin wedge half-angle that gives the nominal level-trim thrust.

    Parameters
    ----------
    target_thrust : float
        Thrust to match (N).
    env : Environment
        Operating environment.
    opts : ModelOptions
        Other model options (their wedge angle is replaced).
    bracket : tuple
        Search interval of the half-angle (rad).

    Returns
    -------
    float
        The half-angle (rad).
    """

    def err(eps):
        return trim(None, env=env, opts=replace(opts, fin_wedge_half_angle=eps)).thrust - (
            target_thrust
        )

    return brentq(err, *bracket, xtol=1e-10)
