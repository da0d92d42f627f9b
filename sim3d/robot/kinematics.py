"""Pinocchio model of a robot, loaded from the SAME MJCF file MuJoCo simulates (spec.robot_xml).

Conversions (library-notes.md section 4, checked in tests/test_kinematics.py):
- configuration: MuJoCo qpos = [pos(3), quat w x y z, hinges...]; Pinocchio q = [pos(3), quat x y z w, hinges...];
  the hinge order is the same (both walk the body tree depth first in file order).
- velocity: MuJoCo's free-joint qvel has the linear velocity in the WORLD frame and the angular velocity in the
  body frame; Pinocchio's free-flyer v has both in the body (LOCAL) frame.
The MJCF is written so that Pinocchio 4.1's importer reads it right: no joint `pos`/`axis` from default classes, body
frames on the joint axes, explicit inertials, the free joint on the torso. Every body and site of the MJCF becomes
a Pinocchio frame with the same name (`l_foot`, `l_sole`, `l_fsr_fl`, `imu`, ...).
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence

import numpy as np
import pinocchio as pin

from sim3d.robot.specs import RobotSpec, get_robot


def q_from_mujoco(qpos: np.ndarray) -> np.ndarray:
    """MuJoCo qpos (free joint first) -> Pinocchio q."""
    qpos = np.asarray(qpos, dtype=float)
    return np.r_[qpos[0:3], qpos[[4, 5, 6, 3]], qpos[7:]]


def qpos_from_pin(q: np.ndarray) -> np.ndarray:
    """Pinocchio q -> MuJoCo qpos."""
    q = np.asarray(q, dtype=float)
    return np.r_[q[0:3], q[[6, 3, 4, 5]], q[7:]]


def v_from_mujoco(qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
    """MuJoCo qvel -> Pinocchio v (free-joint linear velocity rotated from world into the body frame)."""
    qpos = np.asarray(qpos, dtype=float)
    qvel = np.asarray(qvel, dtype=float)
    w, x, y, z = qpos[3:7]
    rot = pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()
    return np.r_[rot.T @ qvel[0:3], qvel[3:6], qvel[6:]]


@functools.lru_cache(maxsize=8)
def _model_from_mjcf(path: str, mtime_ns: int, size: int) -> pin.Model:
    """One Pinocchio model per robot file and version, shared by every Kinematics of a process (each has its own
    Data; nothing here changes a Model). Parsing the MJCF takes ~2 ms, and every episode makes two Kinematics."""
    return pin.buildModelFromMJCF(path)


class Kinematics:
    """Pinocchio model + data for one robot, with name-based helpers."""

    def __init__(self, robot: str | RobotSpec = "nao_like"):
        self.spec = get_robot(robot)
        xml = self.spec.robot_xml
        st = xml.stat()
        self.model: pin.Model = _model_from_mjcf(str(xml), st.st_mtime_ns, st.st_size)  # shared: never modify it
        self.data = self.model.createData()
        # hinge index (in q, and in v) of every actuated joint, in actuator order
        self._q_idx = {}
        self._v_idx = {}
        for jid in range(1, self.model.njoints):
            name = self.model.names[jid]
            j = self.model.joints[jid]
            if j.nq == 1:
                self._q_idx[name] = j.idx_q
                self._v_idx[name] = j.idx_v
        missing = [a for a in self.spec.actuator_names if a not in self._q_idx]
        if missing:
            raise RuntimeError(f"{self.spec.name}: joints {missing} not found as hinges in the Pinocchio model")
        self.actuator_q_idx = np.array([self._q_idx[a] for a in self.spec.actuator_names])
        self.actuator_v_idx = np.array([self._v_idx[a] for a in self.spec.actuator_names])
        self._neutral = pin.neutral(self.model)

    # -- configurations --------------------------------------------------------------------------------------
    def neutral(self) -> np.ndarray:
        return self._neutral.copy()

    def q_idx(self, joint: str) -> int:
        try:
            return self._q_idx[joint]
        except KeyError:
            raise KeyError(f"unknown joint {joint!r}; valid: {', '.join(self._q_idx)}") from None

    def q_from_angles(self, angles: Mapping[str, float] | Sequence[float] | np.ndarray,
                      base_pos_m: Sequence[float] = (0.0, 0.0, 0.0),
                      base_quat_wxyz: Sequence[float] = (1.0, 0.0, 0.0, 0.0)) -> np.ndarray:
        """Pinocchio q from joint angles (a name -> rad mapping, or an array in actuator order) and a base pose.
        With the Nao's coupled hip yaw, a mapping that sets only one side sets both."""
        q = self._neutral.copy()
        q[0:3] = base_pos_m
        w, x, y, z = base_quat_wxyz
        q[3:7] = (x, y, z, w)
        if isinstance(angles, Mapping):
            items = dict(angles)
            if self.spec.hip_yaw_coupled:
                for a, b in (("l_hip_yaw", "r_hip_yaw"), ("r_hip_yaw", "l_hip_yaw")):
                    if a in items and b not in items:
                        items[b] = items[a]
            for name, val in items.items():
                q[self.q_idx(name)] = val
        else:
            arr = np.asarray(angles, dtype=float)
            if arr.shape != (len(self.spec.actuator_names),):
                raise ValueError(f"expected {len(self.spec.actuator_names)} angles in actuator order, got {arr.shape}")
            q[self.actuator_q_idx] = arr
        return q

    # -- kinematics ------------------------------------------------------------------------------------------
    def forward(self, q: np.ndarray, frames: Sequence[int] | None = None) -> None:
        """Frame placements (data.oMf: every frame, or only `frames`) and CoM (data.com[0]) for q, one
        forward-kinematics pass."""
        pin.centerOfMass(self.model, self.data, q, False)  # forward kinematics + CoM
        self.update_frames(frames)

    def update_frames(self, frames: Sequence[int] | None = None) -> None:
        """data.oMf of every frame (None) or only of `frames`, from the joint placements last computed."""
        if frames is None:
            pin.updateFramePlacements(self.model, self.data)
        else:
            for f in frames:
                pin.updateFramePlacement(self.model, self.data, f)

    def com_m(self, q: np.ndarray) -> np.ndarray:
        """Whole-body CoM in the world (m)."""
        return pin.centerOfMass(self.model, self.data, q).copy()

    def com_vel_m_s(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        pin.centerOfMass(self.model, self.data, q, v)
        return self.data.vcom[0].copy()

    def frame_id(self, name: str) -> int:
        if not self.model.existFrame(name):
            raise KeyError(f"unknown frame {name!r} in {self.spec.name} (bodies and sites of the MJCF are frames)")
        return self.model.getFrameId(name)

    def frame_pose(self, q: np.ndarray, name: str) -> pin.SE3:
        """World pose of a body or site frame (an SE3: .translation (m), .rotation)."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.frame_id(name)].copy()

    def frame_in_torso(self, q: np.ndarray, name: str) -> pin.SE3:
        """Pose of a frame relative to the torso body frame (independent of the base pose)."""
        pin.framesForwardKinematics(self.model, self.data, q)
        torso = self.data.oMf[self.frame_id(self.spec.torso_body)]
        return torso.actInv(self.data.oMf[self.frame_id(name)])

    def sole_pose(self, q: np.ndarray, side: str) -> pin.SE3:
        return self.frame_pose(q, self.spec.sole_site(side))

    def frame_jacobian(self, q: np.ndarray, name: str, reference=pin.LOCAL_WORLD_ALIGNED) -> np.ndarray:
        """6 x nv Jacobian [linear; angular] of a frame."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.framesForwardKinematics(self.model, self.data, q)
        return pin.getFrameJacobian(self.model, self.data, self.frame_id(name), reference).copy()

    def total_mass_kg(self) -> float:
        return float(pin.computeTotalMass(self.model))
