"""
How IPOPT evaluates the derivatives of the maneuver NLP.

``'expanded'``: CasADi differentiates the SX graph of the whole NLP as a whole, and its
``calc_lam_p`` gives the envelope derivatives -lam_p. ``'compiled'`` (the default) and
``'mapped'``: IPOPT sees g evaluated from the small functions of `scmdao.maneuver.blocks`, and its
constraint Jacobian and Lagrangian Hessian assembled from theirs (`BlockDerivatives`), compiled
to C once and cached on disk (`scmdao.core.compile`) or run on CasADi's virtual machine (what
'compiled' falls back to without a C compiler); the envelope derivatives are then grad_p of the
Lagrangian at the solution, by one reverse sweep through the mapped blocks.
"""

import os

import casadi as ca

from scmdao.core.block_nlp import BlockDerivatives

#: The ways of evaluating the NLP's derivatives (`ManeuverNLP`'s ``derivatives``).
DERIVATIVES = ('compiled', 'mapped', 'expanded')


def derivatives_mode(name):
    """The derivatives asked for, with 'auto' read from the environment."""
    if name == 'auto':
        name = os.environ.get('SCMDAO_MANEUVER_DERIVATIVES', 'compiled')
    if name not in DERIVATIVES:
        raise ValueError(f"derivatives = {name!r} must be one of {DERIVATIVES} or 'auto'")
    return name


def block_nlp(x, p, f_obj, n_g, blocks, compile=True):
    """
    The NLP on the derivatives of its constraint blocks.

    Parameters
    ----------
    x, p : SX
        The decision vector and the parameters.
    f_obj : SX
        The objective (of x alone).
    n_g : int
        Number of constraint rows.
    blocks : list
        The constraint blocks of g, in row order (`scmdao.maneuver.blocks`).
    compile : bool
        Compile the block derivatives to C (else CasADi's virtual machine).

    Returns
    -------
    tuple
        ``(nlp, options, grad_p_lagrangian, derivatives)``: the ``nlpsol`` problem (MX), the
        solver options that hand IPOPT the assembled derivatives, the function
        ``(x, p, lam_g) -> grad_p`` of the Lagrangian (-lam_p, the envelope derivatives: the
        objective does not depend on p) and ``'compiled'`` or ``'mapped'``, what is in use.
    """
    hf = ca.Function('objective_hessian', [x], [ca.hessian(f_obj, x)[0]])(0.0)
    der = BlockDerivatives(
        blocks, x.shape[0], p.shape[0], hf.sparse(), 'scmdao_maneuver', compile=compile
    )
    xm, pm = ca.MX.sym('x', x.shape[0]), ca.MX.sym('p', p.shape[0])
    f_mx = ca.Function('objective', [x], [f_obj])(xm)
    g_mx = der.g_graph(xm, pm)
    lam = ca.MX.sym('lam_g', n_g)
    grad_p = ca.Function('grad_p_lagrangian', [xm, pm, lam], [ca.jtimes(g_mx, pm, lam, True)])
    options = {'jac_g': der.jac_g, 'hess_lag': der.hess_lag, 'calc_lam_p': False}
    nlp = {'x': xm, 'p': pm, 'f': f_mx, 'g': g_mx}
    return nlp, options, grad_p, 'compiled' if der.compiled else 'mapped'
