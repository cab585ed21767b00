"""Electromechanical model of the Dynamixel AX-12A servo, vectorised over a bank of servos.

Each servo is a DC motor behind a 254:1 gearbox, run by the servo's own proportional
position controller. Per physics step:

    error   e = goal - position_feedback             (both quantised, 0.29 deg)
    duty    u = 0 inside the compliance margin, else sign(e) * min(1, punch + slope term)
    current I = (u V - k_e omega) / R                 (A, back-EMF from the true speed)
    torque  tau = k_t I                               (N m at the output shaft)
    supply  I_s = u I + standby                       (A drawn from the shared bus)

so the torque-speed limit, stall current and the I^2 R cost of holding a load all come
out of the electrical model. Output-shaft constants are derived from the datasheet (see
``AX12A`` and ``sim/assets/hexapod/README.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.plant_kernels import (SERVO_INV_QUANTUM, SERVO_K_T, SERVO_MARGIN, SERVO_QUANTUM, SERVO_SLOPE_GAIN,
                               SERVO_SLOPE_OFFSET, haswell_dot, quantise, servo_step)

_RPM_TO_RAD_S = 2.0 * np.pi / 60.0


@dataclass(frozen=True)
class AX12A:
    """AX-12A parameters. Datasheet values (ROBOTIS e-Manual) unless marked."""

    reference_voltage_v: float = 12.0  # datasheet operating point
    stall_torque_nm: float = 1.5  # at 12 V, 1.5 A
    stall_current_a: float = 1.5  # at 12 V
    no_load_speed_rpm: float = 59.0  # at 12 V
    standby_current_a: float = 0.050
    gear_ratio: float = 254.0
    position_range_deg: float = 300.0  # 0..1023 units
    position_units: int = 1024
    compliance_margin_units: int = 1  # factory default
    compliance_slope_units: int = 32  # factory default
    punch: float = 32.0 / 1023.0  # factory default, fraction of full duty

    @property
    def resolution_rad(self) -> float:
        """Position quantum (0.29 deg), rad."""
        return np.deg2rad(self.position_range_deg) / self.position_units

    @property
    def resistance_ohm(self) -> float:
        """Winding resistance (derived: V / I_stall = 8 ohm)."""
        return self.reference_voltage_v / self.stall_current_a

    @property
    def back_emf_v_s_rad(self) -> float:
        """Output-shaft back-EMF constant (derived: V / omega_no_load ~ 1.94 V s/rad)."""
        return self.reference_voltage_v / (self.no_load_speed_rpm * _RPM_TO_RAD_S)

    @property
    def torque_constant_nm_a(self) -> float:
        """Output-shaft torque constant (derived: tau_stall / I_stall = 1.0 N m/A)."""
        return self.stall_torque_nm / self.stall_current_a

    @property
    def gearbox_efficiency(self) -> float:
        """k_t / k_e at the output shaft (derived, about 0.52)."""
        return self.torque_constant_nm_a / self.back_emf_v_s_rad

    @property
    def half_range_rad(self) -> float:
        """Goal and feedback are limited to +-150 deg around the centre (unit 512)."""
        return np.deg2rad(self.position_range_deg) / 2.0


class ServoBank:
    """``n`` AX-12A servos; all state is numpy arrays of shape (n,).

    Parameters
    ----------
    n : number of servos.
    params : the servo type.
    resistance_spread : relative standard deviation of the winding resistance across
        servos (manufacturing tolerance, estimate); 0 makes all servos identical.
    rng : generator for that spread; required when ``resistance_spread > 0``.
    """

    def __init__(
        self,
        n: int,
        params: AX12A = AX12A(),
        resistance_spread: float = 0.0,
        rng: np.random.Generator | None = None,
    ) -> None:
        self.params = params
        spread = np.zeros(n)
        if resistance_spread > 0.0:
            if rng is None:
                raise ValueError("resistance_spread > 0 needs an rng")
            spread = resistance_spread * rng.standard_normal(n)
        self.resistance_ohm = params.resistance_ohm * (1.0 + np.clip(spread, -0.2, 0.2))
        k_e, k_t = params.back_emf_v_s_rad, params.torque_constant_nm_a
        self._q = params.resolution_rad
        self._inv_q = 1.0 / self._q
        self._half_range_rad = params.half_range_rad
        margin = params.compliance_margin_units * self._q
        inv_slope = 1.0 / (params.compliance_slope_units * self._q)
        self._constants = np.empty(6)
        self._constants[[SERVO_INV_QUANTUM, SERVO_QUANTUM, SERVO_SLOPE_GAIN, SERVO_SLOPE_OFFSET, SERVO_MARGIN,
                         SERVO_K_T]] = (self._inv_q, self._q, inv_slope, params.punch - margin * inv_slope, margin,
                                        k_t)
        self._inv_r = 1.0 / self.resistance_ohm
        self._emf_over_r = k_e / self.resistance_ohm
        self._standby_total_a = n * params.standby_current_a
        self.duty = np.zeros(n)
        self.motor_current_a = np.zeros(n)
        self._torque_nm = np.zeros(n)

    def quantise(self, angle_rad: np.ndarray) -> np.ndarray:
        """What the position register reads for ``angle_rad`` (0.29 deg steps, +-150 deg)."""
        angle = np.asarray(angle_rad, dtype=float)
        return quantise(angle.ravel(), self._half_range_rad, self._inv_q, self._q).reshape(angle.shape)

    @property
    def load(self) -> np.ndarray:
        """The 'present load' register as a fraction of full output, in [-1, 1] (it is
        the controller's PWM duty, as on the real servo)."""
        return self.duty

    @property
    def supply_current_a(self) -> np.ndarray:
        """Current each servo draws from the bus, A: the H-bridge passes ``duty`` times the
        motor current (negative while a servo brakes and regenerates), plus standby."""
        return self.duty * self.motor_current_a + self.params.standby_current_a

    def bus_current_a(self) -> float:
        """Net current of all servos from the battery, A. Regenerating servos feed the
        others on the shared bus; the bank as a whole never charges the battery."""
        return max(haswell_dot(self.duty, self.motor_current_a) + self._standby_total_a, 0.0)

    def step(
        self, goal_rad: np.ndarray, angle_rad: np.ndarray, speed_rad_s: np.ndarray, supply_v: float
    ) -> np.ndarray:
        """Advance the controllers one physics step; return the output torques, N m (the
        bank's own array, overwritten by the next step).

        ``goal_rad`` must already be quantised (:meth:`quantise`, once per command).
        ``angle_rad`` and ``speed_rad_s`` are the true joint states; the controller sees
        the angle quantised (joint ranges lie inside the servo's +-150 deg, so no clip on
        this hot path), the back-EMF uses the true speed.
        """
        servo_step(goal_rad, angle_rad, speed_rad_s, supply_v, self._constants, self._inv_r, self._emf_over_r,
                   self.duty, self.motor_current_a, self._torque_nm)
        return self._torque_nm
