"""
State and control vectors: names, units and index maps, laid out from the registry.

The states are `scmdao.config.registry.STATE_QUANTITIES` (position, attitude, body velocity,
body rates) and the controls `registry.CONTROL_QUANTITIES` (thrust, cavitator and fin
deflections), element by element; their units, descriptions and scales are the registry's.

Frames: E is inertial with i3 up (gravity -g i3); B is the body frame with b1 along the axis from
tail to nose, b2 to port and b3 up. ``R`` maps body to earth components, a^E = R a^B, with
R = Rz(yaw) Ry(-pitch) Rx(roll): pitch is positive nose-up, yaw positive to port (a left turn
seen from above), roll positive starboard-side down.
"""

from collections import OrderedDict

from scmdao.config import registry


def _elements(quantities):
    return OrderedDict(
        (e, (q.units, d)) for q in quantities for e, d in zip(q.elements, q.element_desc)
    )


#: name -> (units, description), in state-vector order.
STATES = _elements(registry.STATE_QUANTITIES)
#: name -> (units, description), in control-vector order.
CONTROLS = _elements(registry.CONTROL_QUANTITIES)

STATE_NAMES = tuple(STATES)
CONTROL_NAMES = tuple(CONTROLS)
STATE_INDEX = {n: i for i, n in enumerate(STATE_NAMES)}
CONTROL_INDEX = {n: i for i, n in enumerate(CONTROL_NAMES)}
N_STATES = len(STATE_NAMES)
N_CONTROLS = len(CONTROL_NAMES)

_SLICES = registry.slices(registry.STATE_QUANTITIES)
#: Slices of the state vector.
POSITION = _SLICES[registry.POSITION.name]
ATTITUDE = _SLICES['attitude']
VELOCITY = _SLICES['body_velocity']
RATES = _SLICES['body_rates']
