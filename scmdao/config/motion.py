"""
The registry's quantities of the equations of motion: the states, the controls and the trim.

Part of `scmdao.config.registry` (which re-exports every table here): the position of the nose,
the 15 trim unknowns (the other nine states and the six controls), and the 13 trim residuals.
`scmdao.dynamics.states` lays out the state and control vectors from them and
`scmdao.maneuver.scaling` the maneuver's decision vector.
"""

import math

from scmdao.config.quantity import LEVEL_TRIM, TRIM_SOLVE, TURN_TRIM, Quantity

_ALL_TRIMS = frozenset({LEVEL_TRIM, TURN_TRIM, TRIM_SOLVE})

#: The position of the nose, the first three states of the equations of motion (no trim
#: unknown: a steady state holds anywhere).
POSITION = Quantity(
    'position',
    'm',
    'position of the nose in earth axes (x, y, z)',
    shape=3,
    elements=('x', 'y', 'z'),
    element_desc=(
        'position of the nose along i1 (earth)',
        'position of the nose along i2 (earth)',
        'position of the nose along i3 (up) relative to the running depth',
    ),
    ocp_ref=(100.0, 100.0, 1.0),
    equation_ref=100.0,
)

#: The 15 trim unknowns, in trim-vector order: the last nine states of the equations of motion,
#: then the six controls. The pitch bound differs by use: +-0.5 rad in the study (a driver
#: bound that keeps SLSQP's steps near small pitch, where every trim of the studies lies),
#: +-pi/3 in the standalone trim NLP (a wide box that never binds there).
TRIM_UNKNOWNS = (
    Quantity(
        'attitude',
        'rad',
        'roll, pitch (nose up), yaw',
        shape=3,
        ref=(1.0, 0.01, 1.0),
        nlp_ref=(1.0, 1.0, 1.0),
        lower=(-math.pi / 2, -0.5, -math.pi),
        upper=(math.pi / 2, 0.5, math.pi),
        nlp_lower=(-math.pi / 2, -math.pi / 3, -math.pi),
        nlp_upper=(math.pi / 2, math.pi / 3, math.pi),
        elements=('roll', 'pitch', 'yaw'),
        element_desc=(
            'roll angle phi',
            'pitch angle theta, nose up positive',
            'heading angle psi, positive to port',
        ),
        equation_ref=1.0,
        applies=_ALL_TRIMS,
    ),
    Quantity(
        'body_velocity',
        'm/s',
        'velocity of the nose in body axes (u, v, w)',
        shape=3,
        ref=(100.0, 1.0, 1.0),
        ocp_ref=(100.0, 10.0, 10.0),
        lower=(1.0, -50.0, -50.0),
        upper=(400.0, 50.0, 50.0),
        elements=('u', 'v', 'w'),
        element_desc=tuple(f'velocity of the nose along b{k} (body)' for k in (1, 2, 3)),
        equation_ref=1e3,
        applies=_ALL_TRIMS,
    ),
    Quantity(
        'body_rates',
        'rad/s',
        'angular velocity in body axes (p, q, r)',
        shape=3,
        ref=0.1,
        nlp_ref=1.0,
        lower=-5.0,
        upper=5.0,
        elements=('p', 'q', 'r'),
        element_desc=tuple(f'angular velocity about b{k} (body)' for k in (1, 2, 3)),
        equation_ref=1e3,
        applies=_ALL_TRIMS,
    ),
    # control bounds from ControlLimits; the study's thrust stays above 1 kN so that the
    # Breguet range (1 / thrust) stays finite on any driver step
    Quantity(
        'thrust',
        'N',
        'thrust delta_T along b1, applied on the axis at the tail',
        ref=1e4,
        lower=1000.0,
        applies=_ALL_TRIMS,
    ),
    Quantity(
        'cavitator_angle',
        'rad',
        'cavitator deflection delta_N (pitch plane)',
        ref=0.1,
        nlp_ref=1.0,
        ocp_ref=0.1,
        applies=_ALL_TRIMS,
    ),
    Quantity(
        'fin_angles',
        'rad',
        'fin deflections delta_F1..delta_F4',
        shape=4,
        ref=0.01,
        nlp_ref=1.0,
        ocp_ref=0.1,
        elements=tuple(f'fin_angle_{k}' for k in range(1, 5)),
        element_desc=tuple(
            f'deflection delta_F{k} of fin {k} ({side})'
            for k, side in enumerate(('top', 'starboard', 'bottom', 'port'), start=1)
        ),
        applies=_ALL_TRIMS,
    ),
)
#: The trim unknowns that are controls (bounded by `ControlLimits`).
CONTROL_UNKNOWNS = ('thrust', 'cavitator_angle', 'fin_angles')
#: The 12 states of the equations of motion, in state-vector order (`scmdao.dynamics.states`).
STATE_QUANTITIES = (POSITION, *(q for q in TRIM_UNKNOWNS if q.name not in CONTROL_UNKNOWNS))
#: The 6 controls, in control-vector order.
CONTROL_QUANTITIES = tuple(q for q in TRIM_UNKNOWNS if q.name in CONTROL_UNKNOWNS)

#: The 13 trim residuals (equality constraints = 0), in residual order. The maneuver's end trims
#: scale them as the study does (``ocp_ref`` = ``ref``).
TRIM_RESIDUALS = tuple(
    Quantity(
        name,
        units,
        desc,
        shape=len(elements),
        ref=ref,
        nlp_ref=nlp_ref,
        ocp_ref=ref,
        equals=0.0,
        elements=elements,
        applies=_ALL_TRIMS,
        component='trim',
    )
    for name, units, desc, ref, nlp_ref, elements in (
        (
            'force_residual',
            'N',
            'resultant force in body axes (S1a, steady)',
            1e3,
            1e3,
            ('force_x', 'force_y', 'force_z'),
        ),
        (
            'moment_residual',
            'N*m',
            'resultant moment about the nose in body axes (S1b, steady)',
            1e3,
            1e3,
            ('moment_x', 'moment_y', 'moment_z'),
        ),
        (
            'velocity_residual',
            'm/s',
            'v^B - R^T v^E (desired)',
            10.0,
            100.0,
            ('velocity_x', 'velocity_y', 'velocity_z'),
        ),
        (
            'rate_residual',
            'rad/s',
            'w^B - R^T w^E (desired)',
            0.1,
            1.0,
            ('rate_x', 'rate_y', 'rate_z'),
        ),
        ('sideslip', 'm/s', 'body lateral velocity v . b2', 10.0, 100.0, ('sideslip',)),
    )
)
