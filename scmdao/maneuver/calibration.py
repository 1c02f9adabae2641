"""
Calibration of the two maneuver scalars (SPEC sections 10 and 11; docs/model.md, section 5).

SPEC allows three calibrated scalars in all: the fin wedge angle (on the nominal thrust,
`scmdao.trim.calibration`) and two of the maneuver model, on the maneuver facts of the reference:

- ``max_memory_rotation``, the largest rotation of the body axis over the cavity memory time of
  the afterbody, on the nominal vehicle's 40 deg heading change in 4.99 s (SPEC section 10);
- ``cavitator_angle_max``, the cavitator deflection limit, on the reduced-set optimum's turn,
  1.11 times the nominal time (SPEC section 11): the one maneuver fact that measures how much
  force a fast vehicle with a small cavitator can turn with.

Each is a `brentq` root of the maneuver time with the other held; `calibrate_maneuver` alternates
them until both hold. The A1 design is an input (the optimum of ``cases/a1_reduced.toml``, which
neither scalar changes: its level trim uses neither limit), so nothing is tuned to an optimum's
range or design.
"""

from dataclasses import replace

import numpy as np
from scipy.optimize import brentq

from scmdao.maneuver.limits import DEFAULT_MANEUVER_LIMITS
from scmdao.maneuver.solve import maneuver

#: The reference's nominal 40 deg heading change at 78 m/s (s), SPEC section 10.
NOMINAL_MANEUVER_TIME = 4.99
#: The reference's reduced-set optimum turns in 5.55 s, 1.11 times the nominal (SPEC section 11).
A1_TIME_RATIO = 5.55 / 4.99


def _with(limits, rotation=None, cavitator=None):
    if rotation is not None:
        limits = replace(limits, max_memory_rotation=float(rotation))
    if cavitator is not None:
        limits = replace(limits, controls=replace(limits.controls, cavitator_angle_max=cavitator))
    return limits


def calibrate_memory_rotation(
    limits=DEFAULT_MANEUVER_LIMITS, target=NOMINAL_MANEUVER_TIME, bracket=(0.004, 0.012), xtol=1e-6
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
    return brentq(
        lambda k: maneuver(limits=_with(limits, rotation=k)).time - target, *bracket, xtol=xtol
    )


def calibrate_cavitator_limit(
    a1_design,
    limits=DEFAULT_MANEUVER_LIMITS,
    target_ratio=A1_TIME_RATIO,
    bracket=(np.deg2rad(4.0), np.deg2rad(12.0)),
    xtol=1e-6,
):
    """
    The cavitator deflection limit at which the A1 optimum turns ``target_ratio`` times slower.

    Parameters
    ----------
    a1_design : Mapping
        The optimum of study A1.
    limits : ManeuverLimits
        The other limits.
    target_ratio : float
        T(A1) / T(nominal).
    bracket : tuple
        Search interval (rad).
    xtol : float
        Tolerance on the limit (rad).

    Returns
    -------
    float
        ``cavitator_angle_max`` (rad).
    """

    def err(c):
        lim = _with(limits, cavitator=c)
        return maneuver(a1_design, limits=lim).time / maneuver(limits=lim).time - target_ratio

    return brentq(err, *bracket, xtol=xtol)


def calibrate_maneuver(a1_design, limits=DEFAULT_MANEUVER_LIMITS, rounds=3, tol=1e-5):
    """
    Both maneuver scalars, alternating the two one-dimensional calibrations until they settle.

    Parameters
    ----------
    a1_design : Mapping
        The optimum of study A1.
    limits : ManeuverLimits
        Starting limits.
    rounds : int
        Largest number of alternations.
    tol : float
        Stop when neither scalar moves by more than this (rad).

    Returns
    -------
    tuple
        ``(max_memory_rotation, cavitator_angle_max)`` (rad).
    """
    k, c = limits.max_memory_rotation, limits.controls.cavitator_angle_max
    for _ in range(rounds):
        k_new = calibrate_memory_rotation(_with(limits, rotation=k, cavitator=c))
        c_new = calibrate_cavitator_limit(a1_design, _with(limits, rotation=k_new, cavitator=c))
        done = abs(k_new - k) < tol and abs(c_new - c) < tol
        k, c = k_new, c_new
        if done:
            break
    return k, c
