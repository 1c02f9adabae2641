"""
Checks of a public function's arguments at its door: types and values, or `InputError`.

Each check names the argument, shows its value (shortened, `scmdao.core.errors.shown`) and says
what is allowed. Numbers are Python or numpy real scalars: a bool is not a number here, and
neither is a numeric string (``'90'``). The physics functions take CasADi expressions as well,
and numpy arrays; `quantity` checks those by type only where their values are symbolic.
"""

import functools
import inspect

import casadi as ca
import numpy as np

from scmdao.core.errors import InputError, InputTypeError, is_number, number, shown

_SYMBOLIC = (ca.SX, ca.MX)


def boolean(key, value):
    """A bool (Python or numpy), else `InputTypeError`."""
    if not isinstance(value, (bool, np.bool_)):
        raise InputTypeError(f'{key} = {shown(value)} must be True or False')
    return bool(value)


def instance(key, value, cls, optional=False):
    """``value`` if it is an instance of ``cls`` (or None when ``optional``), else refused."""
    if value is None and optional:
        return None
    if not isinstance(value, cls):
        names = cls.__name__ if isinstance(cls, type) else ' or '.join(c.__name__ for c in cls)
        more = ' or None' if optional else ''
        raise InputTypeError(f'{key} = {shown(value)} must be an instance of {names}{more}')
    return value


def optional_number(key, value, **kwargs):
    """None, or `scmdao.core.errors.number` of the value."""
    return None if value is None else number(key, value, **kwargs)


def vector(key, value, size=None, optional=False):
    """
    A sequence or array of finite real numbers (no strings, no bools), as a float array.

    Parameters
    ----------
    key : str
        The argument's name.
    value : object
        The value.
    size : int or None
        The number of entries required.
    optional : bool
        None is allowed (and returned).

    Returns
    -------
    ndarray or None
        Shape (size,).
    """
    if value is None and optional:
        return None
    what = f'{size} finite numbers' if size else 'finite numbers'
    if isinstance(value, np.ndarray) and value.dtype.kind in 'iuf':
        out = value.astype(float).ravel()
    elif isinstance(value, (list, tuple)) and all(is_number(v) for v in value):
        out = np.array(value, dtype=float)
    else:
        raise InputTypeError(f'{key} = {shown(value)} must be a sequence of {what}')
    if size is not None and out.size != size:
        raise InputError(f'{key} has {out.size} entries; allowed: {what}')
    if not np.all(np.isfinite(out)):
        raise InputError(f'{key} = {shown(value)} must hold {what}')
    return out


def quantity(key, value, positive=False):
    """
    A physical quantity of the core: a finite number, a numpy array of them, or CasADi symbols.

    Numbers and arrays are checked by value (finite, and > 0 with ``positive``); CasADi SX and MX
    expressions by type only; a CasADi DM by its values.

    Returns
    -------
    object
        The value as given (a number as a float).
    """
    if isinstance(value, _SYMBOLIC):
        return value
    if isinstance(value, ca.DM):
        values = np.asarray(value.full(), dtype=float)
    elif isinstance(value, np.ndarray):
        if value.dtype.kind not in 'iuf':
            raise InputTypeError(f'{key} = {shown(value)} must be an array of numbers')
        values = value.astype(float)
    elif is_number(value):
        return number(key, value, positive=positive)
    else:
        raise InputTypeError(
            f'{key} = {shown(value)} must be a number, a numpy array or a CasADi expression'
        )
    if not np.all(np.isfinite(values)) or (positive and not np.all(values > 0.0)):
        more = ' > 0' if positive else ''
        raise InputError(f'{key} = {shown(value)} must hold finite numbers{more}')
    return value


def signal_vector(key, value, size):
    """A state or control of the physics core: `vector`, or CasADi symbols of that size."""
    if isinstance(value, _SYMBOLIC):
        if value.numel() != size:
            raise InputError(f'{key} has {value.numel()} entries; allowed: {size}')
        return value
    if isinstance(value, (list, tuple)) and any(isinstance(v, _SYMBOLIC) for v in value):
        if len(value) != size or not all(isinstance(v, (*_SYMBOLIC, float, int)) for v in value):
            raise InputError(f'{key} must hold {size} numbers or CasADi expressions')
        return value
    return vector(key, value, size)


def consistent(*names):
    """
    A `checked` ``together`` check: the named quantities can be combined in one expression.

    Numpy arrays and CasADi values are not mixed in one call, arrays must broadcast together,
    and CasADi values must be scalars or all of one shape.
    """

    def check(arguments):
        values = [arguments[n] for n in names]
        arrays = [v for v in values if isinstance(v, np.ndarray) and v.ndim > 0]
        symbolic = [v for v in values if isinstance(v, (*_SYMBOLIC, ca.DM))]
        where = ', '.join(names)
        if arrays and symbolic:
            raise InputError(
                f'{where}: numpy arrays and CasADi values in one call; allowed: one kind'
            )
        try:
            np.broadcast_shapes(*(v.shape for v in arrays))
        except ValueError:
            raise InputError(
                f'{where}: arrays of shapes {[v.shape for v in arrays]} do not broadcast together'
            ) from None
        shapes = {v.shape for v in symbolic if v.numel() != 1}
        if len(shapes) > 1:
            raise InputError(f'{where}: CasADi values of shapes {sorted(shapes)}; allowed: one')

    return check


def checked(function, together=None, **checks):
    """
    ``function`` behind a door: each named argument is checked before the function runs.

    Parameters
    ----------
    function : callable
        The function.
    together : callable or None
        ``together(arguments)`` (name -> value, after the checks of each): a check of the
        arguments together, raising `InputError`.
    **checks : callable
        Argument name -> ``check(key, value)``, returning the value to pass on.

    Returns
    -------
    callable
        The checked function (its name, signature and docstring are ``function``'s); a call
        with arguments the signature does not take raises `InputTypeError`.
    """
    signature = inspect.signature(function)
    unknown = set(checks) - set(signature.parameters)
    assert not unknown, unknown

    @functools.wraps(function)
    def door(*args, **kwargs):
        try:
            bound = signature.bind(*args, **kwargs)
        except TypeError as err:
            raise InputTypeError(f'{function.__name__}(): {err}') from None
        bound.apply_defaults()
        for name, check in checks.items():
            bound.arguments[name] = check(name, bound.arguments[name])
        if together is not None:
            together(bound.arguments)
        return function(*bound.args, **bound.kwargs)

    return door
