"""Build a MuJoCo scene (robot + terrain + lighting) from a layout and a seed.

Every random draw comes from ``np.random.SeedSequence(seed)``: one child stream per
patch (its geometry and contact values), one for textures, one for lighting. The
returned record holds every drawn value and goes into episode metadata.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from sim.robot import SCENE_XML
from sim.terrain.geometry import block_field, cover_prisms, fabric_folds
from sim.terrain.layout import Course, Layout, Patch
from sim.terrain.lighting import Lighting
from sim.terrain.spec import Look, spec_for
from sim.terrain.textures import SIZE_PX, texture

_TEXREPEAT_PER_M = 2.0  # 2-D textures repeat twice per metre
_WALL_THICKNESS_M = 0.02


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


def _contact(geom: mujoco.MjsGeom, contact: dict[str, Any]) -> None:
    geom.friction = [contact["friction"], 0.005, 0.0001]
    geom.solref = contact["solref"]
    geom.solimp = contact["solimp"]
    geom.priority = 1  # the terrain's friction and softness, not the foot's, set the contact
    geom.condim = 3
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

    def box(self, centre, half_size, contact: dict, material: str) -> None:
        g = self.spec.worldbody.add_geom(name=self.name("box"), type=mujoco.mjtGeom.mjGEOM_BOX, pos=centre,
                                         size=half_size, material=material)
        _contact(g, contact)

    def prism(self, vertices: np.ndarray, contact: dict, material: str, prefix: str) -> None:
        mesh = self.spec.add_mesh(name=self.name(f"{prefix}_mesh"), uservert=vertices.ravel().tolist())
        g = self.spec.worldbody.add_geom(name=self.name(prefix), type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mesh.name,
                                         material=material)
        _contact(g, contact)


def _add_patch(b: _Builder, patch: Patch, rng: np.random.Generator) -> dict[str, Any]:
    ts = spec_for(patch.terrain)
    drawn = ts.draw(rng)
    (x0, x1), (y0, y1) = patch.x_m, patch.y_m
    if x1 - x0 <= 0 or y1 - y0 <= 0:
        return drawn
    cx, cy, hx, hy = (x0 + x1) / 2, (y0 + y1) / 2, (x1 - x0) / 2, (y1 - y0) / 2
    if ts.layer is not None:
        lay = drawn["layer"]
        mat = b.material(ts.layer.look, cube=False)
        t = lay["thickness_m"]
        b.box([cx, cy, t / 2], [hx, hy, t / 2], lay["contact"], mat)
        folds = fabric_folds(patch.x_m, patch.y_m, lay, rng)
        for fold in folds:
            g = b.spec.worldbody.add_geom(name=b.name("fold"), type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                                          fromto=[*fold.start_m, *fold.end_m], size=[fold.radius_m, 0, 0],
                                          material=mat)
            _contact(g, lay["contact"])
        lay["folds"] = len(folds)
    if ts.blocks is not None:
        field = block_field(patch.x_m, patch.y_m, drawn["blocks"], rng)
        wood = b.material(ts.blocks.look, cube=True)
        for verts in field.prisms():
            b.prism(verts, drawn["blocks"]["contact"], wood, "block")
        drawn["blocks"]["heights_m"] = np.round(field.heights_m, 4).tolist()
        if ts.cover is not None:
            cov = drawn["cover"]
            mat = b.material(ts.cover.look, cube=True)
            for verts in cover_prisms(field, cov["drape"], cov["thickness_m"], drawn["blocks"]["pitch_m"]):
                b.prism(verts, cov["contact"], mat, "cover")
    return drawn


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


def build_scene(layout: Layout, seed: int | np.random.SeedSequence, lighting: Lighting = Lighting()):
    """Robot scene with ``layout`` built in. Returns ``(MjSpec, record)``."""
    seq = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    patches = layout.patches()
    children = seq.spawn(len(patches) + 3)
    tex_rng, light_rng, floor_rng = (np.random.default_rng(s) for s in children[:3])
    spec = mujoco.MjSpec.from_file(str(SCENE_XML))
    b = _Builder(spec, tex_rng)
    floor_contact = spec_for("flat").draw(floor_rng)["floor"]
    floor = spec.geom("floor")
    _contact(floor, floor_contact)
    floor.material = b.material(spec_for("flat").floor_look, cube=False)
    n_before = len(spec.geoms)
    drawn = []
    for patch, child in zip(patches, children[3:]):
        values = _add_patch(b, patch, np.random.default_rng(child))
        drawn.append({"terrain": patch.terrain, "x_m": list(patch.x_m), "y_m": list(patch.y_m), "values": values})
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
    }
    return spec, record
