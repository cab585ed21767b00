"""Procedural terrains of the thesis' track: specs, geometry, layouts, scene building."""

from sim.terrain.build import build_arena
from sim.terrain.layout import Course, LayoutError, PatchMap, Segment, load_layout
from sim.terrain.spec import SPECS, TERRAIN_TYPES, spec_for

__all__ = ["build_arena", "Course", "PatchMap", "Segment", "LayoutError", "load_layout", "SPECS",
           "TERRAIN_TYPES", "spec_for"]
