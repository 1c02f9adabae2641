"""
The registry's reported quantities: outputs of the components that no driver bounds.

Part of `scmdao.config.registry`: the stations of the body, the steady cavity, the trims' further
outputs, the diagnostics of the solves inside the model, and the variables of a map. Each name is
registered once across the registry (`scmdao.config.registry.quantities`).
"""

from scmdao.config.quantity import LEVEL_TRIM, TRIM_SOLVE, TURN_TRIM, Quantity

#: Stations of the body derived from its lengths (geometry outputs; the cavity reads the
#: afterbody's).
STATIONS = (
    Quantity(
        'fuselage_length',
        'm',
        'cylindrical fuselage length L_veh - L_cone - L_aft',
        val=2.72,
        component='geometry',
    ),
    Quantity(
        'afterbody_x',
        'm',
        'afterbody (planing) station L_veh - L_aft',
        val=3.92,
        component='geometry',
    ),
)


def _cavity(name, units, desc, val):
    return Quantity(name, units, desc, val=val, component='cavity')


#: The steady cavity of straight flight at the design speed (cavity outputs besides S22).
CAVITY_OUTPUTS = (
    _cavity('cavitator_drag_coefficient', None, 'C_d(sigma, 0) (S5)', 0.84),
    _cavity('cavity_max_radius', 'm', 'r_max (S8)', 0.2),
    _cavity('cavity_half_length', 'm', 'L_k = V t_max', 2.0),
    _cavity('cavity_radius_fin', 'm', 'cavity radius at the fin station', 0.13),
    _cavity('cavity_radius_afterbody', 'm', 'cavity radius at the afterbody', 0.13),
)

#: Further outputs of the trims (reported, not constrained).
TRIM_OUTPUTS = (
    Quantity(
        'planing_depth',
        'm',
        'afterbody immersion h_p',
        applies=frozenset({LEVEL_TRIM, TURN_TRIM, TRIM_SOLVE}),
        component='trim',
    ),
    Quantity(
        'turn_rate',
        'rad/s',
        'turn rate (g/V) sqrt(n^2 - 1)',
        applies=frozenset({LEVEL_TRIM, TURN_TRIM}),
        component='trim',
    ),
)

#: The diagnostics of the NLPs solved inside the model: the map's trims and the maneuver.
DIAGNOSTICS = (
    Quantity('trim_residual_norm', None, 'norm of the 13 trim residuals', component='trim'),
    Quantity('trim_iterations', None, 'IPOPT iterations of the trim', component='trim'),
    Quantity(
        'maneuver_iterations', None, 'IPOPT iterations of the last solve', component='maneuver'
    ),
    Quantity(
        'maneuver_status',
        None,
        '0: Solve_Succeeded, 1: Solved_To_Acceptable_Level (failures raise)',
        component='maneuver',
    ),
    Quantity('maneuver_solve_time', 's', 'wall time of the last solve', component='maneuver'),
    Quantity(
        'maneuver_min_margin',
        'm',
        'worst path-constraint margin along the maneuver (>= 0)',
        component='maneuver',
    ),
)

#: The variables of a design-space map besides the model's.
MAP_VARIABLES = (
    Quantity(
        'grid_shape',
        None,
        'number of grid values of the two map variables (nx, ny)',
        shape=2,
        component='design',
    ),
    Quantity('max_time', 's', 'limits T_max', val=5.0, component='design'),
    Quantity('maneuver_margin', 's', 'T_max - T_mocp for each limit', component='maneuver_margin'),
)

#: Every reported quantity.
QUANTITIES = (*STATIONS, *CAVITY_OUTPUTS, *TRIM_OUTPUTS, *DIAGNOSTICS, *MAP_VARIABLES)
