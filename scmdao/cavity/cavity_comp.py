"""OpenMDAO component: cavitation number and steady cavity at the fins and the afterbody."""

from scmdao.cavity import cavity as cav
from scmdao.config import registry
from scmdao.config.options import declare_environment
from scmdao.config.reported import CAVITY_OUTPUTS as _CAVITY
from scmdao.config.variables import add_registered_input, add_registered_output
from scmdao.core.casadi_component import CasadiExplicitComponent

#: Inputs of the cavity component (registered names).
CAVITY_INPUTS = ('cavitator_diameter', 'speed', 'fin_root_x', 'afterbody_x', 'radius')
#: Outputs of the cavity component (registered names): sigma, the cavity, S22.
CAVITY_OUTPUTS = (
    registry.CAVITATION_NUMBER.name,
    *(q.name for q in _CAVITY),
    'cavity_clearance',
)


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
        for name in CAVITY_INPUTS:
            add_registered_input(self, name)
        for name in CAVITY_OUTPUTS:
            add_registered_output(self, name)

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
