"""Electrical power of the robot: 3S LiPo, electronics, and the battery-line current sensor.

The battery supplies the servos (``ServoBank.supply_current_a``) and the electronics
(controller, onboard computer, camera: a constant power behind a DC-DC converter). A
hall-effect current sensor and a voltage divider on the battery line are sampled at
62 Hz, as on the thesis robot, with noise and 10-bit quantisation.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np


@dataclass(frozen=True)
class Battery:
    """3S LiPo pack (estimates for a typical 2200 mAh 3S pack unless marked)."""

    cells: int = 3
    capacity_ah: float = 2.2
    internal_resistance_ohm: float = 0.06  # 3 cells x ~15 mOhm + wiring
    initial_soc: float = 0.8  # state of charge at the start of an episode, 0..1
    # open-circuit voltage per cell vs state of charge (typical LiPo discharge curve)
    ocv_soc: tuple[float, ...] = (0.0, 0.1, 0.2, 0.5, 0.8, 0.9, 1.0)
    ocv_cell_v: tuple[float, ...] = (3.30, 3.60, 3.70, 3.80, 3.95, 4.05, 4.20)

    def open_circuit_v(self, soc: float) -> float:
        """Pack open-circuit voltage at state of charge ``soc``, V (3S: 11.1 V nominal)."""
        return self.cells * float(np.interp(soc, self.ocv_soc, self.ocv_cell_v))


@dataclass(frozen=True)
class Electronics:
    """Constant loads other than the servos (estimates)."""

    computer_w: float = 2.5  # onboard computer under load
    camera_w: float = 2.2  # ASUS Xtion Pro Live, USB powered (datasheet: < 2.5 W)
    controller_w: float = 0.3  # servo bus controller
    converter_efficiency: float = 0.85  # DC-DC from the battery to 5 V

    @property
    def battery_power_w(self) -> float:
        """Power these loads take from the battery, W."""
        return (self.computer_w + self.camera_w + self.controller_w) / self.converter_efficiency


@dataclass(frozen=True)
class CurrentSensor:
    """Hall-effect sensor (ACS712-05B-like) and voltage divider, read by a 10-bit ADC."""

    rate_hz: float = 62.0  # thesis robot's power readings
    sensitivity_v_a: float = 0.185  # ACS712-05B datasheet
    noise_v: float = 0.0035  # ~21 mV peak-to-peak output noise (datasheet) / 6
    adc_reference_v: float = 5.0
    adc_bits: int = 10
    voltage_full_scale_v: float = 15.0  # divider: 15 V -> 5 V at the ADC (estimate)

    @property
    def current_lsb_a(self) -> float:
        return self.adc_reference_v / 2**self.adc_bits / self.sensitivity_v_a

    @property
    def voltage_lsb_v(self) -> float:
        return self.voltage_full_scale_v / 2**self.adc_bits


@dataclass(frozen=True)
class PowerSpec:
    """The robot's electrics, chosen per walk as the servo type is: the battery, the
    constant loads behind it and the battery-line sensor."""

    battery: Battery = Battery()
    electronics: Electronics = Electronics()
    sensor: CurrentSensor = CurrentSensor()

    def replaced(self, values: dict[str, dict[str, float]]) -> PowerSpec:
        """This spec with ``values`` (part -> field -> value, e.g. ``{"battery":
        {"capacity_ah": 5.0}}``) in place of its own."""
        return replace(self, **{part: replace(getattr(self, part), **fields) for part, fields in values.items()})


@dataclass
class PowerLog:
    """Samples of the current sensor: time (s), battery voltage (V), current (A)."""

    t: list[float] = field(default_factory=list)
    voltage_v: list[float] = field(default_factory=list)
    current_a: list[float] = field(default_factory=list)

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return np.asarray(self.t), np.asarray(self.voltage_v), np.asarray(self.current_a)


class PowerSystem:
    """Battery state, bus voltage and the sampled power log of one episode.

    Call :meth:`step` once per physics step with the servos' total supply current; read
    :attr:`bus_voltage_v` for the next step (a one-step lag closes the loop between
    battery sag and servo current). The open-circuit voltage follows the state of charge
    at the sensor rate (it moves by millivolts per minute).
    """

    def __init__(self, rng: np.random.Generator, spec: PowerSpec = PowerSpec()) -> None:
        self.spec = spec
        battery, electronics, sensor = self.battery, self.electronics, self.sensor = (spec.battery, spec.electronics,
                                                                                       spec.sensor)
        self._rng = rng
        self.soc = battery.initial_soc
        self._ocv_v = battery.open_circuit_v(self.soc)
        self.bus_voltage_v = self._ocv_v
        self.current_a = 0.0
        self.log = PowerLog()
        self._next_sample_s = 0.0
        self._period_s = 1.0 / sensor.rate_hz
        self._electronics_w = electronics.battery_power_w
        self._charge_as = 3600.0 * battery.capacity_ah
        self._r_int = battery.internal_resistance_ohm

    def step(self, t_s: float, dt_s: float, servo_current_a: float) -> None:
        """Draw ``servo_current_a`` (A) for ``dt_s`` seconds ending at time ``t_s``."""
        self.current_a = servo_current_a + self._electronics_w / self.bus_voltage_v
        self.soc -= self.current_a * dt_s / self._charge_as
        self.bus_voltage_v = self._ocv_v - self._r_int * self.current_a
        if t_s + 1e-9 >= self._next_sample_s:
            self._sample(t_s)
            self._next_sample_s += self._period_s
            self._ocv_v = self.battery.open_circuit_v(self.soc)

    @property
    def last_power_w(self) -> float:
        """The last sample's voltage times current, W (0 before the first sample)."""
        log = self.log
        return float(log.voltage_v[-1] * log.current_a[-1]) if log.t else 0.0

    def _sample(self, t_s: float) -> None:
        s = self.sensor
        sensed_v = s.sensitivity_v_a * self.current_a + s.noise_v * self._rng.standard_normal()
        current = np.round(sensed_v / s.sensitivity_v_a / s.current_lsb_a) * s.current_lsb_a
        voltage = np.round(self.bus_voltage_v / s.voltage_lsb_v) * s.voltage_lsb_v
        self.log.t.append(t_s)
        self.log.voltage_v.append(float(voltage))
        self.log.current_a.append(float(current))
