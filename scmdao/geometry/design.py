"""
The design vector, the fixed nominal data, and the checks that refuse a malformed design.

Names are the ones users see in case files, OpenMDAO variables and recorder databases.
"""

import math
from collections import OrderedDict
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from scmdao.config import registry
from scmdao.core.errors import InputError, InputTypeError, is_number, shown

#: The design vector of the reference (its eq. 23): name -> (symbol, units, description), from
#: `scmdao.config.registry.DESIGN`.
DESIGN_VARIABLES = OrderedDict((q.name, (q.symbol, q.units, q.desc)) for q in registry.DESIGN)

#: Fixed data of the nominal vehicle that is not in the design vector: name -> (units, desc).
FIXED_PARAMETERS = OrderedDict((q.name, (q.units, q.desc)) for q in registry.FIXED)

#: Every design variable and fixed parameter: name -> (units, description), as the OpenMDAO
#: components declare them.
DESIGN_INPUTS = OrderedDict(
    [(n, (u, d)) for n, (_, u, d) in DESIGN_VARIABLES.items()]
    + [(n, (u, d)) for n, (u, d) in FIXED_PARAMETERS.items()]
)

#: The nominal vehicle (SPEC Table I), from the registry's values.
_NOMINAL = {q.name: q.val for q in (*registry.DESIGN, *registry.FIXED)}

#: Nominal vehicle mass (SPEC Table I) used to fit the uniform density of the mass model.
NOMINAL_MASS = 150.0
#: Nominal mass-centre station (SPEC Table I), for comparison only: the model computes it.
NOMINAL_X_CM = 2.31


def nominal_design():
    """
    Return the nominal vehicle of the reference (SPEC Table I).

    Returns
    -------
    OrderedDict
        The eight design variables (``cavitator_diameter``, ``fin_span``, ``fin_root_x``,
        ``radius``, ``length``, ``cone_length``, ``aft_length``, ``speed``) followed by the fixed
        parameters (``nose_radius``, ``aft_radius``, ``fin_chord``), all in SI units.
    """
    return OrderedDict((k, _NOMINAL[k]) for k in (*DESIGN_VARIABLES, *FIXED_PARAMETERS))


def fuselage_length(length, cone_length, aft_length):
    """Length of the cylindrical fuselage, ``L_veh - L_cone - L_aft`` (m; floats or CasADi)."""
    return length - cone_length - aft_length


def afterbody_x(length, aft_length):
    """Station of the afterbody (aft end of the fuselage, radius R_veh), aft of the nose (m)."""
    return length - aft_length


class BodyStations:
    """
    The stations of a body with ``length``, ``cone_length`` and ``aft_length`` attributes.

    The one definition of `fuselage_length` and `afterbody_x` as properties, for a `Design`
    and for a `scmdao.dynamics.vehicle.Vehicle` (whose lengths may be CasADi symbols).
    """

    @property
    def fuselage_length(self):
        """Length of the cylindrical fuselage, ``L_veh - L_cone - L_aft`` (m)."""
        return fuselage_length(self.length, self.cone_length, self.aft_length)

    @property
    def afterbody_x(self):
        """Station of the afterbody (aft end of the fuselage, radius R_veh), aft of the nose (m)."""
        return afterbody_x(self.length, self.aft_length)


@dataclass(frozen=True)
class Design(BodyStations):
    """
    A validated vehicle design, all lengths in m and speed in m/s.

    Attributes
    ----------
    cavitator_diameter, fin_span, fin_root_x, radius, length, cone_length, aft_length, speed : float
        The design vector.
    nose_radius, aft_radius, fin_chord : float
        Fixed data.
    """

    cavitator_diameter: float
    fin_span: float
    fin_root_x: float
    radius: float
    length: float
    cone_length: float
    aft_length: float
    speed: float
    nose_radius: float
    aft_radius: float
    fin_chord: float

    def as_dict(self):
        """Return the design as an ordered mapping name -> value."""
        return OrderedDict((k, getattr(self, k)) for k in (*DESIGN_VARIABLES, *FIXED_PARAMETERS))


def _check_finite_positive(name, value):
    if not is_number(value):  # a numeric string or a bool is not a number here
        raise InputTypeError(
            f'design variable {name!r} = {shown(value)} is not a number; it must be a finite '
            f'number in (0, inf)'
        )
    try:
        v = float(value)
    except (OverflowError, ValueError):
        raise InputError(f'design variable {name!r} = {shown(value)} is not finite') from None
    if not math.isfinite(v):
        raise InputError(f'design variable {name!r} = {v} is not finite; it must be a number > 0')
    if v <= 0.0:
        raise InputError(f'design variable {name!r} = {v} must be > 0 (allowed: (0, inf))')
    return v


def make_design(values=None, **overrides):
    """
    Build and validate a `Design` from a mapping, filling missing entries with the nominal.

    Parameters
    ----------
    values : Mapping or None
        Design values by name (see `nominal_design`). Unknown names are refused.
    **overrides : float
        Further values by name, applied after ``values``.

    Returns
    -------
    Design
        The validated design.

    Raises
    ------
    InputError
        (a ``ValueError``) If a name is unknown, a value is not a finite positive number, or
        the geometry is not realizable: fuselage length <= 0, fin root outside [L_cone,
        L_cone + L_fuselage], nose or aft radius larger than the fuselage radius.
    """
    if values is not None and not isinstance(values, Mapping):
        raise InputTypeError(
            f'design = {shown(values)} must be a mapping of design values (or None: the nominal)'
        )
    merged = dict(nominal_design())
    given = dict(values or {})
    given.update(overrides)
    unknown = sorted(set(given) - set(merged), key=repr)
    if unknown:
        raise InputError(
            f'unknown design variable(s) {shown({k: given[k] for k in unknown})}; '
            f'allowed: {list(merged)}'
        )
    merged.update(given)
    clean = {k: _check_finite_positive(k, v) for k, v in merged.items()}
    d = Design(**clean)
    if d.fuselage_length <= 0.0:
        raise InputError(
            f'fuselage length L_veh - L_cone - L_aft = {d.fuselage_length:.6g} m must be > 0 '
            f'(length={d.length}, cone_length={d.cone_length}, aft_length={d.aft_length})'
        )
    lo, hi = d.cone_length, d.cone_length + d.fuselage_length
    if not lo <= d.fin_root_x <= hi:
        raise InputError(
            f"design variable 'fin_root_x' = {d.fin_root_x} m is outside its allowed range "
            f'[L_cone, L_cone + L_fuselage] = [{lo:.6g}, {hi:.6g}] m'
        )
    for name in ('nose_radius', 'aft_radius'):
        if getattr(d, name) > d.radius:
            raise InputError(
                f'{name!r} = {getattr(d, name)} m must not exceed the fuselage radius '
                f"'radius' = {d.radius} m (allowed: (0, {d.radius}])"
            )
    if d.cavitator_diameter / 2.0 > d.radius:
        raise InputError(
            f"design variable 'cavitator_diameter' = {d.cavitator_diameter} m must not exceed "
            f'the body diameter 2*radius = {2 * d.radius} m'
        )
    return d


def design_or_none(key, value):
    """
    An argument that names a design: None (the nominal), a `Design` or a mapping of values.

    The mapping's values are checked when the design is made (`make_design`).

    Parameters
    ----------
    key : str
        The argument's name, for the message.
    value : object
        The value.

    Returns
    -------
    Design, Mapping or None
        The value.
    """
    if value is None or isinstance(value, (Design, Mapping)):
        return value
    raise InputTypeError(
        f'{key} = {shown(value)} must be a Design, a mapping of design values or None'
    )


def design_vector(design):
    """
    Return the eight design variables of ``design`` as a numpy array in `DESIGN_VARIABLES` order.

    Parameters
    ----------
    design : Design or Mapping
        The design.

    Returns
    -------
    ndarray
        Shape (8,).
    """
    d = design if isinstance(design, Design) else make_design(design)
    return np.array([getattr(d, k) for k in DESIGN_VARIABLES])
