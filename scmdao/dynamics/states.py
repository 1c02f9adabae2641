"""
State and control vectors: defined once, with names, units and index maps.

Frames: E is inertial with i3 up (gravity -g i3); B is the body frame with b1 along the axis from
tail to nose, b2 to port and b3 up. ``R`` maps body to earth components, a^E = R a^B, with
R = Rz(yaw) Ry(-pitch) Rx(roll): pitch is positive nose-up, yaw positive to port (a left turn
seen from above), roll positive starboard-side down.
"""

from collections import OrderedDict

#: name -> (units, description), in state-vector order.
STATES = OrderedDict(
    [
        ('x', ('m', 'position of the nose along i1 (earth)')),
        ('y', ('m', 'position of the nose along i2 (earth)')),
        ('z', ('m', 'position of the nose along i3 (up) relative to the running depth')),
        ('roll', ('rad', 'roll angle phi')),
        ('pitch', ('rad', 'pitch angle theta, nose up positive')),
        ('yaw', ('rad', 'heading angle psi, positive to port')),
        ('u', ('m/s', 'velocity of the nose along b1 (body)')),
        ('v', ('m/s', 'velocity of the nose along b2 (body)')),
        ('w', ('m/s', 'velocity of the nose along b3 (body)')),
        ('p', ('rad/s', 'angular velocity about b1 (body)')),
        ('q', ('rad/s', 'angular velocity about b2 (body)')),
        ('r', ('rad/s', 'angular velocity about b3 (body)')),
    ]
)

#: name -> (units, description), in control-vector order.
CONTROLS = OrderedDict(
    [
        ('thrust', ('N', 'thrust delta_T along b1, applied on the axis at the tail')),
        ('cavitator_angle', ('rad', 'cavitator deflection delta_N (pitch plane)')),
        ('fin_angle_1', ('rad', 'deflection delta_F1 of fin 1 (top)')),
        ('fin_angle_2', ('rad', 'deflection delta_F2 of fin 2 (starboard)')),
        ('fin_angle_3', ('rad', 'deflection delta_F3 of fin 3 (bottom)')),
        ('fin_angle_4', ('rad', 'deflection delta_F4 of fin 4 (port)')),
    ]
)

STATE_NAMES = tuple(STATES)
CONTROL_NAMES = tuple(CONTROLS)
STATE_INDEX = {n: i for i, n in enumerate(STATE_NAMES)}
CONTROL_INDEX = {n: i for i, n in enumerate(CONTROL_NAMES)}
N_STATES = len(STATE_NAMES)
N_CONTROLS = len(CONTROL_NAMES)

#: Slices of the state vector.
POSITION = slice(0, 3)
ATTITUDE = slice(3, 6)
VELOCITY = slice(6, 9)
RATES = slice(9, 12)
