"""
Scaling of the maneuver NLP and the layout of its decision vector.

The decision vector x of the transcription holds, in this order, the states at the N + 1 nodes
(node after node), the controls of the N intervals (interval after interval), the controls of
the start trim and of the end trim, and the final time T. Each entry is its physical value
divided by the reference scale of its quantity (the registry's ``ocp_ref``), so that the
entries IPOPT sees are of order one. `DecisionLayout` is that layout: where each block sits in x,
and the scaled pack and the physical unpack of x, on arrays or CasADi symbols alike.
"""

from dataclasses import dataclass

import casadi as ca
import numpy as np

from scmdao.config import registry
from scmdao.dynamics.states import (
    CONTROL_INDEX,
    CONTROL_NAMES,
    N_CONTROLS,
    N_STATES,
    STATE_INDEX,
    STATE_NAMES,
)


def _by_element(quantities, attribute):
    names = registry.element_names(quantities)
    return dict(zip(names, (float(v) for v in registry.flat(quantities, attribute))))


#: Reference scale of each state (its units), the state entries of x are value / scale (the
#: registry's ``ocp_ref``).
STATE_SCALE = _by_element(registry.STATE_QUANTITIES, 'ocp_scale')
#: Reference scale of each control (its units).
CONTROL_SCALE = _by_element(registry.CONTROL_QUANTITIES, 'ocp_scale')
#: Reference scale of the final time (s); the NLP objective is T / TIME_SCALE (+ smoothing).
TIME_SCALE = float(registry.MANEUVER_TIME.ocp_scale)
#: Reference scale of the collocation residual of each state's equation (the kinematics of
#: the position in m/s and of the attitude in rad/s, the momentum equations in N and N m; the
#: registry's ``equation_ref``).
RESIDUAL_SCALE = _by_element(registry.STATE_QUANTITIES, 'equation_ref')
#: Reference scale of each trim residual of the start and end trims (`TRIM_RESIDUALS` names).
TRIM_RESIDUAL_SCALE = _by_element(registry.TRIM_RESIDUALS, 'ocp_scale')

#: The scales as arrays in vector order.
Y_SCALE = np.array([STATE_SCALE[n] for n in STATE_NAMES])
U_SCALE = np.array([CONTROL_SCALE[n] for n in CONTROL_NAMES])
RES_SCALE = np.array([RESIDUAL_SCALE[n] for n in STATE_NAMES])


@dataclass(frozen=True)
class Decision:
    """
    The blocks of a decision vector in physical units.

    Attributes
    ----------
    states : ndarray or SX
        States at the nodes, (N_STATES, N + 1), SI units.
    controls : ndarray or SX
        Controls of the intervals, (N_CONTROLS, N).
    start_controls, end_controls : ndarray or SX
        Controls of the start and end trims, (N_CONTROLS,).
    time : float or SX
        Final time T (s).
    """

    states: object
    controls: object
    start_controls: object
    end_controls: object
    time: object


class DecisionLayout:
    """
    Where each block of the decision vector sits, and its scaling.

    Parameters
    ----------
    intervals : int
        Number N of grid intervals.

    Attributes
    ----------
    intervals : int
        N.
    states, controls, start_controls, end_controls : slice
        The entries of each block in x.
    time : int
        The index of T in x (the last entry).
    size : int
        Length of x.
    """

    def __init__(self, intervals):
        self.intervals = n = intervals
        ny, nu = N_STATES * (n + 1), N_CONTROLS * n
        self.states = slice(0, ny)
        self.controls = slice(ny, ny + nu)
        self.start_controls = slice(ny + nu, ny + nu + N_CONTROLS)
        self.end_controls = slice(ny + nu + N_CONTROLS, ny + nu + 2 * N_CONTROLS)
        self.time = ny + nu + 2 * N_CONTROLS
        self.size = self.time + 1

    def unpack(self, x):
        """
        The physical blocks of a scaled decision vector.

        Parameters
        ----------
        x : ndarray or SX
            Scaled decision vector, (size,).

        Returns
        -------
        Decision
            States, controls, trim controls and T in physical units (SX where x is).
        """
        n = self.intervals
        if isinstance(x, ca.SX):
            y = ca.reshape(x[self.states], N_STATES, n + 1)
            u = ca.reshape(x[self.controls], N_CONTROLS, n)
        else:
            x = np.asarray(x, dtype=float)
            y = x[self.states].reshape((N_STATES, n + 1), order='F')
            u = x[self.controls].reshape((N_CONTROLS, n), order='F')
        return Decision(
            states=y * Y_SCALE[:, None],
            controls=u * U_SCALE[:, None],
            start_controls=x[self.start_controls] * U_SCALE,
            end_controls=x[self.end_controls] * U_SCALE,
            time=x[self.time] * TIME_SCALE,
        )

    def pack(self, states, controls, start_controls, end_controls, time):
        """
        The scaled decision vector of physical blocks (the inverse of `unpack`).

        Parameters
        ----------
        states : array_like
            (N_STATES, N + 1).
        controls : array_like
            (N_CONTROLS, N).
        start_controls, end_controls : array_like
            (N_CONTROLS,).
        time : float
            T (s).

        Returns
        -------
        ndarray
            x, (size,).
        """
        return np.concatenate(
            [
                (np.asarray(states, dtype=float) / Y_SCALE[:, None]).ravel(order='F'),
                (np.asarray(controls, dtype=float) / U_SCALE[:, None]).ravel(order='F'),
                np.asarray(start_controls, dtype=float) / U_SCALE,
                np.asarray(end_controls, dtype=float) / U_SCALE,
                [time / TIME_SCALE],
            ]
        )

    def scaled_states(self, x):
        """The scaled states of x as a (N_STATES, N + 1) view: writing to it writes to x."""
        return x[self.states].reshape((N_STATES, self.intervals + 1), order='F')

    def state_entries(self, name):
        """Indices in x of one state at the N + 1 nodes."""
        return self.states.start + STATE_INDEX[name] + N_STATES * np.arange(self.intervals + 1)

    def control_entries(self, name):
        """Indices in x of one control: the N intervals, then the start and the end trim."""
        k = CONTROL_INDEX[name]
        return np.concatenate(
            [
                self.controls.start + k + N_CONTROLS * np.arange(self.intervals),
                [self.start_controls.start + k, self.end_controls.start + k],
            ]
        )
