"""The hexapod model and named accessors on its MuJoCo state (dm_control style).

Joint, actuator and foot order everywhere is ``sim.kinematics.JOINT_NAMES``:
legs ``lf lm lr rf rm rr`` (left/right, front/middle/rear), each coxa, femur, tibia.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from sim.kinematics import JOINT_NAMES, LEG_NAMES

ASSETS_DIR = Path(__file__).resolve().parent / "assets" / "hexapod"
ROBOT_XML = ASSETS_DIR / "hexapod.xml"
SCENE_XML = ASSETS_DIR / "scene.xml"

N_JOINTS = len(JOINT_NAMES)
FOOT_GEOMS = tuple(f"{leg}_foot" for leg in LEG_NAMES)  # the rubber foot spheres
_FREE_QPOS = 7  # free joint: position (3) + quaternion wxyz (4)
_FREE_QVEL = 6


class Hexapod:
    """MuJoCo model + data of the hexapod with named, allocation-free accessors.

    Array accessors return *views* into ``data``; copy them to keep a value.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData | None = None) -> None:
        self.model = model
        self.data = data if data is not None else mujoco.MjData(model)
        names = [model.joint(i).name for i in range(1, 1 + N_JOINTS)]
        if tuple(names) != JOINT_NAMES or model.nu != N_JOINTS:
            raise ValueError(f"model joints {names} do not match {JOINT_NAMES}")
        self.timestep_s = float(model.opt.timestep)
        self.mass_kg = float(model.body_subtreemass[model.body("torso").id])
        self._torso = model.body("torso").id
        self._imu = model.site("imu").id
        self._feet = np.array([model.site(f"{leg}_foot").id for leg in LEG_NAMES])
        self.foot_geom_ids = np.array([model.geom(name).id for name in FOOT_GEOMS])
        self._home = model.key("home").id
        self._quat_adr = model.sensor("imu_quat").adr[0]
        self._gyro_adr = model.sensor("imu_gyro").adr[0]
        self._bind_views()

    @classmethod
    def from_xml(cls, path: Path | str = SCENE_XML) -> Hexapod:
        return cls(mujoco.MjModel.from_xml_path(str(path)))

    def _bind_views(self) -> None:
        d = self.data
        self.joint_angles_rad = d.qpos[_FREE_QPOS : _FREE_QPOS + N_JOINTS]
        self.joint_speeds_rad_s = d.qvel[_FREE_QVEL : _FREE_QVEL + N_JOINTS]
        self.joint_torques_nm = d.ctrl[:N_JOINTS]
        self.torso_position_m = d.qpos[0:3]
        self.torso_quat_wxyz = d.qpos[3:7]

    def reset_home(self, yaw_rad: float = 0.0, xy_m: tuple[float, float] = (0.0, 0.0)) -> None:
        """Reset to the ``home`` keyframe, turned by ``yaw_rad`` and moved to ``xy_m``."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self._home)
        self.data.qpos[0:2] = xy_m
        self.data.qpos[3:7] = [np.cos(yaw_rad / 2), 0.0, 0.0, np.sin(yaw_rad / 2)]
        mujoco.mj_forward(self.model, self.data)

    @property
    def home_joint_angles_rad(self) -> np.ndarray:
        return self.model.key_qpos[self._home][_FREE_QPOS:].copy()

    @property
    def time_s(self) -> float:
        return float(self.data.time)

    def torso_rotation(self) -> np.ndarray:
        """Torso orientation as a 3x3 rotation matrix (body -> world)."""
        return self.data.xmat[self._torso].reshape(3, 3)

    def torso_yaw_rad(self) -> float:
        r = self.torso_rotation()
        return float(np.arctan2(r[1, 0], r[0, 0]))

    def torso_up_z(self) -> float:
        """z component of the torso's up axis: 1 upright, <= 0 on its side or back."""
        return float(self.data.xmat[self._torso][8])

    def imu_quat_wxyz(self) -> np.ndarray:
        return self.data.sensordata[self._quat_adr : self._quat_adr + 4]

    def imu_gyro_rad_s(self) -> np.ndarray:
        return self.data.sensordata[self._gyro_adr : self._gyro_adr + 3]

    def foot_positions_m(self) -> np.ndarray:
        """World positions of the six foot centres, (6, 3). For evaluation only: the gait
        never sees them."""
        return self.data.site_xpos[self._feet]

    def warnings(self) -> dict[str, int]:
        """MuJoCo warnings raised so far, by name (empty when there were none)."""
        return {
            mujoco.mjtWarning(i).name: int(w.number)
            for i, w in enumerate(self.data.warning)
            if w.number > 0
        }
