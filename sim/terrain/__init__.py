"""Procedural terrains: the catalogue of types, their specs, geometry, layouts, scene building."""

from sim.terrain.build import build_arena
from sim.terrain.catalogue import TERRAIN_TYPES, TerrainType, spec_for, terrain_type
from sim.terrain.layout import Course, LayoutError, PatchMap, Segment, load_layout

__all__ = ["build_arena", "Course", "PatchMap", "Segment", "LayoutError", "load_layout", "TERRAIN_TYPES",
           "TerrainType", "spec_for", "terrain_type"]
