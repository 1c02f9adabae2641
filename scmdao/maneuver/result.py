"""
What a maneuver solve gives: `ManeuverResult`, and the `ManeuverError` of a failed one.

A result holds the minimum time, the histories of the states and controls, the path-constraint
margins, the envelope derivatives dT*/dp = -lam_p and what a warm start needs (the solution and
its multipliers); `scmdao.maneuver.transcription.ManeuverNLP.solve` makes it.
"""

from dataclasses import dataclass, field

import numpy as np


class ManeuverError(RuntimeError):
    """The maneuver NLP failed; the message carries IPOPT's status and the design."""


@dataclass
class ManeuverResult:
    """
    A solved minimum-time maneuver.

    Attributes
    ----------
    success : bool
        IPOPT converged (``Solve_Succeeded`` or ``Solved_To_Acceptable_Level``).
    status : str
        IPOPT's return status.
    time : float
        Final time T (s).
    objective : float
        The NLP objective J = T + (regularization), in s; its design derivatives are
        `sensitivity` (exact, by the envelope theorem). J - T is about 1e-5 s.
    iterations : int
        IPOPT iterations.
    solve_time : float
        Wall time of the solve (s).
    t : ndarray
        Node times (N + 1,) (s).
    states : dict
        State name -> node values (N + 1,), SI units.
    controls : dict
        Control name -> interval values (N,), SI units.
    start_controls, end_controls : dict
        Controls of the initial and final trims.
    margins : dict
        Path-constraint values at the path points (start, interval midpoints, end; times in
        ``path_t``): ``fin_immersion`` (4, N + 2) (>= 0), ``cavity_clearance`` (<= 0),
        ``planing_margin`` (<= 0), ``planing_depth`` (m).
    trim_residual_norm : tuple
        Norms of the initial and final trim residuals.
    sensitivity : dict
        dT*/dp for every NLP parameter (s per SI unit), from -lam_p.
    vector : ndarray
        The NLP solution (for warm starts).
    multipliers : tuple
        ``(lam_x, lam_g)`` of the solution (for warm starts).
    path_t : ndarray
        Times of the path-constraint points (s).
    node_margins : dict
        The same path quantities evaluated at the grid nodes (N + 1).
    parameters : ndarray
        The NLP parameters of the solve (design and heading change).
    path_violation, node_violation : float
        Worst violation (>= 0; 0 when all hold) of the path constraints at the path points
        (where they are imposed) and at the nodes, in the units of `maneuver.path`.
    iterations_total : int
        IPOPT iterations over every start tried.
    limits : dict
        Every documented limit with the extreme value reached and its multiplier
        (`ManeuverNLP.limit_activity`): which limits bind.
    margins_by_row : ndarray
        Values of the path constraints (rows in `scmdao.maneuver.path.path_constraints` order)
        at the path points, physical units.
    """

    success: bool
    status: str
    time: float
    objective: float
    iterations: int
    solve_time: float
    t: np.ndarray
    states: dict
    controls: dict
    start_controls: dict
    end_controls: dict
    margins: dict
    trim_residual_norm: tuple
    sensitivity: dict
    vector: np.ndarray = field(repr=False, default=None)
    multipliers: tuple = field(repr=False, default=None)
    path_t: np.ndarray = field(repr=False, default=None)
    node_margins: dict = field(repr=False, default=None)
    parameters: np.ndarray = field(repr=False, default=None)
    path_violation: float = 0.0
    node_violation: float = 0.0
    iterations_total: int = 0
    margins_by_row: np.ndarray = field(repr=False, default=None)
    limits: dict = field(repr=False, default=None)

    def min_margin(self):
        """Worst path-constraint margin (m; >= 0 when every path constraint holds)."""
        m = self.margins
        return float(
            min(m['fin_immersion'].min(), -m['cavity_clearance'].max(), -m['planing_margin'].max())
        )
