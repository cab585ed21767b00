"""What the robot senses of itself: the only input the gaits get.

Servo position feedback (quantised) and load registers, the IMU, and the localization
estimate of the base. Deliberately no contact information: the adaptive gait detects
ground contact from servo position error alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Proprioception:
    time_s: float
    joint_angles_rad: np.ndarray  # (18,) servo position registers, 0.29 deg steps
    servo_load: np.ndarray  # (18,) present-load registers (PWM duty), -1..1
    imu_quat_wxyz: np.ndarray  # (4,) torso orientation, body -> world
    imu_gyro_rad_s: np.ndarray  # (3,) body-frame angular velocity
    base_xy_m: np.ndarray  # (2,) localization estimate of the torso position
    base_yaw_rad: float  # localization estimate of the heading
