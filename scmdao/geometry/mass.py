"""
Mass model: a solid of revolution of uniform density (SPEC section 1).

The body is a frustum (nose cone), a cylinder (fuselage) and a cylinder (aft tube). Stations x
are measured aft from the nose, where the body reference point P sits (the cavitator centre).
The density is fitted once so that the nominal vehicle weighs exactly 150 kg; every other design
gets its mass, mass centre, first moment and inertia from the same integrals, so mass is a
derived quantity, never a free input. The cavitator disk and the fins are thin and are not
added (documented in docs/model.md).
"""

from dataclasses import dataclass

import numpy as np

from scmdao.geometry.design import (
    NOMINAL_MASS,
    Design,
    fuselage_length,
    make_design,
    nominal_design,
)

# Three-point Gauss-Legendre rule on [0, 1]: exact for polynomials up to degree 5, and every
# integrand below (r^2, x r^2, r^4, x^2 r^2 with r linear in x) has degree <= 4.
_GL_X = (0.5 - 0.5 * np.sqrt(0.6), 0.5, 0.5 + 0.5 * np.sqrt(0.6))
_GL_W = (5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0)


def _segment_integrals(x0, length, r0, r1):
    """Volume integrals over one segment with radius linear from r0 to r1 (per unit density)."""
    vol = mom = iax = itr = 0.0
    for s, w in zip(_GL_X, _GL_W):
        x = x0 + s * length
        r = r0 + s * (r1 - r0)
        a = np.pi * r * r * w * length  # dV = pi r^2 dx
        vol = vol + a
        mom = mom + a * x
        iax = iax + a * r * r / 2.0
        itr = itr + a * (x * x + r * r / 4.0)
    return vol, mom, iax, itr


def body_integrals(cone_length, length, aft_length, radius, nose_radius, aft_radius):
    """
    Volume, first moment and second moments of the body of revolution, per unit density.

    Works on floats, numpy arrays and CasADi symbols.

    Parameters
    ----------
    cone_length, length, aft_length : float or expression
        L_cone, L_veh and L_aft (m).
    radius, nose_radius, aft_radius : float or expression
        R_veh, R_nose and R_aft (m).

    Returns
    -------
    tuple
        ``(volume, first_moment, axial_second_moment, transverse_second_moment)``:
        the volume (m^3); the integral of x dV about the nose (m^4); the integral of r^2/2 dV
        (axial inertia per unit density, m^5); the integral of (x^2 + r^2/4) dV (inertia per unit
        density about a transverse axis through the nose, m^5).
    """
    fus = fuselage_length(length, cone_length, aft_length)
    segs = (
        (0.0, cone_length, nose_radius, radius),
        (cone_length, fus, radius, radius),
        (cone_length + fus, aft_length, aft_radius, aft_radius),
    )
    tot = [0.0, 0.0, 0.0, 0.0]
    for seg in segs:
        for i, v in enumerate(_segment_integrals(*seg)):
            tot[i] = tot[i] + v
    return tuple(tot)


def _nominal_density():
    d = nominal_design()
    vol = body_integrals(
        d['cone_length'],
        d['length'],
        d['aft_length'],
        d['radius'],
        d['nose_radius'],
        d['aft_radius'],
    )[0]
    return NOMINAL_MASS / vol


#: Uniform density of the solid fitted to the nominal vehicle (kg/m^3), about 1475.
DENSITY = float(_nominal_density())


def mass_moments(cone_length, length, aft_length, radius, nose_radius, aft_radius, density=DENSITY):
    """
    Mass, mass-centre station and inertias about the nose, for floats or CasADi symbols.

    Parameters
    ----------
    cone_length, length, aft_length, radius, nose_radius, aft_radius : float or expression
        Body dimensions (m).
    density : float
        Uniform density (kg/m^3); default: fitted to the nominal 150 kg.

    Returns
    -------
    tuple
        ``(mass, x_cm, inertia_axial, inertia_transverse_nose)`` in kg, m, kg m^2, kg m^2.
    """
    vol, mom, iax, itr = body_integrals(
        cone_length, length, aft_length, radius, nose_radius, aft_radius
    )
    mass = density * vol
    return mass, mom / vol, density * iax, density * itr


@dataclass(frozen=True)
class MassProperties:
    """
    Mass properties of a design about the reference point P (the nose, on the axis).

    Body axes: b1 along the axis from tail to nose, b2 to port, b3 up; the mass centre is at
    ``(-x_cm, 0, 0)``.

    Attributes
    ----------
    mass : float
        Vehicle mass (kg).
    x_cm : float
        Station of the mass centre aft of the nose (m).
    volume : float
        Displaced volume of the body (m^3).
    density : float
        Uniform density used (kg/m^3).
    inertia_axial : float
        Moment of inertia about the axis (kg m^2).
    inertia_transverse : float
        Moment of inertia about a transverse axis through P (kg m^2).
    """

    mass: float
    x_cm: float
    volume: float
    density: float
    inertia_axial: float
    inertia_transverse: float

    @property
    def first_moment(self):
        """First moment S_P as the cross-product matrix of m r_cm (kg m), ``h = S_P v + ...``."""
        a = -self.mass * self.x_cm
        return np.array([[0.0, 0.0, 0.0], [0.0, 0.0, -a], [0.0, a, 0.0]])

    @property
    def inertia(self):
        """Inertia dyadic J_P about P in body axes (kg m^2)."""
        return np.diag([self.inertia_axial, self.inertia_transverse, self.inertia_transverse])

    @property
    def inertia_cm(self):
        """Inertia dyadic about the mass centre in body axes (kg m^2)."""
        it = self.inertia_transverse - self.mass * self.x_cm**2
        return np.diag([self.inertia_axial, it, it])


def mass_properties(design=None):
    """
    Compute the mass properties of a design.

    Parameters
    ----------
    design : Design, Mapping or None
        The design (missing entries take nominal values); None gives the nominal vehicle.

    Returns
    -------
    MassProperties
        Mass, mass centre and inertia about the nose.
    """
    d = design if isinstance(design, Design) else make_design(design)
    vol = body_integrals(
        d.cone_length, d.length, d.aft_length, d.radius, d.nose_radius, d.aft_radius
    )[0]
    m, xcm, iax, itr = mass_moments(
        d.cone_length, d.length, d.aft_length, d.radius, d.nose_radius, d.aft_radius
    )
    return MassProperties(float(m), float(xcm), float(vol), DENSITY, float(iax), float(itr))
