"""``scmdao info``: the nominal vehicle (SPEC Table I): mass properties, cavity, trim and loads."""

import numpy as np

from scmdao.cavity import cavity as cav
from scmdao.cavity.environment import Environment

HELP = 'nominal vehicle: mass properties, cavity, trim and loads'


def setup_parser(parser):
    """
    Set up the parser of ``scmdao info`` (it takes no argument).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser.
    """


def execute(args):
    """
    Print the nominal vehicle's mass properties, cavity, level trim, loads and range.

    Parameters
    ----------
    args : argparse.Namespace
        The command's arguments.

    Returns
    -------
    int
        Exit status.
    """
    from scmdao.api import loads, mass_properties, nominal_design, trim, vehicle_from_design
    from scmdao.performance.breguet import breguet_range
    from scmdao.trim.residuals import trim_control, trim_state

    env = Environment()
    d = nominal_design()
    mp = mass_properties(d)
    sigma = cav.cavitation_number(d['speed'], env)
    print('Nominal vehicle (SPEC Table I)')
    print(
        f'  mass {mp.mass:.3f} kg, mass centre {mp.x_cm:.4f} m aft of the nose '
        f'(reference 2.31 m), density {mp.density:.2f} kg/m^3'
    )
    print(
        f'  inertia about the nose: axial {mp.inertia_axial:.4f}, transverse '
        f'{mp.inertia_transverse:.2f} kg m^2; about the mass centre '
        f'{mp.inertia_cm[1, 1]:.2f} kg m^2'
    )
    print(f'Cavity at V = {d["speed"]} m/s, depth {env.depth} m, p_c = {env.cavity_pressure} Pa')
    print(
        f'  sigma {sigma:.5f}, C_d {cav.drag_coefficient(sigma):.5f}, r_max '
        f'{cav.max_radius(d["cavitator_diameter"], sigma):.4f} m, L_k '
        f'{cav.half_length(d["cavitator_diameter"], sigma):.4f} m'
    )
    for label, x in (('fins', d['fin_root_x']), ('afterbody', d['length'] - d['aft_length'])):
        print(
            f'  r_c at the {label} (x = {x:.3f} m): '
            f'{cav.section_radius(d["cavitator_diameter"], sigma, x):.4f} m'
        )
    tr = trim(d, env=env)
    print(tr.summary())
    ld = loads(vehicle_from_design(d, env), trim_state(list(tr.vector)), trim_control(tr.vector))
    print('Loads at the nominal level trim (body axes, N and N m about the nose):')
    for k in ld['forces']:
        f, m = np.array(ld['forces'][k], float), np.array(ld['moments'][k], float)
        print(
            f'  {k:10s} force {np.array2string(f, precision=2, suppress_small=True):34s} '
            f'moment {np.array2string(m, precision=2, suppress_small=True)}'
        )
    print(f'  range {breguet_range(d["speed"], mp.mass, tr.thrust):.2f} m (reference 638.7 m)')
    return 0
