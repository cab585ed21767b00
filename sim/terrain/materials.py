"""The ground's uncertain parameters by name, and materials that set them.

Every parameter of the built-in ground that no measurement fixes is one
:class:`GroundParameter`: its name (``material.field``), unit, the range a sensitivity
study or a calibration searches (``sim/terrain/README.md`` gives each range's source)
and the values the model accepts. :class:`Materials` holds values for some of them and
applies them to a terrain's spec wherever that material lies (the fabric of ``black``
and of ``black_rough``'s cover, say). A parameter drawn per episode from a range (a
friction, ``k_phi``, a fold count) sets that range's centre, the range keeping its
relative width: the episode-to-episode spread stays, and the same seed draws the same
quantile (common random numbers). The foot's rubber has no parameter of its own: every
rigid surface's friction is the rubber-on-that-surface pair (the surfaces' contact
priority), and the soil's friction angle is the foot's grip on that material.

A materials file (TOML) has one table per material::

    [fabric]
    friction_deg = 30.0
    underside_friction = 0.5

    [calibration]          # optional: what ``cotbench calibrate`` found; read by no walk
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from sim.config import ConfigError, check_keys, key_error, read_toml
from sim.terrain.spec import (FABRIC, FABRIC_COVER_M, FABRIC_FOLD_HEIGHT_M, FABRIC_FOLDS_PER_M2, FABRIC_LAYER_M,
                              FABRIC_ON_PVC, FABRIC_SHEET, TURF, TURF_COVER_M, TURF_LAYER_M, TURF_ON_PVC, Blocks,
                              Contact, Range, SheetSpec, SoilSpec, TerrainSpec)


class MaterialsError(ConfigError):
    """A materials file or value is wrong; the message names the file, the key and what was expected."""


@dataclass(frozen=True)
class GroundParameter:
    """One uncertain ground parameter.

    Parameters
    ----------
    name : ``material.field`` (``fabric.friction_deg``).
    unit : its unit.
    default : its built-in value (a drawn range's centre).
    low, high : the range a study or a calibration searches (``sim/terrain/README.md``).
    accepts : the values the model takes (inclusive), wider than the search range.
    """

    name: str
    unit: str
    default: float
    low: float
    high: float
    accepts: tuple[float, float]


def _centre(r: Range) -> float:
    return 0.5 * (r.low + r.high)


_SOILS = {FABRIC: "fabric", TURF: "turf"}  # the built-in soft materials, by their soil
_PLASTIC = {m: 1.0 - _centre(s.bekker_kphi) / s.elastic_k_pa_m for s, m in _SOILS.items()}  # 1 - k_phi / K_e
_FLOOR, _WOOD = TerrainSpec("flat").floor, Blocks().contact
_UNDERSIDE = {"fabric": _centre(FABRIC_ON_PVC.friction), "turf": _centre(TURF_ON_PVC.friction)}


def _soft(material: str, soil: SoilSpec, layer_m: float, cover_m: float,
          extra: tuple[GroundParameter, ...]) -> tuple[GroundParameter, ...]:
    low_plastic = 1.0 - _centre(soil.bekker_kphi) / soil.bekker_kphi.high  # K_e above every k_phi drawn
    m = material
    out = (GroundParameter(f"{m}.friction_deg", "deg", _centre(soil.friction_deg), *_SEARCH[f"{m}.friction_deg"],
                           (1.0, 60.0)),
           GroundParameter(f"{m}.bekker_kphi", "Pa/m", _centre(soil.bekker_kphi), *_SEARCH[f"{m}.bekker_kphi"],
                           (1e4, 1e10)),
           GroundParameter(f"{m}.plastic_share", "-", _PLASTIC[m], *_SEARCH[f"{m}.plastic_share"],
                           (low_plastic + 1e-3, 0.99)),
           GroundParameter(f"{m}.damping_pa_s_m", "Pa s/m", soil.damping_pa_s_m, *_SEARCH[f"{m}.damping_pa_s_m"],
                           (0.0, 1e6)),
           GroundParameter(f"{m}.janosi_m", "m", soil.janosi_m, *_SEARCH[f"{m}.janosi_m"], (1e-4, 0.05)),
           GroundParameter(f"{m}.underside_friction", "-", _UNDERSIDE[m], *_SEARCH[f"{m}.underside_friction"],
                           (0.05, 2.0)),
           GroundParameter(f"{m}.layer_thickness_m", "m", layer_m, *_SEARCH[f"{m}.layer_thickness_m"], (0.001, 0.03)),
           GroundParameter(f"{m}.cover_thickness_m", "m", cover_m, *_SEARCH[f"{m}.cover_thickness_m"], (0.001, 0.03)))
    return out + extra


# The search ranges: sources and reasoning in sim/terrain/README.md ("Uncertain parameters").
_SEARCH = {
    "fabric.friction_deg": (12.0, 38.0), "fabric.bekker_kphi": (2.0e6, 8.0e6), "fabric.plastic_share": (0.3, 0.9),
    "fabric.damping_pa_s_m": (5.0e3, 6.0e4), "fabric.janosi_m": (0.001, 0.006),
    "fabric.underside_friction": (0.2, 0.6), "fabric.layer_thickness_m": (0.003, 0.008),
    "fabric.cover_thickness_m": (0.004, 0.008), "fabric.membrane_n_m": (400.0, 5000.0),
    "fabric.fold_count_per_m2": (1.0, 9.0), "fabric.fold_height_m": (0.005, 0.025),
    "turf.friction_deg": (35.0, 48.0), "turf.bekker_kphi": (2.0e7, 8.0e7), "turf.plastic_share": (0.12, 0.5),
    "turf.damping_pa_s_m": (5.0e3, 6.0e4), "turf.cohesion_pa": (0.0, 3000.0), "turf.janosi_m": (0.002, 0.01),
    "turf.underside_friction": (0.5, 0.9), "turf.layer_thickness_m": (0.005, 0.012),
    "turf.cover_thickness_m": (0.005, 0.012),
    "pvc.friction": (0.6, 0.9), "wood.friction": (0.4, 0.7),
}

GROUND_PARAMETERS: tuple[GroundParameter, ...] = (
    _soft("fabric", FABRIC, FABRIC_LAYER_M, FABRIC_COVER_M, (
        GroundParameter("fabric.membrane_n_m", "N/m", _centre(FABRIC_SHEET.membrane_n_m),
                        *_SEARCH["fabric.membrane_n_m"], (10.0, 1e5)),
        GroundParameter("fabric.fold_count_per_m2", "1/m^2", _centre(FABRIC_FOLDS_PER_M2),
                        *_SEARCH["fabric.fold_count_per_m2"], (0.0, 50.0)),
        GroundParameter("fabric.fold_height_m", "m", _centre(FABRIC_FOLD_HEIGHT_M),
                        *_SEARCH["fabric.fold_height_m"], (0.0, 0.05))))
    + _soft("turf", TURF, TURF_LAYER_M, TURF_COVER_M, (
        GroundParameter("turf.cohesion_pa", "Pa", TURF.cohesion_pa, *_SEARCH["turf.cohesion_pa"], (0.0, 1e5)),))
    + (GroundParameter("pvc.friction", "-", _centre(_FLOOR.friction), *_SEARCH["pvc.friction"], (0.05, 2.0)),
       GroundParameter("wood.friction", "-", _centre(_WOOD.friction), *_SEARCH["wood.friction"], (0.05, 2.0))))
PARAMETERS: dict[str, GroundParameter] = {p.name: p for p in GROUND_PARAMETERS}
_MATERIALS = sorted({name.split(".")[0] for name in PARAMETERS})


def _expected(name: str, value: Any) -> str | None:
    """What parameter ``name`` takes, where ``value`` is not that (None where it is)."""
    low, high = PARAMETERS[name].accepts
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value) \
            or not low <= value <= high:
        return f"a number in [{low:g}, {high:g}] {PARAMETERS[name].unit}"
    return None


@dataclass(frozen=True)
class Materials:
    """Values of some :data:`GROUND_PARAMETERS` (the rest stay built-in); empty: the built-in ground.

    Parameters
    ----------
    values : parameter name -> value, in the parameter's unit.
    """

    values: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        checked = {}
        for name, value in sorted(dict(self.values).items()):
            if name not in PARAMETERS:
                raise MaterialsError(f"unknown ground parameter {name!r}; expected one of {', '.join(PARAMETERS)}")
            expected = _expected(name, value)
            if expected:
                raise MaterialsError(f"ground parameter {name!r}: expected {expected}, got {value!r}")
            checked[name] = float(value)
        object.__setattr__(self, "values", checked)

    def __hash__(self) -> int:
        return hash(tuple(self.values.items()))

    def __bool__(self) -> bool:
        return bool(self.values)

    @classmethod
    def read(cls, path: str | Path) -> Materials:
        """The materials in the TOML file ``path`` (one table per material; ``calibration`` ignored)."""
        path = Path(path)
        raw = read_toml(MaterialsError, path, "materials")
        check_keys(MaterialsError, path, "", raw, set(_MATERIALS) | {"calibration"})
        values = {}
        for material, table in raw.items():
            if material == "calibration":
                continue
            fields = {n.split(".", 1)[1] for n in PARAMETERS if n.startswith(f"{material}.")}
            check_keys(MaterialsError, path, material, table, fields)
            for key, value in table.items():
                expected = _expected(f"{material}.{key}", value)
                if expected:
                    raise key_error(MaterialsError, path, f"{material}.{key}", expected, value)
                values[f"{material}.{key}"] = value
        return cls(values)

    def digest(self) -> str:
        """The values' hash (sha1 of their canonical JSON): a comment or key order changes nothing."""
        return hashlib.sha1(json.dumps(self.values, sort_keys=True).encode()).hexdigest()

    def record(self) -> dict[str, Any]:
        """What an episode records of them (``meta.json``'s ``materials``)."""
        return {"values": dict(self.values), "sha1": self.digest()}

    def apply(self, spec: TerrainSpec) -> TerrainSpec:
        """``spec`` with these values wherever their material lies in it."""
        if not self.values:
            return spec
        v = self.values
        floor = self._contact(spec.floor, "pvc.friction", _FLOOR)
        layer, blocks, cover = spec.layer, spec.blocks, spec.cover
        if layer is not None and layer.soil in _SOILS:
            m = _SOILS[layer.soil]
            layer = replace(layer, soil=self._soil(layer.soil, m), sheet=self._sheet(layer.sheet, m),
                            underside=self._contact(layer.underside, f"{m}.underside_friction"),
                            thickness_m=v.get(f"{m}.layer_thickness_m", layer.thickness_m),
                            fold_count_per_m2=self._range(layer.fold_count_per_m2, f"{m}.fold_count_per_m2"),
                            fold_height_m=self._range(layer.fold_height_m, f"{m}.fold_height_m"))
        if blocks is not None:
            blocks = replace(blocks, contact=self._contact(blocks.contact, "wood.friction", _WOOD))
        if cover is not None and cover.soil in _SOILS:
            m = _SOILS[cover.soil]
            cover = replace(cover, soil=self._soil(cover.soil, m), sheet=self._sheet(cover.sheet, m),
                            underside=self._contact(cover.underside, f"{m}.underside_friction"),
                            thickness_m=v.get(f"{m}.cover_thickness_m", cover.thickness_m))
        return replace(spec, floor=floor, layer=layer, blocks=blocks, cover=cover)

    def _range(self, r: Range, name: str) -> Range:
        """``r`` scaled so its centre is the value of ``name`` (``r`` itself without one)."""
        if name not in self.values or _centre(r) == 0.0:
            return r
        return r.scaled(self.values[name] / _centre(r))

    def _contact(self, contact: Contact, name: str, built_in: Contact | None = None) -> Contact:
        if built_in is not None and contact != built_in:  # a plug-in's own surface, not this material
            return contact
        return replace(contact, friction=self._range(contact.friction, name))

    def _soil(self, soil: SoilSpec, m: str) -> SoilSpec:
        v = self.values
        kphi = self._range(soil.bekker_kphi, f"{m}.bekker_kphi")
        plastic = v.get(f"{m}.plastic_share", _PLASTIC[m])
        moved = f"{m}.bekker_kphi" in v or f"{m}.plastic_share" in v
        return replace(soil, bekker_kphi=kphi, friction_deg=self._range(soil.friction_deg, f"{m}.friction_deg"),
                       elastic_k_pa_m=_centre(kphi) / (1.0 - plastic) if moved else soil.elastic_k_pa_m,
                       damping_pa_s_m=v.get(f"{m}.damping_pa_s_m", soil.damping_pa_s_m),
                       cohesion_pa=v.get(f"{m}.cohesion_pa", soil.cohesion_pa),
                       janosi_m=v.get(f"{m}.janosi_m", soil.janosi_m))

    def _sheet(self, sheet: SheetSpec | None, m: str) -> SheetSpec | None:
        if sheet is None:
            return None
        return replace(sheet, membrane_n_m=self._range(sheet.membrane_n_m, f"{m}.membrane_n_m"))


BUILT_IN = Materials()


def acts_on(name: str, terrains: tuple[TerrainSpec, ...]) -> tuple[str, ...]:
    """The names of ``terrains`` whose drawn values (at their difficulty) parameter
    ``name`` moves: the walks a change of it needs again."""
    p = PARAMETERS[name]
    moved = Materials({name: p.high if p.high != p.default else p.low})
    return tuple(t.name for t in terrains
                 if t.draw(np.random.default_rng(0)) != moved.apply(t).draw(np.random.default_rng(0)))


def as_materials(given: Materials | Mapping[str, float] | str | Path | None) -> Materials:
    """``given`` as :class:`Materials`: itself, its values, or the materials file it names (None: built-in)."""
    if given is None:
        return BUILT_IN
    if isinstance(given, Materials):
        return given
    if isinstance(given, str | Path):
        return Materials.read(given)
    if isinstance(given, Mapping):
        return Materials(given)
    raise MaterialsError(f"materials must be a Materials, a mapping of ground parameters or a materials file's "
                         f"path, got {given!r}")
