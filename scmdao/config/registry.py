"""
The registry of the model's named quantities, in the spirit of Aviary's variable metadata.

Every variable of the model's components, every design variable, trim unknown, trim residual,
state, control and constraint is declared here once (`Quantity`, `scmdao.config.quantity`), with
its units, description, shape, reference scales, bounds and the places it applies; the outputs
that are only reported are in `scmdao.config.reported`, part of the registry. The components
declare their variables from it (`scmdao.config.variables.add_registered_input`), and the study
builder, the case schema, the NLPs, the maps and the maneuver's path constraints read its
entries: nothing else repeats a name, a unit, a scale or a bound. Each name is registered once
(`quantities`).

A constraint is *configurational* where it applies to the vehicle or the level trim, and
*operational* at the flight conditions of `OPERATIONAL_CONDITIONS` (the turn and the maneuver),
which the first stage of the RandomRestart search leaves out.

Adding a configurational constraint is one `Quantity` in `CONFIGURATIONAL` and its expression
in `scmdao.trim.constraints.EXPRESSIONS` (docs/tutorial.md shows it). The maneuver's own path
constraints are the `MANEUVER_LIMITS` entries, with their expressions in
`scmdao.maneuver.path.EXPRESSIONS` and their bounds from the `ManeuverLimits` field each names
(``limit``, in the form ``limit_form``).
"""

from scmdao.config import reported
from scmdao.config.motion import (
    CONTROL_QUANTITIES,
    CONTROL_UNKNOWNS,
    POSITION,
    STATE_QUANTITIES,
    TRIM_RESIDUALS,
    TRIM_UNKNOWNS,
)
from scmdao.config.quantity import (
    CONTEXTS,
    LEVEL_TRIM,
    LIMIT_FORMS,
    MANEUVER_PATH,
    OPERATIONAL_CONDITIONS,
    TRIM_SOLVE,
    TRIMS,
    TURN_TRIM,
    VEHICLE,
    Quantity,
    applying,
    by_name,
    element_names,
    flat,
    slices,
)

__all__ = [
    'CAVITATION_NUMBER',
    'CASE_BOUNDED',
    'CONFIGURATIONAL',
    'CONTEXTS',
    'CONTROL_QUANTITIES',
    'CONTROL_UNKNOWNS',
    'COUPLINGS',
    'DESIGN',
    'DESIGN_CONSTRAINTS',
    'FIXED',
    'MANEUVER_LIMITS',
    'MANEUVER_TIME',
    'MASS',
    'MASS_PROPERTIES',
    'POSITION',
    'RANGE',
    'STATE_QUANTITIES',
    'TRIM_OUTPUTS',
    'TRIM_RESIDUALS',
    'TRIM_UNKNOWNS',
    'LEVEL_TRIM',
    'LIMIT_FORMS',
    'MANEUVER_PATH',
    'OPERATIONAL_CONDITIONS',
    'TRIMS',
    'TRIM_SOLVE',
    'TURN_TRIM',
    'VEHICLE',
    'Quantity',
    'applying',
    'by_name',
    'element_names',
    'flat',
    'lookup',
    'quantities',
    'register',
    'slices',
    'trim_constraints',
]


def _design(name, symbol, units, desc, val):
    return Quantity(name, units, desc, val=val, symbol=symbol, component='design')


#: The design vector of the reference (its eq. 23), nominal values of SPEC Table I.
DESIGN = (
    _design('cavitator_diameter', 'd_c', 'm', 'diameter of the disk cavitator at the nose', 0.08),
    _design('fin_span', 'L_fin', 'm', 'span of each of the four fins', 0.2),
    _design(
        'fin_root_x',
        'x_fin',
        'm',
        'station of the fin root (hydrodynamic centre), aft of nose',
        3.87,
    ),
    _design('radius', 'R_veh', 'm', 'radius of the cylindrical fuselage', 0.1),
    _design('length', 'L_veh', 'm', 'overall vehicle length', 4.0),
    _design('cone_length', 'L_cone', 'm', 'length of the nose cone (frustum)', 1.2),
    _design('aft_length', 'L_aft', 'm', 'length of the aft tube', 0.08),
    _design('speed', 'V', 'm/s', 'speed of straight level flight', 78.0),
)
#: Fixed data of the nominal vehicle that is not in the design vector.
FIXED = (
    _design('nose_radius', 'R_nose', 'm', 'radius of the cone at the nose', 0.02),
    _design('aft_radius', 'R_aft', 'm', 'radius of the aft tube', 0.05),
    _design('fin_chord', 'c_fin', 'm', 'chord (width) of each fin', 0.1),
)

#: The vehicle mass: a coupling (geometry -> trims, range and maneuver) and, bounded by a case
#: file, a design constraint.
MASS = Quantity(
    'mass',
    'kg',
    'vehicle mass m',
    val=150.0,
    ref=150.0,
    applies=frozenset({VEHICLE}),
    component='geometry',
)
#: The couplings of the model graph: geometry -> trims and maneuver (mass properties), cavity
#: -> trims and maneuver (cavitation number at the design speed).
MASS_PROPERTIES = (
    MASS,
    Quantity('x_cm', 'm', 'mass-centre station aft of the nose', val=2.3, component='geometry'),
    Quantity(
        'inertia_axial',
        'kg*m**2',
        'moment of inertia about the vehicle axis',
        val=0.7,
        component='geometry',
    ),
    Quantity(
        'inertia_transverse',
        'kg*m**2',
        'moment of inertia about a transverse axis through the nose',
        val=937.0,
        component='geometry',
    ),
)
CAVITATION_NUMBER = Quantity(
    'cavitation_number', None, 'sigma at the design speed (S4)', val=0.03, component='cavity'
)
#: Every coupling variable, by the component that computes it.
COUPLINGS = (*MASS_PROPERTIES, CAVITATION_NUMBER)

#: The configurational constraints S22, S23, S25: functions of a trim or a maneuver state, with
#: their expressions in `scmdao.trim.constraints.EXPRESSIONS` (same names). A list, read when a
#: model, an NLP or a map is built or read, so that `register` reaches every reader.
CONFIGURATIONAL = [
    Quantity(
        'fin_immersion',
        'm',
        'span of each fin outside the cavity, >= 0 (S23)',
        shape=4,
        lower=0.0,
        ref=0.1,
        nlp_ref=0.01,
        applies=frozenset({LEVEL_TRIM, TURN_TRIM, TRIM_SOLVE, MANEUVER_PATH}),
        component='trim',
        boundary='S23: fin immersion = 0',
    ),
    # the cavity radius does not depend on the attitude: in the study it is constrained once,
    # at the design speed (the cavity component); the trim NLP and the maneuver evaluate it at
    # the state's speed
    Quantity(
        'cavity_clearance',
        'm',
        'R_veh - r_c at the afterbody, <= 0 (S22)',
        upper=0.0,
        ref=0.01,
        val=-0.03,
        applies=frozenset({VEHICLE, TRIM_SOLVE, MANEUVER_PATH}),
        component='cavity',
        boundary='S22: R_veh = r_c at the afterbody',
    ),
    Quantity(
        'planing_margin',
        'm',
        'h_p - 0.3 R_veh at the afterbody, <= 0 (S25)',
        upper=0.0,
        ref=0.01,
        applies=frozenset({LEVEL_TRIM, TURN_TRIM, TRIM_SOLVE, MANEUVER_PATH}),
        component='trim',
        limit='planing_depth_ratio',
        boundary='S25: h_p = 0.3 R_veh',
    ),
]


def _maneuver_limit(name, units, desc, limit, limit_form, ref=1.0):
    return Quantity(
        name,
        units,
        desc,
        ref=ref,
        applies=frozenset({MANEUVER_PATH}),
        component='maneuver',
        limit=limit,
        limit_form=limit_form,
    )


#: The maneuver's own path constraints (SPEC section 7), after the configurational ones on the
#: path, with their expressions in `scmdao.maneuver.path.EXPRESSIONS` (same names) and their
#: bounds from the `ManeuverLimits` field ``limit``.
MANEUVER_LIMITS = (
    _maneuver_limit(
        'incidence',
        'rad',
        'body incidence at the nose, atan(w / u)',
        'max_incidence',
        'band',
        ref=0.01,
    ),
    # an angle, not the trim residual `sideslip` (a velocity)
    _maneuver_limit(
        'sideslip_angle',
        'rad',
        'body sideslip at the nose, atan(v / u)',
        'max_incidence',
        'band',
        ref=0.01,
    ),
    _maneuver_limit(
        'speed_change', None, 'relative speed change |v| / V - 1', 'speed_band', 'band', ref=0.01
    ),
    _maneuver_limit(
        'memory_rotation_squared',
        'rad**2',
        'square of the rotation of the body axis over the memory time of the afterbody '
        'section, (q^2 + r^2) (x_a / |v|)^2',
        'max_memory_rotation',
        'square',
    ),
)

#: Constraints on the design alone (geometry outputs). ``fin_root_margin`` is configurational
#: (imposed when the fin station or a length is free); the others are bounded by the case file,
#: under the case key of their name.
DESIGN_CONSTRAINTS = (
    Quantity(
        'fin_root_margin',
        'm',
        'x_fin - L_cone and L_cone + L_fuselage - x_fin, both >= 0',
        shape=2,
        lower=0.0,
        ref=1.0,
        applies=frozenset({VEHICLE}),
        component='geometry',
    ),
    MASS,
    Quantity(
        'cone_length_ratio',
        None,
        'L_cone / L_veh',
        ref=1.0,
        lower=0.0,
        upper=1.0,
        val=0.3,
        applies=frozenset({VEHICLE}),
        component='geometry',
    ),
    Quantity(
        'aft_length_ratio',
        None,
        'L_aft / L_veh',
        ref=1.0,
        lower=0.0,
        upper=1.0,
        val=0.02,
        applies=frozenset({VEHICLE}),
        component='geometry',
    ),
)
#: The design constraints whose bounds a case file gives (``[constraints]`` keys).
CASE_BOUNDED = ('mass', 'cone_length_ratio', 'aft_length_ratio')

#: The maneuver-time constraint (operational; bound and reference are the case's T_max; the
#: maneuver's NLP minimizes T / ``ocp_ref``).
MANEUVER_TIME = Quantity(
    'maneuver_time',
    's',
    'minimum time of the heading change, T_mocp',
    val=5.0,
    ocp_ref=10.0,
    component='maneuver',
)

#: The objective: the Breguet range of straight level flight.
RANGE = Quantity('range', 'm', 'Breguet range D (S21)', val=638.7, component='performance')

#: Further outputs of the trims (reported, not constrained).
TRIM_OUTPUTS = reported.TRIM_OUTPUTS


def quantities():
    """
    Every registered quantity, each name once, in table order.

    Returns
    -------
    tuple of Quantity
        The design, the couplings, the states and controls, the trims, the constraints (with
        those `register` added), the maneuver, the range and the reported quantities.

    Raises
    ------
    ValueError
        If two different entries share a name (a table may list the same entry twice).
    """
    tables = (
        DESIGN,
        FIXED,
        COUPLINGS,
        STATE_QUANTITIES,
        CONTROL_QUANTITIES,
        TRIM_RESIDUALS,
        CONFIGURATIONAL,
        MANEUVER_LIMITS,
        DESIGN_CONSTRAINTS,
        (MANEUVER_TIME, RANGE),
        reported.QUANTITIES,
    )
    out = {}
    for q in (q for table in tables for q in table):
        if out.setdefault(q.name, q) is not q:
            raise ValueError(f'{q.name!r} is registered twice: {out[q.name]} and {q}')
    return tuple(out.values())


def lookup(name):
    """
    The registered quantity of a name.

    Parameters
    ----------
    name : str
        Its name.

    Returns
    -------
    Quantity
        The entry.

    Raises
    ------
    KeyError
        If no quantity of that name is registered.
    """
    found = by_name(quantities())
    if name not in found:
        raise KeyError(f'{name!r} is not a registered quantity (scmdao.config.registry)')
    return found[name]


def trim_constraints(group):
    """The configurational constraints that a study's trim group imposes."""
    return applying(CONFIGURATIONAL, group)


def register(quantity):
    """
    Add a configurational constraint to the registry at run time.

    A constraint of the package is an entry of `CONFIGURATIONAL` in this file; a script or a
    notebook adds one with `scmdao.trim.constraints.add_constraint`, which calls this.

    Parameters
    ----------
    quantity : Quantity
        The constraint.

    Returns
    -------
    callable
        Removes the entry again.
    """
    if quantity.name in by_name(CONFIGURATIONAL):
        raise ValueError(f'a configurational constraint {quantity.name!r} exists already')
    if quantity.name in by_name(MANEUVER_LIMITS):
        raise ValueError(f'{quantity.name!r} is a path limit of the maneuver already')
    if quantity.name in by_name(quantities()):
        raise ValueError(f'{quantity.name!r} is a registered quantity already')
    CONFIGURATIONAL.append(quantity)

    def remove():
        CONFIGURATIONAL[:] = [q for q in CONFIGURATIONAL if q.name != quantity.name]

    return remove
