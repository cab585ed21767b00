"""The physical robot as one system: rigid bodies, 18 AX-12A servos and the power supply.

``Plant.advance`` runs the servo firmware, the motor electrics, MuJoCo and the battery
together, one physics step at a time; ``Plant.sense`` reads what the robot's own sensors
report. Everything above this (gaits, environments, episodes) talks to the plant only
through joint goals and :class:`~sim.proprioception.Proprioception`.
"""

from __future__ import annotations

import mujoco
import numpy as np

from sim.energy import EnergyBudget
from sim.power import PowerSpec, PowerSystem
from sim.proprioception import Proprioception
from sim.robot import N_JOINTS, Hexapod
from sim.servo import AX12A, ServoBank
from sim.terrain.ground import DeformableGround

SERVO_RESISTANCE_SPREAD = 0.03  # relative std of winding resistance across servos (estimate)


class Plant:
    """Hexapod + servos + power.

    Parameters
    ----------
    robot : the MuJoCo model and data.
    rng : seeds the servo spread and the sensor noise (split internally).
    servo : servo type.
    ground : the scene's deformable ground (soft layers under the feet), if any.
    power : the electrics: battery, constant loads, current sensor.
    """

    def __init__(self, robot: Hexapod, rng: np.random.Generator, servo: AX12A = AX12A(),
                 ground: DeformableGround | None = None, power: PowerSpec = PowerSpec()) -> None:
        servo_rng, power_rng = rng.spawn(2)
        self.robot = robot
        self.servos = ServoBank(N_JOINTS, servo, SERVO_RESISTANCE_SPREAD, servo_rng)
        self.power = PowerSystem(power_rng, power)
        self.ground = ground
        self.energy = EnergyBudget(self.power.electronics.battery_power_w, N_JOINTS * servo.standby_current_a,
                                   self.servos.resistance_ohm)
        self.goal_rad = robot.home_joint_angles_rad

    def energy_budget_j(self) -> dict[str, float]:
        """Battery energy so far by where it went, J (``sim.energy.TERMS``)."""
        ground = self.ground
        return self.energy.terms_j(0.0, 0.0) if ground is None else self.energy.terms_j(ground.work_j,
                                                                                        ground.sheet_work_j)

    def energy_j(self) -> float:
        """Battery energy so far, J (the budget's terms together)."""
        return float(sum(self.energy_budget_j().values()))

    def advance(self, goal_rad: np.ndarray, n_steps: int) -> None:
        """Hold the servo goals ``goal_rad`` (18,) for ``n_steps`` physics steps."""
        robot, servos, power, ground, energy = self.robot, self.servos, self.power, self.ground, self.energy
        goal = self.goal_rad = servos.quantise(np.asarray(goal_rad, dtype=float))
        model, data, torques = robot.model, robot.data, robot.joint_torques_nm
        q, qd, dt = robot.joint_angles_rad, robot.joint_speeds_rad_s, robot.timestep_s
        for _ in range(n_steps):  # the hot loop: one physics step each
            bus_v = power.bus_voltage_v
            mujoco.mj_step1(model, data)  # kinematics of the present state: the soil sees where the feet are now
            torques[:] = servos.step(goal, q, qd, bus_v)
            if ground is not None:
                ground.apply(data, dt)
            mujoco.mj_step2(model, data)
            if ground is not None:
                ground.after_step(data)
            current = servos.bus_current_a()
            power.step(data.time, dt, current)
            energy.step(dt, bus_v, current, servos.motor_current_a, qd)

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
