"""Limits of the maneuver: control bounds and the path constraints that keep it physical."""

import math
from dataclasses import dataclass, field, fields

from scmdao.config.limits import PLANING_DEPTH_RATIO, ControlLimits


@dataclass(frozen=True)
class ManeuverLimits:
    """
    Path limits of the maneuver optimal control problem (docs/model.md gives the reasons).

    Attributes
    ----------
    controls : ControlLimits
        Bounds of thrust, cavitator and fin deflections.
    planing_depth_ratio : float
        Largest planing depth over the fuselage radius (S25).
    depth_excursion : float
        Largest vertical excursion of the nose from the running depth, up or down (m).
    speed_band : float
        Largest relative departure of the speed from the design speed during the maneuver.
    max_roll : float
        Largest roll angle magnitude (rad).
    max_roll_rate : float
        Largest roll rate magnitude |p| (rad/s).
    max_turn_rate : float
        Largest pitch and yaw rate magnitudes |q|, |r| (rad/s).
    max_memory_rotation : float
        Largest rotation of the body axis over the cavity memory time of the afterbody,
        sqrt(q^2 + r^2) x_a / |v| (rad): the cavity section at the afterbody formed x_a / |v|
        ago and stays where it formed, so this bounds how far the turning body moves across its
        own cavity (the expansion parameter of the cavity memory; calibrated, docs/model.md).
    max_incidence : float
        Largest body incidence atan(w/u) and sideslip atan(v/u) at the nose (rad): the body
        must stay aligned with the cavity it is running in.
    max_time : float
        Upper bound of the free final time (s); also the time limit is bounded by it.
    min_time : float
        Lower bound of the free final time (s).
    """

    controls: ControlLimits = field(default_factory=ControlLimits)
    planing_depth_ratio: float = PLANING_DEPTH_RATIO
    depth_excursion: float = 0.25
    speed_band: float = 0.05
    max_roll: float = 1.4
    max_roll_rate: float = 3.0
    max_turn_rate: float = 1.0
    max_incidence: float = 0.01
    max_memory_rotation: float = 0.0067712521286304615
    max_time: float = 60.0
    min_time: float = 0.2

    def __post_init__(self):
        if not isinstance(self.controls, ControlLimits):
            raise ValueError(f'controls = {self.controls!r} must be a ControlLimits')
        for f in fields(self):
            if f.name == 'controls':
                continue
            v = getattr(self, f.name)
            if not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0.0:
                raise ValueError(f'maneuver limit {f.name!r} = {v!r} must be a finite number > 0')
        if self.min_time >= self.max_time:
            raise ValueError(
                f'min_time = {self.min_time} s must be below max_time = {self.max_time} s'
            )


DEFAULT_MANEUVER_LIMITS = ManeuverLimits()
