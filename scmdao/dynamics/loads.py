"""
Resultant force and moment about the nose P (SPEC equations S2, S3).

Thrust at the tail on the axis, gravity at the mass centre, the cavitator at the nose, four fins
and the planing afterbody. Everything is in body axes.
"""

from scmdao.cavity import cavity as cav
from scmdao.cavity.memory import section_offset
from scmdao.core import backend as bk
from scmdao.dynamics.kinematics import rotation_matrix
from scmdao.dynamics.states import ATTITUDE, RATES, VELOCITY
from scmdao.hydro.cavitator import cavitator_force
from scmdao.hydro.fins import fin_load
from scmdao.hydro.planing import planing_load


def loads(vehicle, state, control):
    """
    Evaluate every load on the vehicle and the cavity quantities behind them.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (floats or CasADi symbols).
    state : sequence
        The 12 states (see `scmdao.dynamics.states.STATES`).
    control : sequence
        The 6 controls (see `scmdao.dynamics.states.CONTROLS`).

    Returns
    -------
    dict
        ``force`` and ``moment`` (resultants about P, body axes), the per-source breakdown
        ``forces``/``moments`` keyed thrust, gravity, cavitator, fin_1..fin_4, planing, and the
        diagnostics ``sigma``, ``cavity_radius_fin``, ``cavity_radius_afterbody``,
        ``fin_immersion`` (4), ``fin_wetted_span`` (4), ``fin_incidence`` (4),
        ``planing_depth``, ``planing_angle``, ``cavity_clearance`` (R_veh - r_c at afterbody).
    """
    veh, env, opts = vehicle, vehicle.env, vehicle.opts
    roll, pitch, yaw = (state[i] for i in range(ATTITUDE.start, ATTITUDE.stop))
    vel = tuple(state[i] for i in range(VELOCITY.start, VELOCITY.stop))
    rates = tuple(state[i] for i in range(RATES.start, RATES.stop))
    thrust, cav_angle = control[0], control[1]
    fin_angles = tuple(control[2 + i] for i in range(4))

    rot = rotation_matrix(roll, pitch, yaw)
    up_body = (rot[2][0], rot[2][1], rot[2][2])
    speed = bk.norm(vel)
    sigma = veh.sigma(speed)
    smooth = opts.smooth

    forces, moments = {}, {}
    forces['thrust'] = (thrust, 0.0, 0.0)
    moments['thrust'] = (0.0, 0.0, 0.0)
    weight = veh.mass * env.gravity
    forces['gravity'] = bk.scale(-weight, up_body)
    moments['gravity'] = bk.cross((-veh.x_cm, 0.0, 0.0), forces['gravity'])
    forces['cavitator'] = cavitator_force(
        vel, cav_angle, veh.cavitator_diameter, sigma, env.water_density
    )
    moments['cavitator'] = (0.0, 0.0, 0.0)

    r_fin = cav.section_radius(veh.cavitator_diameter, sigma, veh.fin_root_x, smooth)
    e_fin = section_offset(veh.fin_root_x, vel, rates, up_body, env.gravity)
    immersion, wetted, incidence = [], [], []
    for i in range(4):
        fl = fin_load(
            i,
            fin_angles[i],
            vel,
            rates,
            veh.fin_root_x,
            veh.radius,
            veh.fin_span,
            veh.fin_chord,
            e_fin,
            r_fin,
            sigma,
            env,
            opts,
        )
        forces[f'fin_{i + 1}'] = fl['force']
        moments[f'fin_{i + 1}'] = fl['moment']
        immersion.append(fl['immersion'])
        wetted.append(fl['wetted_span'])
        incidence.append(fl['incidence'])

    x_a = veh.afterbody_x
    r_aft = cav.section_radius(veh.cavitator_diameter, sigma, x_a, smooth)
    rdot_aft = cav.section_radius_rate(veh.cavitator_diameter, sigma, x_a, speed, smooth)
    e_aft = section_offset(x_a, vel, rates, up_body, env.gravity)
    pl = planing_load(
        vel, rates, x_a, veh.radius, e_aft, r_aft, rdot_aft, veh.fuselage_length, env, opts
    )
    forces['planing'] = pl['force']
    moments['planing'] = pl['moment']

    return {
        'force': bk.add(*forces.values()),
        'moment': bk.add(*moments.values()),
        'forces': forces,
        'moments': moments,
        'sigma': sigma,
        'cavity_radius_fin': r_fin,
        'cavity_radius_afterbody': r_aft,
        'cavity_offset_fin': e_fin,
        'cavity_offset_afterbody': e_aft,
        'fin_immersion': tuple(immersion),
        'fin_wetted_span': tuple(wetted),
        'fin_incidence': tuple(incidence),
        'planing_depth': pl['depth'],
        'planing_angle': pl['angle'],
        'planing_normal_force': pl['normal_force'],
        'cavity_clearance': veh.radius - r_aft,
    }
