"""
How far a constraint value is outside its bounds, written once.

A constraint entry with value v is feasible when ``lower <= v <= upper``, or ``v == equals``.
`constraint_margin` gives the signed violation of every entry (positive: violated by that much;
zero or negative: feasible, with that margin), `constraint_violation` the worst violation of a
constraint (never negative) and `worst_violation` that of a set of constraints described by
OpenMDAO response metadata (the ``lower``, ``upper``, ``equals``, ``ref`` and ``ref0`` of
``add_constraint``, all unscaled).

A value that is NaN (an output that could not be computed) is violated: its margin is NaN, and
the worst violation of a constraint that holds one is ``inf``, so that ``violation <= tol`` is
False for it. A bound that is None, infinite or at least `NO_BOUND` in magnitude (OpenMDAO's
``INF_BOUND`` is 1e30) is no bound.
"""

import numpy as np

#: Bounds at or beyond this magnitude mean "no bound" (OpenMDAO stores INF_BOUND = 1e30).
NO_BOUND = 1e29


def bound_array(bound, size):
    """
    A bound as a float array of ``size`` entries, NaN where there is none.

    Parameters
    ----------
    bound : float, array_like or None
        A scalar (for every entry) or one value per entry.
    size : int
        Number of entries of the constraint.

    Returns
    -------
    ndarray
        Shape (size,).
    """
    if bound is None:
        return np.full(size, np.nan)
    b = np.broadcast_to(np.asarray(bound, dtype=float).ravel(), (size,)).copy()
    b[~(np.abs(b) < NO_BOUND)] = np.nan
    return b


def constraint_margin(value, lower=None, upper=None, equals=None):
    """
    Signed violation of every entry of a constraint, in the constraint's units.

    Parameters
    ----------
    value : float or array_like
        The constraint's value (flattened).
    lower, upper, equals : float, array_like or None
        Its bounds (scalars apply to every entry); see `bound_array`.

    Returns
    -------
    ndarray
        One entry per value: ``|v - equals|`` where an equality target is set; otherwise
        ``max(lower - v, v - upper)`` over the bounds that are set; ``-inf`` for an entry without
        any bound; NaN where the value is NaN. Positive means violated.
    """
    v = np.asarray(value, dtype=float).ravel()
    size = v.size
    lo, hi, eq = (bound_array(b, size) for b in (lower, upper, equals))
    g = np.full(size, -np.inf)
    has = np.isfinite(lo)
    g[has] = lo[has] - v[has]
    has = np.isfinite(hi)
    g[has] = np.maximum(g[has], v[has] - hi[has])
    has = np.isfinite(eq)
    g[has] = np.abs(v[has] - eq[has])
    g[np.isnan(v)] = np.nan
    return g


def constraint_violation(value, lower=None, upper=None, equals=None, ref=None):
    """
    Worst violation of a constraint, never negative.

    Parameters
    ----------
    value : float or array_like
        The constraint's value.
    lower, upper, equals : float, array_like or None
        Its bounds, as in `constraint_margin`.
    ref : float, array_like or None
        Divide the violation of each entry by ``|ref|`` (None: 1, the physical violation).

    Returns
    -------
    float
        ``max(0, max_i g_i / |ref_i|)`` with ``g`` from `constraint_margin`: 0 when every entry
        holds (and for an empty constraint), ``inf`` when any value is NaN.
    """
    g = constraint_margin(value, lower, upper, equals)
    if g.size == 0:
        return 0.0
    if np.isnan(g).any():
        return float('inf')
    if ref is not None:
        g = g / np.abs(np.broadcast_to(np.asarray(ref, dtype=float).ravel(), g.shape))
    return float(max(0.0, np.max(g)))


def metadata_violation(value, meta, relative=False):
    """
    Worst violation of a constraint described by OpenMDAO response metadata.

    Parameters
    ----------
    value : float or array_like
        The constraint's unscaled value.
    meta : Mapping
        Its metadata: ``lower``, ``upper``, ``equals`` (unscaled, None where not set) and, for
        ``relative``, ``ref`` and ``ref0``.
    relative : bool
        Divide by the constraint's scaling reference ``|ref - ref0|`` (``ref`` None: 1,
        ``ref0`` None: 0), as ``add_constraint(ref=...)`` scales it; default the violation in
        the constraint's units.

    Returns
    -------
    float
        See `constraint_violation`.
    """
    ref = reference_scale(meta, np.asarray(value).size) if relative else None
    return constraint_violation(
        value, meta.get('lower'), meta.get('upper'), meta.get('equals'), ref=ref
    )


def worst_violation(values, metadata, names=None, relative=False):
    """
    The worst violation over a set of constraints.

    Parameters
    ----------
    values : Mapping
        Constraint name -> unscaled value (``driver.get_constraint_values(driver_scaling=False)``).
    metadata : Mapping
        Constraint name -> its metadata (see `metadata_violation`).
    names : iterable of str or None
        The constraints to include (None: every one in ``metadata``).
    relative : bool
        As in `metadata_violation`.

    Returns
    -------
    tuple
        ``(violation, name)``: the largest `metadata_violation` (0.0 when none is violated, inf
        when a value is NaN) and the constraint it belongs to (None when none is violated).
    """
    worst, worst_name = 0.0, None
    for name in metadata if names is None else names:
        v = metadata_violation(values[name], metadata[name], relative=relative)
        if v > worst:
            worst, worst_name = v, name
    return worst, worst_name


def reference_scale(meta, size):
    """
    The scale ``|ref - ref0|`` of a constraint's entries (``ref`` None: 1, ``ref0`` None: 0).

    Parameters
    ----------
    meta : Mapping
        The constraint's metadata (``ref``, ``ref0``), as ``add_constraint`` scales it.
    size : int
        Number of entries.

    Returns
    -------
    ndarray
        Shape (size,).
    """
    ref = 1.0 if meta.get('ref') is None else np.asarray(meta['ref'], dtype=float)
    if meta.get('ref0') is not None:
        ref = ref - np.asarray(meta['ref0'], dtype=float)
    return np.abs(np.broadcast_to(np.asarray(ref, dtype=float).ravel(), (size,)))


class ViolationTable:
    """
    The bounds of a set of constraints stacked once: their violations in one vectorized pass.

    `metadata_violation` per constraint costs a few dozen small numpy calls; a driver's progress
    line needs every constraint's violation at every evaluation, so the table builds the stacked
    bound arrays once and keeps them while the constraint set (the names and their metadata
    objects) and the sizes stay the same. The values are the same as `metadata_violation`'s.

    Parameters
    ----------
    metadata : Mapping
        Constraint name -> metadata (see `metadata_violation`).
    """

    def __init__(self, metadata):
        self.metadata = metadata
        self._key = None

    def _build(self, values):
        names = list(self.metadata)
        sizes = [np.asarray(values[n]).size for n in names]
        key = (tuple(names), tuple(id(self.metadata[n]) for n in names), tuple(sizes))
        if key == self._key:
            return
        self._key, self.names = key, names
        meta = [self.metadata[n] for n in names]
        self._lo = np.concatenate([bound_array(m.get('lower'), s) for m, s in zip(meta, sizes)])
        self._hi = np.concatenate([bound_array(m.get('upper'), s) for m, s in zip(meta, sizes)])
        self._eq = np.concatenate([bound_array(m.get('equals'), s) for m, s in zip(meta, sizes)])
        self._ref = np.concatenate([reference_scale(m, s) for m, s in zip(meta, sizes)])
        self._sizes = np.array(sizes)
        self._starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(int)

    def violations(self, values, relative=False):
        """
        The worst violation of each constraint.

        Parameters
        ----------
        values : Mapping
            Constraint name -> unscaled value.
        relative : bool
            Divide by ``|ref - ref0|`` as in `metadata_violation`.

        Returns
        -------
        dict
            Name -> violation (>= 0; inf where a value is NaN).
        """
        self._build(values)
        if not self.names:
            return {}
        v = np.concatenate([np.asarray(values[n], dtype=float).ravel() for n in self.names])
        g = np.full(v.size, -np.inf)
        with np.errstate(invalid='ignore'):
            g = np.where(np.isfinite(self._lo), self._lo - v, g)
            g = np.where(np.isfinite(self._hi), np.maximum(g, v - self._hi), g)
            g = np.where(np.isfinite(self._eq), np.abs(v - self._eq), g)
        if relative:
            g = g / self._ref
        g = np.where(np.isnan(v), np.inf, g)
        out = np.zeros(len(self.names))
        full = self._sizes > 0
        if full.any():
            worst = np.maximum.reduceat(g, self._starts[full])
            out[full] = np.maximum(worst, 0.0)
        return dict(zip(self.names, out.tolist()))

    def worst(self, values, names=None, relative=False):
        """
        The worst violation over the constraints (or over ``names``) and its constraint.

        Returns
        -------
        tuple
            ``(violation, name)`` as `worst_violation`.
        """
        worst, worst_name = 0.0, None
        for name, v in self.violations(values, relative).items():
            if (names is None or name in names) and v > worst:
                worst, worst_name = v, name
        return worst, worst_name
