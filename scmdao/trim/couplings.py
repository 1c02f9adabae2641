"""
The coupling inputs of the components that evaluate their physics inside an NLP.

The map's `TrimSolve` and the `Maneuver` solve NLPs whose parameters are the design: the mass
model and the cavitation number are evaluated inside them, from the same functions as the
geometry and cavity components. Those components still take the coupling variables of
`scmdao.config.registry.COUPLINGS` as inputs, connected in the model, and refuse values that do
not match their internal evaluation (another mass model connected upstream would otherwise be
ignored without notice). Their partials with respect to the couplings are zero: the partials
with respect to the design inputs are already total derivatives through the internal model.
"""

import numpy as np

from scmdao.cavity.cavity import cavitation_number
from scmdao.config import registry
from scmdao.geometry.mass import mass_properties

#: Largest relative difference allowed between a connected coupling and the internal value; it
#: leaves room for the finite-difference steps of check_partials (1e-5 relative at most).
COUPLING_RTOL = 1e-4


def declare_couplings(options):
    """Declare the ``couplings`` option of a component that evaluates its physics internally."""
    options.declare(
        'couplings',
        types=bool,
        default=False,
        desc='take the mass properties and the cavitation number as inputs (connected from '
        'the geometry and cavity components) and check them against the internal evaluation',
    )


def add_coupling_inputs(comp):
    """Declare the coupling variables as inputs of a component, if its option asks for them."""
    if not comp.options['couplings']:
        return
    for q in registry.COUPLINGS:
        comp.add_input(q.name, val=q.val, units=q.units, desc=f'{q.desc}, from {q.component}')


def coupling_mismatch(comp, design, env, inputs):
    """
    The coupling inputs that differ from the internal evaluation of a design.

    Parameters
    ----------
    comp : om.ExplicitComponent
        The component (nothing to check without its ``couplings`` option).
    design : Mapping
        Design variables and fixed parameters by name.
    env : Environment
        Operating environment.
    inputs : Vector or Mapping
        The component's inputs.

    Returns
    -------
    dict
        name -> (connected, internal) of every coupling off by more than `COUPLING_RTOL`
        (empty for a component without coupling inputs).
    """
    if not comp.options['couplings']:
        return {}
    mp = mass_properties(design)
    internal = {q.name: getattr(mp, q.name) for q in registry.MASS_PROPERTIES}
    internal[registry.CAVITATION_NUMBER.name] = cavitation_number(design['speed'], env)
    bad = {}
    for name, value in internal.items():
        got = float(np.asarray(inputs[name]).ravel()[0])
        if not abs(got - value) <= COUPLING_RTOL * abs(value):
            bad[name] = (got, float(value))
    return bad
