"""OpenMDAO component: cavitation number and steady cavity at the fins and the afterbody."""

from scmdao.cavity import cavity as cav
from scmdao.config.options import declare_environment
from scmdao.core.casadi_component import CasadiExplicitComponent
from scmdao.geometry.design import nominal_design

_NOM = nominal_design()


class Cavity(CasadiExplicitComponent):
    """
    Cavity of steady straight flight at the design speed (S4, S5, S8).

    ``cavity_clearance`` = R_veh - r_c(afterbody) is the no-partial-cavitation constraint S22
    (must be <= 0). The cavity radius does not depend on the attitude, so the same value holds
    in level and in turning trim; the offset of the cavity centre, which does, is in the trim.
    """

    def initialize(self):
        """Declare options."""
        declare_environment(self.options)

    def setup(self):
        """Declare inputs and outputs."""
        self.add_input(
            'cavitator_diameter',
            val=_NOM['cavitator_diameter'],
            units='m',
            desc='cavitator diameter d_c',
        )
        self.add_input('speed', val=_NOM['speed'], units='m/s', desc='speed of level flight V')
        self.add_input('fin_root_x', val=_NOM['fin_root_x'], units='m', desc='fin station x_fin')
        self.add_input('afterbody_x', val=3.92, units='m', desc='afterbody station')
        self.add_input('radius', val=_NOM['radius'], units='m', desc='fuselage radius R_veh')
        self.add_output('cavitation_number', val=0.03, desc='sigma (S4)')
        self.add_output('cavitator_drag_coefficient', val=0.84, desc='C_d(sigma, 0) (S5)')
        self.add_output('cavity_max_radius', val=0.2, units='m', desc='r_max (S8)')
        self.add_output('cavity_half_length', val=2.0, units='m', desc='L_k = V t_max')
        self.add_output(
            'cavity_radius_fin', val=0.13, units='m', desc='cavity radius at the fin station'
        )
        self.add_output(
            'cavity_radius_afterbody', val=0.13, units='m', desc='cavity radius at the afterbody'
        )
        self.add_output(
            'cavity_clearance', val=-0.03, units='m', desc='R_veh - r_c(afterbody), <= 0 (S22)'
        )

    def casadi_outputs(self, i):
        """Cavity expressions."""
        env = self.options['environment']
        dc = i['cavitator_diameter']
        sigma = cav.cavitation_number(i['speed'], env)
        r_aft = cav.section_radius(dc, sigma, i['afterbody_x'])
        return {
            'cavitation_number': sigma,
            'cavitator_drag_coefficient': cav.drag_coefficient(sigma),
            'cavity_max_radius': cav.max_radius(dc, sigma),
            'cavity_half_length': cav.half_length(dc, sigma),
            'cavity_radius_fin': cav.section_radius(dc, sigma, i['fin_root_x']),
            'cavity_radius_afterbody': r_aft,
            'cavity_clearance': i['radius'] - r_aft,
        }
