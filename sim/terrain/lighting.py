"""Per-episode lighting: intensity, colour temperature and direction of the key light."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from sim.terrain.spec import Range


def kelvin_to_rgb(kelvin: float) -> np.ndarray:
    """Approximate sRGB colour (0-1, max channel 1) of a black body at ``kelvin`` K
    (T. Helland's fit to the CIE 1964 data, valid 1000-40000 K)."""
    t = kelvin / 100.0
    r = 255.0 if t <= 66 else 329.698727446 * (t - 60) ** -0.1332047592
    g = 99.4708025861 * np.log(t) - 161.1195681661 if t <= 66 else 288.1221695283 * (t - 60) ** -0.0755148492
    b = 255.0 if t >= 66 else (0.0 if t <= 19 else 138.5177312231 * np.log(t - 10) - 305.0447927307)
    rgb = np.clip([r, g, b], 0, 255) / 255.0
    return rgb / rgb.max()


@dataclass(frozen=True)
class Lighting:
    """Ranges of the key light (a directional 'sun' or ceiling light) and ambient light."""

    intensity: Range = Range(0.55, 0.95)  # diffuse strength, 0-1
    ambient: Range = Range(0.15, 0.30)
    colour_temperature_k: Range = Range(3000.0, 6500.0)  # warm lamp .. daylight
    elevation_deg: Range = Range(35.0, 85.0)
    azimuth_deg: Range = Range(0.0, 360.0)

    def draw(self, rng: np.random.Generator) -> dict[str, Any]:
        kelvin = self.colour_temperature_k.draw(rng)
        intensity = self.intensity.draw(rng)
        el, az = np.deg2rad(self.elevation_deg.draw(rng)), np.deg2rad(self.azimuth_deg.draw(rng))
        direction = -np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
        return {
            "colour_temperature_k": kelvin,
            "intensity": intensity,
            "diffuse_rgb": (intensity * kelvin_to_rgb(kelvin)).tolist(),
            "ambient_rgb": [self.ambient.draw(rng)] * 3,
            "direction": direction.tolist(),
        }
