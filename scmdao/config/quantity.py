"""
The metadata of a named quantity (`Quantity`), where it may apply, and helpers on its tables.

The tables themselves are `scmdao.config.registry`'s (and, for the quantities that are only
reported, `scmdao.config.reported`'s). Where a quantity applies (`Quantity.applies`):

``vehicle``
    Once per design in the study model (geometry and cavity outputs).
``level_trim``, ``turn_trim``
    At each flight condition of the study model (outputs of its `Trim` component).
``trim_solve``
    The standalone lowest-thrust trim (`scmdao.trim.solve.trim`): its NLP imposes the entry, the
    map's `TrimSolve` outputs it, and the study starts from it.
``maneuver_path``
    A path constraint of the maneuver optimal control problem.

A quantity has one reference scale per problem that scales it: ``ref`` in the study's driver,
``nlp_ref`` in the standalone trim NLP and ``ocp_ref`` in the maneuver's optimal control NLP
(each falls back to the one before it), and, for a state of the equations of motion,
``equation_ref`` for the residual of its equation in the maneuver's collocation.
"""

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
        ``maneuver``, ``performance``), or ``design`` for an independent variable.
    nlp_ref : float, tuple or None
        Reference magnitude in the standalone trim NLP (a row or an unknown there is
        value / nlp_ref). None: same as ``ref``.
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
    ocp_ref : float, tuple or None
        Reference magnitude in the maneuver's NLP (a decision variable, a path row or an end-trim
        row there is value / ocp_ref). None: same as ``nlp_ref``.
    equation_ref : float, tuple or None
        For a state: reference magnitude of the residual of its equation in the maneuver's
        collocation (in the units of its rate, or N and N m for the momentum equations).
    element_desc : tuple
        What each entry is (default: ``desc``, with ``entry k`` for a vector).
    boundary : str
        What the zero of a configurational constraint is called in the legend of a map.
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
    ocp_ref: float | tuple | None = None
    equation_ref: float | tuple | None = None
    element_desc: tuple = ()
    boundary: str = ''

    def __post_init__(self):
        if not set(self.applies) <= set(CONTEXTS):
            raise ValueError(f'{self.name}: applies {set(self.applies) - set(CONTEXTS)} unknown')
        if not self.elements:
            names = (self.name,) if self.shape == 1 else self._numbered()
            object.__setattr__(self, 'elements', names)
        if len(self.elements) != self.shape:
            raise ValueError(f'{self.name}: {len(self.elements)} elements for shape {self.shape}')
        if not self.element_desc:
            descs = (self.desc,) if self.shape == 1 else self._entries()
            object.__setattr__(self, 'element_desc', descs)
        if len(self.element_desc) != self.shape:
            raise ValueError(
                f'{self.name}: {len(self.element_desc)} descriptions, shape {self.shape}'
            )
        if not self.limit:
            object.__setattr__(self, 'limit', self.name)
        if self.limit_form and self.limit_form not in LIMIT_FORMS:
            raise ValueError(f'{self.name}: limit_form {self.limit_form!r} not in {LIMIT_FORMS}')

    def _numbered(self):
        return tuple(f'{self.name}_{k + 1}' for k in range(self.shape))

    def _entries(self):
        return tuple(f'{self.desc}, entry {k + 1}' for k in range(self.shape))

    @property
    def scale(self):
        """The reference magnitude in the standalone trim NLP (``nlp_ref``, else ``ref``)."""
        return self.ref if self.nlp_ref is None else self.nlp_ref

    @property
    def ocp_scale(self):
        """The reference magnitude in the maneuver's NLP (``ocp_ref``, else `scale`)."""
        return self.scale if self.ocp_ref is None else self.ocp_ref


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
