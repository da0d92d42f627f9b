"""Fall detector: the referee of every walk, push and step experiment (reads GROUND TRUTH, never the gait).

A fall is declared at the first control tick at which any of these holds:

1. `contact`: a robot geom other than a foot touches the floor or an obstacle (a knee, hand, torso or head on the
   ground). This is what "fell over" means for a biped and is unambiguous, so it is the primary criterion.
2. `tilt`: the torso is tilted more than `max_tilt_deg` (45 deg) from the vertical. Walking keeps the torso within a
   few degrees (measured: < 8 deg in every acceptance run); at 45 deg the CoM of either robot is ~0.19 / 0.13 m
   (Nao / Cycloid) beside its feet, well outside any support polygon, so no recovery is possible. The criterion
   ends a hopeless run early instead of waiting for the body to land (and it catches a robot caught on an obstacle
   in a lean, where no body part touches the floor).
3. `height`: the torso origin is below `min_height_frac` (0.6) of its height in the home posture: the legs have
   collapsed (a sit-down fall) without a tilt.

The detector is latched: once fallen, it stays fallen, with the time and the criterion recorded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sim3d.robot.physics import Physics


@dataclass(frozen=True)
class FallConfig:
    max_tilt_deg: float = 45.0
    min_height_frac: float = 0.6  # of the torso height in `home`
    use_contact: bool = True
    obstacle_contact_is_fall: bool = True  # False: a non-foot body touching an obstacle (a bar) is not a fall

    def __post_init__(self) -> None:
        if not 0 < self.max_tilt_deg < 180:
            raise ValueError(f"max_tilt_deg must be in (0, 180), got {self.max_tilt_deg}")
        if not 0 < self.min_height_frac < 1:
            raise ValueError(f"min_height_frac must be in (0, 1), got {self.min_height_frac}")


@dataclass(frozen=True)
class Fall:
    time_s: float
    reason: str  # 'contact', 'tilt' or 'height'
    tilt_deg: float
    torso_height_m: float
    roll_deg: float = 0.0  # torso roll / pitch at the fall (+pitch = leaning forward, +roll = leaning right)
    pitch_deg: float = 0.0

    @property
    def direction(self) -> str:
        """'forward', 'backward', 'left' or 'right': the larger of the torso's pitch and roll at the fall."""
        if abs(self.pitch_deg) >= abs(self.roll_deg):
            return "forward" if self.pitch_deg > 0 else "backward"
        return "right" if self.roll_deg > 0 else "left"


class FallDetector:
    """Call `update()` once per control tick; `fallen` / `fall` tell whether and how the robot fell."""

    def __init__(self, phys: Physics, config: FallConfig | None = None, home_torso_height_m: float | None = None):
        self.phys = phys
        self.config = config or FallConfig()
        if home_torso_height_m is None:
            home_torso_height_m = float(phys.model.key(phys.spec.home_keyframe).qpos[2])
        self.home_torso_height_m = home_torso_height_m
        self.fall: Fall | None = None
        self.tilt_deg = math.nan  # the torso's tilt from the vertical at the last update (deg, ground truth)

    @property
    def fallen(self) -> bool:
        return self.fall is not None

    def reset(self) -> None:
        self.fall = None
        self.tilt_deg = math.nan

    def update(self) -> bool:
        """Check the current state; returns True if the robot has fallen (now or before)."""
        truth, cfg = self.phys.truth, self.config
        tilt_deg = self.tilt_deg = math.degrees(truth.torso_tilt_rad())
        if self.fall is not None:
            return True
        z = truth.torso_height_m()
        reason = None
        if cfg.use_contact and truth.non_foot_floor_contact(include_obstacles=cfg.obstacle_contact_is_fall):
            reason = "contact"
        elif tilt_deg > cfg.max_tilt_deg:
            reason = "tilt"
        elif z < cfg.min_height_frac * self.home_torso_height_m:
            reason = "height"
        if reason is not None:
            roll, pitch, _ = truth.torso_rpy_rad()
            self.fall = Fall(self.phys.time_s, reason, tilt_deg, z, math.degrees(roll), math.degrees(pitch))
        return self.fall is not None
