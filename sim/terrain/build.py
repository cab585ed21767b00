"""Build the arena (terrain, walls, lighting; no robot) of a layout from a seed.

Every random draw comes from ``np.random.SeedSequence(seed)``: one child stream per
patch (its geometry, contact and soil values), one for textures, one for lighting. The
returned record holds every drawn value and goes into episode metadata.

Rigid parts (floor, blocks, walls) are MuJoCo geoms. Each soft layer or cover is a
:class:`~sim.terrain.ground.SoilGrid` (the deformable ground) drawn as a height field
that shows its footprints; the floor or blocks beneath it carry the friction of the
layer's underside, which the feet meet once the layer is compressed. A layout with a
layer lying on the floor (turf, fabric) needs floors of several frictions: there the
floor plane only shows, and each patch lies on a collision tile of its own friction
(tiles cost the collision detection about a fifth more than the plane, so layouts
without such a layer keep the plane).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from sim.terrain.geometry import block_field, cover_surface_m, fabric_folds, layer_surface_m
from sim.terrain.ground import SHOWN_BASE_M, Soil, SoilGrid
from sim.terrain.sheet import Sheet, SheetMechanics
from sim.terrain.layout import Course, Layout, Patch
from sim.terrain.lighting import Lighting
from sim.terrain.catalogue import spec_for
from sim.terrain.materials import BUILT_IN, Materials
from sim.terrain.spec import Look
from sim.terrain.textures import SIZE_PX, texture

ARENA_XML = Path(__file__).resolve().parent / "arena.xml"

_TEXREPEAT_PER_M = 2.0  # 2-D textures repeat twice per metre
_WALL_THICKNESS_M = 0.02
_TILE_DEPTH_M = 0.02  # floor tiles: boxes from z = -depth up to the floor level 0
_SURROUND_M = 3.0  # PVC tiles this wide around the layout
SOIL_CELL_M = 0.004  # deformable-ground grid spacing (at most), m
SHEET_CELL_M = 0.04  # a loose sheet's in-plane grid spacing (at most), m: a few foot diameters
_HIDDEN_GROUP = 3  # collision-only geoms (floor tiles): not rendered by default


def arena_timestep_s() -> float:
    """The physics timestep of every terrain scene (the arena's ``<option timestep>``), s."""
    return float(mujoco.MjSpec.from_file(str(ARENA_XML)).option.timestep)


def _material(spec: mujoco.MjSpec, name: str, look: Look, rng: np.random.Generator, cube: bool) -> str:
    tex = spec.add_texture(
        name=f"{name}_tex",
        type=mujoco.mjtTexture.mjTEXTURE_CUBE if cube else mujoco.mjtTexture.mjTEXTURE_2D,
        width=SIZE_PX,
        height=SIZE_PX * (6 if cube else 1),
        nchannel=3,
    )
    image = texture(look.texture, look.rgb, rng)
    tex.data = (np.tile(image, (6, 1, 1)) if cube else image).tobytes()
    mat = spec.add_material(name=name, texrepeat=[_TEXREPEAT_PER_M, _TEXREPEAT_PER_M], texuniform=True)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = tex.name
    mat.rgba = [1.0, 1.0, 1.0, look.alpha]
    return name


def _contact(geom: mujoco.MjsGeom, contact: dict[str, Any], under_sheet: bool = False) -> None:
    """Set a terrain geom's contact; ``under_sheet``: a loose sheet lies on it, which slides
    over it (``sim.terrain.sheet``), so the rigid contact carries the normal load only."""
    geom.friction = [contact["friction"], 0.005, 0.0001]
    geom.solref = contact["solref"]
    geom.solimp = contact["solimp"]
    geom.priority = 1  # the terrain's friction and softness, not the foot's, set the contact
    geom.condim = 1 if under_sheet else 3
    geom.contype = 1
    geom.conaffinity = 1


class _Builder:
    def __init__(self, spec: mujoco.MjSpec, texture_rng: np.random.Generator) -> None:
        self.spec, self._rng = spec, texture_rng
        self._materials: dict[tuple[str, bool], str] = {}
        self._n = 0

    def material(self, look: Look, cube: bool) -> str:
        key = (look.texture, cube)
        if key not in self._materials:
            self._materials[key] = _material(self.spec, f"terrain_{look.texture}{'_cube' if cube else ''}", look, self._rng, cube)
        return self._materials[key]

    def name(self, prefix: str) -> str:
        self._n += 1
        return f"{prefix}{self._n}"

    def box(self, centre, half_size, contact: dict, material: str = "", group: int = 0,
            under_sheet: bool = False) -> None:
        g = self.spec.worldbody.add_geom(name=self.name("box"), type=mujoco.mjtGeom.mjGEOM_BOX, pos=centre,
                                         size=half_size, material=material, group=group)
        _contact(g, contact, under_sheet)

    def soil_surface(self, grid: SoilGrid, material: str) -> None:
        """A visual-only height field over ``grid`` (filled after compiling: :func:`show_soil`)."""
        name = self.name("soil")
        (x0, x1), (y0, y1) = grid.x_m, grid.y_m
        hfield = self.spec.add_hfield(name=name, nrow=grid.ny, ncol=grid.nx,
                                      size=[(x1 - x0) / 2, (y1 - y0) / 2, max(grid.top_m, 1e-3), SHOWN_BASE_M])
        hfield.userdata = (np.maximum(grid.z0_m, 0.0) / max(grid.top_m, 1e-3)).ravel().tolist()
        geom = self.spec.worldbody.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_HFIELD,
                                            pos=[(x0 + x1) / 2, (y0 + y1) / 2, 0.0], material=material,
                                            contype=0, conaffinity=0)
        geom.hfieldname = hfield.name
        grid.hfield = name

    def prism(self, vertices: np.ndarray, contact: dict, material: str, prefix: str, under_sheet: bool) -> None:
        mesh = self.spec.add_mesh(name=self.name(f"{prefix}_mesh"), uservert=vertices.ravel().tolist())
        g = self.spec.worldbody.add_geom(name=self.name(prefix), type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mesh.name,
                                         material=material)
        _contact(g, contact, under_sheet)


def _soil_grid(patch: Patch, drawn_layer: dict[str, Any], floor: dict[str, Any], surface, base) -> SoilGrid:
    """The deformable ground of a drawn layer or cover lying on a floor of contact ``floor``;
    a loose sheet (``SoilGrid``'s ``sheet_m``) slides over that floor with its friction."""
    soil = Soil(**drawn_layer["soil"])
    if not drawn_layer["loose"]:
        return SoilGrid(patch.x_m, patch.y_m, SOIL_CELL_M, surface, base, soil)
    sheet = Sheet(patch.x_m, patch.y_m, SHEET_CELL_M, SheetMechanics(floor_friction=floor["friction"],
                                                                       **drawn_layer["sheet"]))
    return SoilGrid(patch.x_m, patch.y_m, SOIL_CELL_M, surface, base, soil, sheet_m=drawn_layer["thickness_m"],
                    sheet=sheet)


def _add_patch(b: _Builder, patch: Patch, rng: np.random.Generator, floor_contact: dict, tiled: bool,
               materials: Materials) -> tuple[dict[str, Any], SoilGrid | None]:
    ts = spec_for(patch.terrain, patch.difficulty, materials)
    drawn = ts.draw(rng)
    (x0, x1), (y0, y1) = patch.x_m, patch.y_m
    if x1 - x0 <= 0 or y1 - y0 <= 0:
        return drawn, None
    cx, cy, hx, hy = (x0 + x1) / 2, (y0 + y1) / 2, (x1 - x0) / 2, (y1 - y0) / 2
    if tiled:
        tile = drawn["layer"]["underside"] if ts.layer is not None else floor_contact
        b.box([cx, cy, -_TILE_DEPTH_M / 2], [hx, hy, _TILE_DEPTH_M / 2], tile, group=_HIDDEN_GROUP,
              under_sheet=ts.layer is not None and ts.layer.sheet is not None)
    grid = None
    if ts.layer is not None:
        lay = drawn["layer"]
        folds = fabric_folds(patch.x_m, patch.y_m, lay, rng)
        lay["folds"] = len(folds)
        grid = _soil_grid(patch, lay, lay["underside"], lambda x, y: layer_surface_m(lay["thickness_m"], folds, x, y),
                          lambda x, y: np.zeros_like(x))
        b.soil_surface(grid, b.material(ts.layer.look, cube=False))
    if ts.blocks is not None:
        field = block_field(patch.x_m, patch.y_m, drawn["blocks"], rng)
        wood = b.material(ts.blocks.look, cube=True)
        covered_by_sheet = ts.cover is not None and ts.cover.sheet is not None
        for verts in field.prisms():
            b.prism(verts, drawn["blocks"]["contact"], wood, "block", covered_by_sheet)
        drawn["blocks"]["heights_m"] = np.round(field.heights_m, 4).tolist()
        if ts.cover is not None:
            cov = drawn["cover"]
            grid = _soil_grid(patch, cov, drawn["blocks"]["contact"],
                              lambda x, y: cover_surface_m(field, cov["thickness_m"], x, y), field.top_m)
            b.soil_surface(grid, b.material(ts.cover.look, cube=False))
    return drawn, grid


def _add_walls(b: _Builder, layout: Layout, floor_contact: dict, material: str) -> None:
    (x0, x1), (y0, y1) = layout.bounds_m
    h, t = layout.wall_height_m, _WALL_THICKNESS_M
    sides = [([(x0 + x1) / 2, y0 - t / 2, h / 2], [(x1 - x0) / 2 + t, t / 2, h / 2]),
             ([(x0 + x1) / 2, y1 + t / 2, h / 2], [(x1 - x0) / 2 + t, t / 2, h / 2])]
    if not isinstance(layout, Course):  # patch maps are closed on all sides
        sides += [([x0 - t / 2, (y0 + y1) / 2, h / 2], [t / 2, (y1 - y0) / 2, h / 2]),
                  ([x1 + t / 2, (y0 + y1) / 2, h / 2], [t / 2, (y1 - y0) / 2, h / 2])]
    for centre, half in sides:
        b.box(centre, half, floor_contact, material)


def _light(spec: mujoco.MjSpec, drawn: dict[str, Any]) -> None:
    key = spec.light("key")
    key.diffuse = drawn["diffuse_rgb"]
    key.dir = drawn["direction"]
    key.pos = (-3.0 * np.asarray(drawn["direction"])).tolist()
    spec.visual.headlight.ambient = drawn["ambient_rgb"]
    spec.visual.headlight.diffuse = [0.2, 0.2, 0.2]


def _add_surround(b: _Builder, layout: Layout, floor_contact: dict) -> None:
    """PVC tiles around the layout, so the robot never leaves the collision floor."""
    (x0, x1), (y0, y1) = layout.bounds_m
    w, z = _SURROUND_M, -_TILE_DEPTH_M / 2
    for centre, half in [([x0 - w / 2, (y0 + y1) / 2], [w / 2, (y1 - y0) / 2 + w]),
                         ([x1 + w / 2, (y0 + y1) / 2], [w / 2, (y1 - y0) / 2 + w]),
                         ([(x0 + x1) / 2, y0 - w / 2], [(x1 - x0) / 2, w / 2]),
                         ([(x0 + x1) / 2, y1 + w / 2], [(x1 - x0) / 2, w / 2])]:
        b.box([*centre, z], [*half, _TILE_DEPTH_M / 2], floor_contact, group=_HIDDEN_GROUP)


def build_arena(layout: Layout, seed: int | np.random.SeedSequence, lighting: Lighting = Lighting(),
                materials: Materials = BUILT_IN) -> tuple[mujoco.MjSpec, dict[str, Any], list[SoilGrid]]:
    """The arena of ``layout`` made of ``materials``, no robot (``sim.scene`` attaches one).
    Returns ``(MjSpec, record, soil grids)``; after compiling,
    :func:`sim.terrain.ground.show_soil` fills the soil's height fields."""
    seq = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    patches = layout.patches()
    children = seq.spawn(len(patches) + 3)
    tex_rng, light_rng, floor_rng = (np.random.default_rng(s) for s in children[:3])
    spec = mujoco.MjSpec.from_file(str(ARENA_XML))
    b = _Builder(spec, tex_rng)
    floor_contact = spec_for("flat", materials=materials).draw(floor_rng)["floor"]
    floor = spec.geom("floor")
    floor.material = b.material(spec_for("flat").floor_look, cube=False)
    tiled = any(spec_for(p.terrain).layer is not None for p in patches)
    if not tiled:
        _contact(floor, floor_contact)
    n_before = len(spec.geoms)
    drawn, grids = [], []
    for patch, child in zip(patches, children[3:]):
        values, grid = _add_patch(b, patch, np.random.default_rng(child), floor_contact, tiled, materials)
        drawn.append({"terrain": patch.terrain, "difficulty": patch.difficulty, "x_m": list(patch.x_m),
                      "y_m": list(patch.y_m), "values": values})
        if grid is not None:
            grids.append(grid)
    if tiled:
        _add_surround(b, layout, floor_contact)
    _add_walls(b, layout, floor_contact, floor.material)
    light = lighting.draw(light_rng)
    _light(spec, light)
    record = {
        "seed_entropy": str(seq.entropy),
        "seed_spawn_key": list(seq.spawn_key),
        "floor": floor_contact,
        "patches": drawn,
        "lighting": light,
        "terrain_geoms": len(spec.geoms) - n_before,
        "soil_cell_m": SOIL_CELL_M,
        "sheet_cell_m": SHEET_CELL_M,
    }
    if materials:
        record["materials"] = materials.record()
    return spec, record, grids
