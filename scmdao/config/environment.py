"""Water, depth and cavity pressure: the operating environment (values chosen in docs/model.md)."""

import math
from dataclasses import dataclass, fields, replace

#: Acceleration of gravity (m/s^2), SPEC notation.
GRAVITY = 9.81


@dataclass(frozen=True)
class Environment:
    """
    Operating environment of the vehicle.

    Attributes
    ----------
    water_density : float
        rho_w (kg/m^3).
    depth : float
        Running depth h below the free surface (m); natural cavitation at 0.5 m by default
        (docs/model.md explains the choice).
    atmospheric_pressure : float
        p_atm (Pa).
    cavity_pressure : float
        p_c (Pa): water vapour pressure at 20 C for a natural cavity.
    gravity : float
        g (m/s^2).
    kinematic_viscosity : float
        nu of water at 20 C (m^2/s), for the friction Reynolds numbers.
    """

    water_density: float = 1000.0
    depth: float = 0.5
    atmospheric_pressure: float = 101325.0
    cavity_pressure: float = 2339.0
    gravity: float = GRAVITY
    kinematic_viscosity: float = 1.0e-6

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f'environment {f.name!r} = {v!r} must be a finite number')
            if f.name == 'depth':
                if v < 0.0:
                    raise ValueError(f"environment 'depth' = {v} m must be >= 0")
            elif v <= 0.0:
                raise ValueError(f'environment {f.name!r} = {v} must be > 0')
        if self.cavity_pressure >= self.ambient_pressure:
            raise ValueError(
                f"environment 'cavity_pressure' = {self.cavity_pressure} Pa must be below the "
                f'ambient pressure p_atm + rho g h = {self.ambient_pressure:.6g} Pa'
            )

    @property
    def ambient_pressure(self):
        """Free-stream pressure at the running depth, p_inf = rho_w g h + p_atm (Pa), (S4)."""
        return self.water_density * self.gravity * self.depth + self.atmospheric_pressure

    def updated(self, **changes):
        """Return a copy with some fields changed (validated again)."""
        return replace(self, **changes)


DEFAULT_ENVIRONMENT = Environment()
