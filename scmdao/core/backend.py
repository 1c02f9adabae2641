"""
One set of math functions for floats, numpy arrays and CasADi symbols.

The physics of scmdao is written once, as plain functions of scalars and of 3-vectors held as
tuples of scalars. Each function below looks at its arguments: if any of them is a CasADi
expression (``SX`` or ``MX``) it uses CasADi's operator, otherwise numpy's. The same equations
therefore feed the numpy evaluation, the trim residuals, the optimal control problem and the
automatic derivatives.
"""

import casadi as ca
import numpy as np

_SYMBOLIC = (ca.SX, ca.MX)


def is_symbolic(*args):
    """
    Return True if any argument is a CasADi symbolic expression.

    Parameters
    ----------
    *args : object
        Values to inspect; tuples and lists are searched one level deep.

    Returns
    -------
    bool
        True when a CasADi ``SX`` or ``MX`` is among the arguments.
    """
    for a in args:
        if isinstance(a, _SYMBOLIC):
            return True
        if isinstance(a, (tuple, list)) and any(isinstance(b, _SYMBOLIC) for b in a):
            return True
    return False


def _unary(np_fun, ca_fun):
    def fun(x):
        return ca_fun(x) if isinstance(x, _SYMBOLIC) else np_fun(x)

    fun.__doc__ = f'Elementwise ``{np_fun.__name__}`` for floats, arrays and CasADi symbols.'
    return fun


sqrt = _unary(np.sqrt, ca.sqrt)
sin = _unary(np.sin, ca.sin)
cos = _unary(np.cos, ca.cos)
tan = _unary(np.tan, ca.tan)
atan = _unary(np.arctan, ca.atan)
asin = _unary(np.arcsin, ca.asin)
exp = _unary(np.exp, ca.exp)
log = _unary(np.log, ca.log)
log1p = _unary(np.log1p, ca.log1p)
fabs = _unary(np.abs, ca.fabs)


def atan2(y, x):
    """
    Four-quadrant arctangent for floats, arrays and CasADi symbols.

    Parameters
    ----------
    y, x : float, ndarray or casadi expression
        Ordinate and abscissa.

    Returns
    -------
    float, ndarray or casadi expression
        The angle in radians.
    """
    return ca.atan2(y, x) if is_symbolic(y, x) else np.arctan2(y, x)


def fmax(a, b):
    """Elementwise maximum for floats, arrays and CasADi symbols."""
    return ca.fmax(a, b) if is_symbolic(a, b) else np.maximum(a, b)


def fmin(a, b):
    """Elementwise minimum for floats, arrays and CasADi symbols."""
    return ca.fmin(a, b) if is_symbolic(a, b) else np.minimum(a, b)


def if_else(cond, a, b):
    """
    Select ``a`` where ``cond`` holds, else ``b``; both branches are evaluated.

    Parameters
    ----------
    cond : bool, ndarray or casadi expression
        The condition.
    a, b : float, ndarray or casadi expression
        Values for true and false.

    Returns
    -------
    float, ndarray or casadi expression
        The selected value.
    """
    if is_symbolic(cond, a, b):
        return ca.if_else(cond, a, b)
    return np.where(cond, a, b)


def softplus(x, width):
    """
    Smooth approximation of ``max(x, 0)``: ``width * log(1 + exp(x / width))``.

    Written as ``max(x, 0) + width * log1p(exp(-|x| / width))``, which is the same function
    without overflow. The error against ``max(x, 0)`` is at most ``width * ln 2`` (at x = 0) and
    decays like ``width * exp(-|x| / width)``.

    Parameters
    ----------
    x : float, ndarray or casadi expression
        Argument.
    width : float
        Smoothing width, in the units of ``x``.

    Returns
    -------
    float, ndarray or casadi expression
        The smoothed positive part.
    """
    return fmax(x, 0.0) + width * log1p(exp(-fabs(x) / width))


def smooth_abs(x, width):
    """
    Smooth absolute value ``sqrt(x**2 + width**2) - width``, exact at 0 and within ``width``.

    Parameters
    ----------
    x : float, ndarray or casadi expression
        Argument.
    width : float
        Smoothing width, in the units of ``x``.

    Returns
    -------
    float, ndarray or casadi expression
        The smoothed absolute value.
    """
    return sqrt(x * x + width * width) - width


def smooth_clip(x, lower, upper, width):
    """
    Smooth clip of ``x`` to ``[lower, upper]`` built from two softplus ramps.

    Parameters
    ----------
    x : float, ndarray or casadi expression
        Argument.
    lower, upper : float or expression
        Limits, ``lower < upper``.
    width : float
        Smoothing width, in the units of ``x``.

    Returns
    -------
    float, ndarray or casadi expression
        A smooth function equal to ``lower`` far below, ``x`` in between and ``upper`` far above.
    """
    return lower + softplus(x - lower, width) - softplus(x - upper, width)


# ----------------------------------------------------------------------------------------------
# 3-vectors as tuples of scalars
# ----------------------------------------------------------------------------------------------


def vec(a, b, c):
    """Return the 3-vector ``(a, b, c)`` as a tuple."""
    return (a, b, c)


def add(*vs):
    """Sum of 3-vectors."""
    return tuple(sum(v[i] for v in vs) for i in range(3))


def sub(a, b):
    """Difference ``a - b`` of 3-vectors."""
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def scale(s, a):
    """Product of a scalar and a 3-vector."""
    return (s * a[0], s * a[1], s * a[2])


def dot(a, b):
    """Dot product of 3-vectors."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    """Cross product ``a x b`` of 3-vectors."""
    return (
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    )


def norm(a):
    """Euclidean norm of a 3-vector."""
    return sqrt(dot(a, a))


def matvec(m, a):
    """Product of a 3x3 matrix (tuple of rows) and a 3-vector."""
    return tuple(dot(row, a) for row in m)


def transpose(m):
    """Transpose of a 3x3 matrix held as a tuple of rows."""
    return tuple(tuple(m[j][i] for j in range(3)) for i in range(3))


def matmul(a, b):
    """Product of two 3x3 matrices held as tuples of rows."""
    bt = transpose(b)
    return tuple(tuple(dot(a[i], bt[j]) for j in range(3)) for i in range(3))
