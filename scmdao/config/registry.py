"""
The registry of the model's named quantities, in the spirit of Aviary's variable metadata.

Every design variable, trim unknown, trim residual and constraint is declared here once, with
its units, shape, reference scale, bounds and the places it applies. The components, the study
builder, the case schema, the maps and the maneuver's path constraints read these entries;
nothing else repeats a name, a unit, a scale or a bound.

Where a quantity applies (`Quantity.applies`):

``vehicle``
    Once per design in the study model (geometry and cavity outputs).
``level_trim``, ``turn_trim``
    At each flight condition of the study model (outputs of its `Trim` component).
``trim_solve``
    The standalone lowest-thrust trim (`scmdao.trim.solve.trim`): its NLP imposes the entry, the
    map's `TrimSolve` outputs it, and the study starts from it.
``maneuver_path``
    A path constraint of the maneuver optimal control problem.

A constraint is *configurational* where it applies to the vehicle or the level trim, and
*operational* at the flight conditions of `OPERATIONAL_CONDITIONS` (the turn and the maneuver),
which the first stage of the RandomRestart search leaves out.

Adding a configurational constraint is one `Quantity` in `CONFIGURATIONAL` and its expression
in `scmdao.trim.constraints.EXPRESSIONS` (docs/tutorial.md shows it). The maneuver's own path
constraints are the `MANEUVER_LIMITS` entries, with their expressions in
`scmdao.maneuver.path.EXPRESSIONS` and their bounds from the `ManeuverLimits` field each names
(``limit``, in the form ``limit_form``).
"""

import math
from dataclasses import dataclass, field

VEHICLE = 'vehicle'
LEVEL_TRIM = 'level_trim'
TURN_TRIM = 'turn_trim'
TRIM_SOLVE = 'trim_solve'
MANEUVER_PATH = 'maneuver_path'
#: Every place a quantity may apply.
CONTEXTS = (VEHICLE, LEVEL_TRIM, TURN_TRIM, TRIM_SOLVE, MANEUVER_PATH)
#: The flight conditions of the study model, as (group name, load factor role).
TRIMS = (LEVEL_TRIM, TURN_TRIM)
#: The conditions whose constraints are operational rather than configurational.
OPERATIONAL_CONDITIONS = (TURN_TRIM, 'maneuver')

#: How a limit value L bounds a maneuver path quantity (`Quantity.limit_form`): ``band``,
#: -L <= value <= L; ``square``, value <= L^2 with the reference L^2 (the value is a square).
LIMIT_FORMS = ('band', 'square')


@dataclass(frozen=True)
class Quantity:
    """
    Metadata of one named quantity.

    Attributes
    ----------
    name : str
        The name users see (OpenMDAO variable, case file, recorder).
    units : str or None
        OpenMDAO units (None for a dimensionless value).
    desc : str
        What it is, with its SPEC equation.
    shape : int
        Flat size.
    ref : float or tuple
        Reference magnitude of the study's driver (``ref`` of ``add_design_var`` or
        ``add_constraint``).
    lower, upper : float, tuple or None
        Bounds (physical units); None where open (a control's bounds come from `ControlLimits`).
    equals : float or None
        Value of an equality constraint.
    applies : frozenset
        Where it applies (see the module docstring).
    component : str
        The component of the study model that computes it (``geometry``, ``cavity``, ``trim``,
        ``maneuver``), or ``design`` for an independent variable.
    nlp_ref : float, tuple or None
        Reference magnitude in the CasADi NLPs (the standalone trim and the maneuver): a row or
        an unknown there is value / nlp_ref. None: same as ``ref``.
    elements : tuple
        Names of the entries of a vector quantity (``name_1`` ... by default).
    limit : str
        The documented limit it enforces (a field of `ManeuverLimits`, or its own name).
    val : float or tuple
        Default (for a design variable, the nominal vehicle's value).
    symbol : str
        SPEC symbol.
    nlp_lower, nlp_upper : float, tuple or None
        Bounds in the standalone trim NLP where they differ from the study's.
    limit_form : str
        How the value L of the `ManeuverLimits` field ``limit`` bounds a maneuver quantity
        (`LIMIT_FORMS`); empty where the bounds are ``lower`` and ``upper``.
    """

    name: str
    units: str | None
    desc: str
    shape: int = 1
    ref: float | tuple = 1.0
    lower: float | tuple | None = None
    upper: float | tuple | None = None
    equals: float | None = None
    applies: frozenset = field(default_factory=frozenset)
    component: str = ''
    nlp_ref: float | tuple | None = None
    elements: tuple = ()
    limit: str = ''
    val: float | tuple = 0.0
    symbol: str = ''
    nlp_lower: float | tuple | None = None
    nlp_upper: float | tuple | None = None
    limit_form: str = ''

    def __post_init__(self):
        if not set(self.applies) <= set(CONTEXTS):
            raise ValueError(f'{self.name}: applies {set(self.applies) - set(CONTEXTS)} unknown')
        if not self.elements:
            names = (self.name,) if self.shape == 1 else self._numbered()
            object.__setattr__(self, 'elements', names)
        if len(self.elements) != self.shape:
            raise ValueError(f'{self.name}: {len(self.elements)} elements for shape {self.shape}')
        if not self.limit:
            object.__setattr__(self, 'limit', self.name)
        if self.limit_form and self.limit_form not in LIMIT_FORMS:
            raise ValueError(f'{self.name}: limit_form {self.limit_form!r} not in {LIMIT_FORMS}')

    def _numbered(self):
        return tuple(f'{self.name}_{k + 1}' for k in range(self.shape))

    @property
    def scale(self):
        """The NLP reference magnitude (``nlp_ref``, else ``ref``)."""
        return self.ref if self.nlp_ref is None else self.nlp_ref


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

#: The couplings of the model graph: geometry -> trims and maneuver (mass properties), cavity
#: -> trims and maneuver (cavitation number at the design speed).
MASS_PROPERTIES = (
    Quantity('mass', 'kg', 'vehicle mass m', val=150.0, component='geometry'),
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

_TRIMS = frozenset({LEVEL_TRIM, TURN_TRIM})
_ALL_TRIMS = frozenset({LEVEL_TRIM, TURN_TRIM, TRIM_SOLVE})

#: The 15 trim unknowns, in trim-vector order. The pitch bound differs by use: +-0.5 rad in the
#: study (a driver bound that keeps SLSQP's steps near small pitch, where every trim of the
#: studies lies), +-pi/3 in the standalone trim NLP (a wide box that never binds there).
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
        applies=_ALL_TRIMS,
    ),
    Quantity(
        'body_velocity',
        'm/s',
        'velocity of the nose in body axes (u, v, w)',
        shape=3,
        ref=(100.0, 1.0, 1.0),
        lower=(1.0, -50.0, -50.0),
        upper=(400.0, 50.0, 50.0),
        elements=('u', 'v', 'w'),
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
        applies=_ALL_TRIMS,
    ),
    # control bounds from ControlLimits; the study's thrust stays above 1 kN so that the
    # Breguet range (1 / thrust) stays finite on any driver step
    Quantity('thrust', 'N', 'thrust delta_T', ref=1e4, lower=1000.0, applies=_ALL_TRIMS),
    Quantity(
        'cavitator_angle',
        'rad',
        'cavitator deflection delta_N',
        ref=0.1,
        nlp_ref=1.0,
        applies=_ALL_TRIMS,
    ),
    Quantity(
        'fin_angles',
        'rad',
        'fin deflections delta_F1..delta_F4',
        shape=4,
        ref=0.01,
        nlp_ref=1.0,
        elements=tuple(f'fin_angle_{k}' for k in range(1, 5)),
        applies=_ALL_TRIMS,
    ),
)
#: The trim unknowns that are controls (bounded by `ControlLimits`).
CONTROL_UNKNOWNS = ('thrust', 'cavitator_angle', 'fin_angles')

#: The 13 trim residuals (equality constraints = 0), in residual order.
TRIM_RESIDUALS = tuple(
    Quantity(
        name,
        units,
        desc,
        shape=len(elements),
        ref=ref,
        nlp_ref=nlp_ref,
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

#: The configurational constraints S22, S23, S25: functions of a trim or a maneuver state, with
#: their expressions in `scmdao.trim.constraints.EXPRESSIONS` (same names). A list, read when a
#: model or an NLP is built, so that `register` reaches every reader.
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
        applies=frozenset({VEHICLE, TRIM_SOLVE, MANEUVER_PATH}),
        component='cavity',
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
    _maneuver_limit(
        'sideslip',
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
        applies=_TRIMS,
        component='trim',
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
    Quantity(
        'mass',
        'kg',
        'vehicle mass m',
        ref=150.0,
        applies=frozenset({VEHICLE}),
        component='geometry',
    ),
    Quantity(
        'cone_length_ratio',
        None,
        'L_cone / L_veh',
        ref=1.0,
        lower=0.0,
        upper=1.0,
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
        applies=frozenset({VEHICLE}),
        component='geometry',
    ),
)
#: The design constraints whose bounds a case file gives (``[constraints]`` keys).
CASE_BOUNDED = ('mass', 'cone_length_ratio', 'aft_length_ratio')

#: The maneuver-time constraint (operational; bound and reference are the case's T_max).
MANEUVER_TIME = Quantity(
    'maneuver_time', 's', 'minimum time of the heading change, T_mocp', component='maneuver'
)


def by_name(quantities):
    """The quantities as a dict name -> `Quantity`, in order."""
    return {q.name: q for q in quantities}


def applying(quantities, context):
    """The quantities that apply in a context (one of `CONTEXTS`), in order."""
    return tuple(q for q in quantities if context in q.applies)


def element_names(quantities):
    """The flat element names of quantities, in order."""
    return tuple(e for q in quantities for e in q.elements)


def slices(quantities):
    """Name -> slice of each quantity in the flat vector of the quantities, in order."""
    out, start = {}, 0
    for q in quantities:
        out[q.name] = slice(start, start + q.shape)
        start += q.shape
    return out


def flat(quantities, attribute):
    """An attribute (scalar or per-element tuple) of quantities as one flat list."""
    out = []
    for q in quantities:
        v = getattr(q, attribute)
        out += list(v) if isinstance(v, tuple) else [v] * q.shape
    return out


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
    CONFIGURATIONAL.append(quantity)

    def remove():
        CONFIGURATIONAL[:] = [q for q in CONFIGURATIONAL if q.name != quantity.name]

    return remove
