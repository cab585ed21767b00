"""Where a walk's battery energy goes: electronics, servo standby, holding, motion and
the work done on the deformable ground.

Per physics step, from the same quantities the power model uses (no extra physics):

- electronics: the constant loads (computer, camera, bus controller, converter loss);
- standby: every servo's quiescent current at the bus voltage;
- holding: copper loss ``I^2 R`` of the servos turning slower than ``holding_speed``
  (a servo holding a load at zero speed turns all its power into heat);
- ground: work the feet do on the soft layers (sinkage, its hysteresis, damping, slip,
  a loose sheet's stretch), less the sheet's sliding;
- sheet: work dissipated sliding the loose sheets (fabric) over their floors;
- motion: the rest of the servos' draw (copper loss while moving, mechanical work,
  gearbox loss), less the ground and sheet work that it supplied.

The six terms add up to the energy measured on the battery line (before the sensor's
noise and quantisation).
"""

from __future__ import annotations

import numpy as np

from sim.plant_kernels import holding_power_w

TERMS = ("electronics", "standby", "holding", "motion", "ground", "sheet")
G_M_S2 = 9.81  # standard gravity in every Cost of Transport, m/s^2


def walk_cot(energy_j: float, mass_kg: float, distance_m: float) -> float:
    """E / (m g d); inf before any progress (equally P / (m g v) from a power and a speed)."""
    return energy_j / (mass_kg * G_M_S2 * distance_m) if distance_m > 0 else float("inf")


class EnergyBudget:
    """Running energy budget of one episode, J.

    Parameters
    ----------
    electronics_w : battery power of the constant loads, W.
    standby_a : total quiescent current of the servos, A.
    resistance_ohm : (n,) winding resistances.
    holding_speed_rad_s : below this joint speed a servo counts as holding.
    """

    def __init__(self, electronics_w: float, standby_a: float, resistance_ohm: np.ndarray,
                 holding_speed_rad_s: float = 0.05) -> None:
        self._electronics_w, self._standby_a = electronics_w, standby_a
        self._resistance = np.asarray(resistance_ohm, dtype=float)
        self._holding_speed = holding_speed_rad_s
        self._scratch = np.empty_like(self._resistance)
        self.electronics_j = self.standby_j = self.holding_j = self.servo_j = 0.0

    def step(self, dt_s: float, bus_v: float, servo_current_a: float, motor_current_a: np.ndarray,
             speed_rad_s: np.ndarray) -> None:
        """Add one step of ``dt_s`` at bus voltage ``bus_v`` with the servos drawing
        ``servo_current_a`` in total (standby included)."""
        self.electronics_j += self._electronics_w * dt_s
        self.standby_j += self._standby_a * bus_v * dt_s
        self.holding_j += holding_power_w(speed_rad_s, motor_current_a, self._resistance, self._holding_speed,
                                          self._scratch) * dt_s
        self.servo_j += servo_current_a * bus_v * dt_s

    def terms_j(self, ground_j: float, sheet_j: float) -> dict[str, float]:
        """The six terms, J (``ground_j``: all work done on the soft ground; ``sheet_j``: the
        part of it dissipated sliding the sheets over their floors)."""
        motion = self.servo_j - self.standby_j - self.holding_j - ground_j
        return {"electronics": self.electronics_j, "standby": self.standby_j, "holding": self.holding_j,
                "motion": motion, "ground": ground_j - sheet_j, "sheet": sheet_j}
