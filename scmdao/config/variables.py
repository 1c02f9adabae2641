"""
Declare a component's OpenMDAO variables from the registry, as Aviary's ``add_aviary_input`` does.

A component names the quantity; its units, description, shape and default come from its entry
of `scmdao.config.registry`, so that no component writes a unit or a description of its own::

    def setup(self):
        add_registered_input(self, 'speed')
        add_registered_output(self, 'range')

A component may give a default of its own (``val``, then with the shape of ``val``) and extend
the description (``desc`` must begin with the registry's: it may add where the value comes
from); the units are the registry's only. The other keywords pass on to ``add_input`` or
``add_output``. A ``prefix`` names a copy of a quantity (the maneuver's ``level_<name>``: the
study's level trim, see `PREFIXES`).
"""

import numpy as np

from scmdao.config import registry

#: The prefixes a registered name may carry, with what the copy is.
PREFIXES = {'level_': "the study's level trim"}


def registered(name):
    """
    The registry entry of a variable name (a registered name, or one with a `PREFIXES` prefix).

    Parameters
    ----------
    name : str
        The variable's name (not promoted: its last part).

    Returns
    -------
    Quantity
        The entry.

    Raises
    ------
    KeyError
        If neither the name nor the name without a prefix is registered.
    """
    known = registry.by_name(registry.quantities())
    if name in known:
        return known[name]
    for prefix in PREFIXES:
        if name.startswith(prefix) and name[len(prefix) :] in known:
            return known[name[len(prefix) :]]
    raise KeyError(f'{name!r} is not a registered quantity (scmdao.config.registry)')


def _arguments(name, prefix, overrides):
    if prefix and prefix not in PREFIXES:
        raise ValueError(f'prefix {prefix!r} of {name!r} is not one of {list(PREFIXES)}')
    if 'units' in overrides:
        raise ValueError(f"{name!r}: the units of a registered variable are the registry's")
    q = registry.lookup(name)
    desc = overrides.pop('desc', q.desc)
    if not desc.startswith(q.desc):
        raise ValueError(
            f"{name!r}: desc {desc!r} must begin with the registry's description {q.desc!r}"
        )
    if 'val' not in overrides:
        overrides['val'] = np.array(q.val, dtype=float) if isinstance(q.val, tuple) else q.val
        overrides.setdefault('shape', q.shape)
    return prefix + name, dict(units=q.units, desc=desc, **overrides)


def add_registered_input(comp, name, prefix='', **overrides):
    """
    Add an input named after a registered quantity, with the registry's metadata.

    Parameters
    ----------
    comp : om.ExplicitComponent
        The component (in its ``setup``).
    name : str
        The registered name.
    prefix : str
        Name the input ``prefix + name`` (one of `PREFIXES`); default none.
    **overrides
        ``val`` (its shape then is the input's), ``desc`` (beginning with the registry's) and
        any further keyword of ``add_input``; not ``units``.

    Returns
    -------
    dict
        The metadata ``add_input`` returns.
    """
    var, kwargs = _arguments(name, prefix, overrides)
    return comp.add_input(var, **kwargs)


def add_registered_output(comp, name, prefix='', **overrides):
    """
    Add an output named after a registered quantity, with the registry's metadata.

    Parameters
    ----------
    comp : om.ExplicitComponent or om.IndepVarComp
        The component (in its ``setup``, or an IVC being built).
    name : str
        The registered name.
    prefix : str
        Name the output ``prefix + name`` (one of `PREFIXES`); default none.
    **overrides
        ``val`` (its shape then is the output's), ``desc`` (beginning with the registry's) and
        any further keyword of ``add_output``; not ``units``.

    Returns
    -------
    dict
        The metadata ``add_output`` returns.
    """
    var, kwargs = _arguments(name, prefix, overrides)
    return comp.add_output(var, **kwargs)
