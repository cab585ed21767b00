"""The physical robot as one system: rigid bodies, 18 AX-12A servos and the power supply.

``Plant.advance`` runs the servo firmware, the motor electrics, MuJoCo and the battery
together, one physics step at a time; ``Plant.sense`` reads what the robot's own sensors
report. Everything above this (gaits, environments, episodes) talks to the plant only
through joint goals and :class:`~sim.proprioception.Proprioception`.
"""

from __future__ import annotations

import mujoco
import numpy as np

from sim.power import PowerSystem
from sim.proprioception import Proprioception
from sim.robot import N_JOINTS, Hexapod
from sim.servo import AX12A, ServoBank

SERVO_RESISTANCE_SPREAD = 0.03  # relative std of winding resistance across servos (estimate)


class Plant:
    """Hexapod + servos + power.

    Parameters
    ----------
    robot : the MuJoCo model and data.
    rng : seeds the servo spread and the sensor noise (split internally).
    servo : servo type.
    """

    def __init__(self, robot: Hexapod, rng: np.random.Generator, servo: AX12A = AX12A()) -> None:
        servo_rng, power_rng = rng.spawn(2)
        self.robot = robot
        self.servos = ServoBank(N_JOINTS, servo, SERVO_RESISTANCE_SPREAD, servo_rng)
        self.power = PowerSystem(power_rng)
        self.goal_rad = robot.home_joint_angles_rad

    def advance(self, goal_rad: np.ndarray, n_steps: int) -> None:
        """Hold the servo goals ``goal_rad`` (18,) for ``n_steps`` physics steps."""
        robot, servos, power = self.robot, self.servos, self.power
        goal = self.goal_rad = servos.quantise(np.asarray(goal_rad, dtype=float))
        model, data, torques = robot.model, robot.data, robot.joint_torques_nm
        q, qd, dt = robot.joint_angles_rad, robot.joint_speeds_rad_s, robot.timestep_s
        for _ in range(n_steps):  # the hot loop: one physics step each
            torques[:] = servos.step(goal, q, qd, power.bus_voltage_v)
            mujoco.mj_step(model, data)
            power.step(data.time, dt, servos.bus_current_a())

    def sense(self, base_xy_m: np.ndarray, base_yaw_rad: float) -> Proprioception:
        """The robot's own readings, with the given localization estimate of the base."""
        r = self.robot
        return Proprioception(
            time_s=r.time_s,
            joint_angles_rad=self.servos.quantise(r.joint_angles_rad),
            servo_load=self.servos.load.copy(),
            imu_quat_wxyz=r.imu_quat_wxyz().copy(),
            imu_gyro_rad_s=r.imu_gyro_rad_s().copy(),
            base_xy_m=np.asarray(base_xy_m, dtype=float),
            base_yaw_rad=float(base_yaw_rad),
        )
