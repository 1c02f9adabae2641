"""
The expressions of the configurational constraints (SPEC S22, S23, S25), written once.

Each expression takes the vehicle, the loads of one state (`scmdao.dynamics.loads.loads`) and the
limits in force (None in a trim, where the values of `scmdao.config.limits` hold, or the
maneuver's `ManeuverLimits`), and returns a float or CasADi expression, or a sequence of them for
a vector quantity. The metadata of each (units, shape, bounds, scales, where it applies) is its
entry of `scmdao.config.registry.CONFIGURATIONAL`; the trim component, the standalone trim NLP,
the map's trim and the maneuver's path constraints evaluate whatever the registry lists.
"""

from scmdao.config import registry
from scmdao.config.limits import PLANING_DEPTH_RATIO
from scmdao.dynamics.loads import loads
from scmdao.trim.residuals import trim_control, trim_state


def _fin_immersion(vehicle, ld, limits):
    return ld['fin_immersion']


def _cavity_clearance(vehicle, ld, limits):
    return ld['cavity_clearance']


def _planing_margin(vehicle, ld, limits):
    ratio = PLANING_DEPTH_RATIO if limits is None else limits.planing_depth_ratio
    return ld['planing_depth'] - ratio * vehicle.radius


#: name -> expression(vehicle, loads, limits), for every entry of `registry.CONFIGURATIONAL`.
EXPRESSIONS = {
    'fin_immersion': _fin_immersion,
    'cavity_clearance': _cavity_clearance,
    'planing_margin': _planing_margin,
}


def add_constraint(quantity, expression):
    """
    Add a configurational constraint at run time: its registry entry and its expression.

    In the package a constraint is an entry of `registry.CONFIGURATIONAL` and a function in
    `EXPRESSIONS`; this does both for a script or a notebook (docs/tutorial.md, section 7).
    Models and NLPs built afterwards impose it where ``quantity.applies`` says.

    Parameters
    ----------
    quantity : Quantity
        The registry entry.
    expression : callable
        ``expression(vehicle, loads, limits)``, see the module docstring.

    Returns
    -------
    callable
        Removes the constraint again.
    """
    unregister = registry.register(quantity)
    EXPRESSIONS[quantity.name] = expression

    def remove():
        unregister()
        EXPRESSIONS.pop(quantity.name, None)

    return remove


def as_list(value, shape):
    """A constraint value as a list of ``shape`` entries."""
    return list(value) if shape > 1 else [value]


def constraint_values(vehicle, ld, context, limits=None):
    """
    The values of the configurational constraints that apply in a context.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    ld : dict
        Its loads at the state.
    context : str or None
        One of `registry.CONTEXTS`; None for every configurational constraint.
    limits : ManeuverLimits or None
        The limits in force (None: those of `scmdao.config.limits`).

    Returns
    -------
    dict
        name -> value (a list for a vector quantity), in registry order.
    """
    out = {}
    quantities = registry.CONFIGURATIONAL
    for q in quantities if context is None else registry.applying(quantities, context):
        value = EXPRESSIONS[q.name](vehicle, ld, limits)
        out[q.name] = as_list(value, q.shape) if q.shape > 1 else value
    return out


def configuration_constraints(vehicle, unknowns, context=registry.TRIM_SOLVE):
    """
    Configurational quantities of a trim, as a dict of expressions.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    unknowns : sequence
        The 15 trim unknowns.
    context : str or None
        Where (default the standalone trim); None for every configurational constraint.

    Returns
    -------
    dict
        The constraints of the registry that apply there (``fin_immersion``, 4 values, must be
        >= 0, S23; ``cavity_clearance`` R_veh - r_c at the afterbody, <= 0, S22;
        ``planing_margin`` h_p - 0.3 R_veh, <= 0, S25), and ``planing_depth`` h_p (m).
    """
    ld = loads(vehicle, trim_state(unknowns), trim_control(unknowns))
    out = constraint_values(vehicle, ld, context)
    out['planing_depth'] = ld['planing_depth']
    return out
