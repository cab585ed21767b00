"""A costmap in the files planners, GIS tools and people read.

- **ROS nav2** ``map_server`` maps, ``mode: scale``: CoT from ``scale.low`` to
  ``scale.high`` maps linearly onto occupancy levels 0..99 (``level = rint(99 (CoT - low)
  / (high - low))``, clipped), written as the gray value ``255 (100 - level) / 100``
  (nav2's own ``map_saver`` rule), with ``free_thresh: 0`` and ``occupied_thresh: 1`` so
  that ``map_server`` reads the level back unchanged (occupancy ``1 - gray / 255``).
  ``nav2.png`` (gray + alpha) marks unknown cells transparent, which is how nav2 encodes
  unknown in scale mode; ``nav2.pgm`` cannot (no alpha, nav2's saver warns so itself), and
  writes unknown cells as level 100, lethal. In nav2's static layer set
  ``trinary_costmap: false`` to keep the graded levels. The scale is in each YAML's
  comments and in ``nav2_scale.json``.
- **GeoTIFF** (``costmap.tif``, float32, one band per layer, nodata -9999): the arena's
  metric x/y in its geotransform and a local engineering CRS (metres). Needs rasterio
  (``pip install "cotbench[maps]"``).
- **A picture** (``costmap.png``): the aerial scan's colour mosaic, the CoT layer over it
  with a colour bar, the true terrain outlines, and any paths.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from cotbench.maps.costmap import Costmap, CellGrid

NAV2_LEVELS = 100  # CoT maps onto 0..99; 100 is lethal
NODATA = -9999.0
LOCAL_CRS_WKT = ('LOCAL_CS["cotbench arena",LOCAL_DATUM["arena",0],UNIT["metre",1],'
                 'AXIS["x",EAST],AXIS["y",NORTH]]')


@dataclass(frozen=True)
class CostScale:
    """CoT ``low`` -> level 0, ``high`` -> level 99."""

    low: float
    high: float

    @classmethod
    def of(cls, costmap: Costmap) -> CostScale:
        known = costmap.cot[costmap.known]
        low, high = (float(known.min()), float(known.max())) if known.size else (0.0, 1.0)
        return cls(low, high if high > low else low + 1.0)

    def level(self, cot: np.ndarray) -> np.ndarray:
        scaled = (np.asarray(cot, float) - self.low) / (self.high - self.low) * (NAV2_LEVELS - 1)
        return np.clip(np.rint(scaled), 0, NAV2_LEVELS - 1).astype(np.int16)

    def cot(self, level: np.ndarray) -> np.ndarray:
        return self.low + np.asarray(level, float) / (NAV2_LEVELS - 1) * (self.high - self.low)

    @property
    def level_width(self) -> float:
        """CoT per level."""
        return (self.high - self.low) / (NAV2_LEVELS - 1)


def _gray(level: np.ndarray) -> np.ndarray:
    return np.rint(255.0 * (NAV2_LEVELS - level) / NAV2_LEVELS).astype(np.uint8)


def _nav2_yaml(image: str, grid: CellGrid, scale: CostScale, unknown: str) -> str:
    return (f"# cotbench costmap: predicted Cost of Transport as nav2 occupancy levels (mode: scale)\n"
            f"# level = rint(99 * (CoT - {scale.low:.6g}) / ({scale.high:.6g} - {scale.low:.6g})), clipped to 0..99;\n"
            f"# CoT = {scale.low:.6g} + level * {scale.level_width:.6g}; {unknown}\n"
            f"# nav2 static layer: trinary_costmap: false keeps the levels\n"
            f"image: {image}\nmode: scale\nresolution: {grid.cell_m:.6g}\n"
            f"origin: [{grid.origin_m[0]:.6g}, {grid.origin_m[1]:.6g}, 0.0]\n"
            f"negate: 0\noccupied_thresh: 1.0\nfree_thresh: 0.0\n")


def write_nav2(costmap: Costmap, folder: str | Path, scale: CostScale | None = None) -> list[Path]:
    """``nav2.yaml`` + ``nav2.png`` (unknown transparent), ``nav2_pgm.yaml`` + ``nav2.pgm``
    (unknown lethal) and ``nav2_scale.json``; rows flipped so image row 0 is the highest y."""
    folder = Path(folder)
    scale = scale or CostScale.of(costmap)
    level = np.where(costmap.known, scale.level(np.nan_to_num(costmap.cot)), NAV2_LEVELS)[::-1]
    gray, alpha = _gray(level), np.where(level < NAV2_LEVELS, 255, 0).astype(np.uint8)[..., None]
    written = []
    png, pgm = folder / "nav2.png", folder / "nav2.pgm"
    bgra = np.concatenate([np.repeat(gray[..., None], 3, axis=2), alpha], axis=2)
    for path, image in ((png, bgra), (pgm, gray)):
        if not cv2.imwrite(str(path), image):
            raise OSError(f"could not write {path}")
        written.append(path)
    for name, image, unknown in (("nav2.yaml", png.name, "unknown cells are transparent (nav2: unknown, -1)"),
                                 ("nav2_pgm.yaml", pgm.name, "unknown cells are level 100 (lethal): PGM has no alpha")):
        (folder / name).write_text(_nav2_yaml(image, costmap.grid, scale, unknown))
        written.append(folder / name)
    doc = {"low_cot": scale.low, "high_cot": scale.high, "levels": NAV2_LEVELS, "cot_per_level": scale.level_width,
           "rule": "level = clip(rint(99 (CoT - low_cot) / (high_cot - low_cot)), 0, 99); 100 = unknown (PGM)"}
    (folder / "nav2_scale.json").write_text(json.dumps(doc, indent=1))
    return [*written, folder / "nav2_scale.json"]


def write_geotiff(costmap: Costmap, path: str | Path) -> Path:
    """Every layer as a float32 band (row 0 at the highest y), nodata ``NODATA``."""
    try:
        import rasterio
        from rasterio.crs import CRS
        from rasterio.transform import from_origin
    except ImportError:
        raise RuntimeError('GeoTIFF export needs rasterio: pip install "cotbench[maps]"') from None
    path = Path(path)
    layers = costmap.layers()
    g = costmap.grid
    _, _, _, top = g.extent_m()
    profile = {"driver": "GTiff", "height": g.shape[0], "width": g.shape[1], "count": len(layers),
               "dtype": "float32", "nodata": NODATA, "transform": from_origin(g.origin_m[0], top, g.cell_m, g.cell_m),
               "crs": CRS.from_wkt(LOCAL_CRS_WKT)}
    with rasterio.open(path, "w", **profile) as dst:
        for band, (name, values) in enumerate(layers.items(), start=1):
            values = np.asarray(values, np.float32)
            dst.write(np.where(np.isfinite(values), values, NODATA)[::-1], band)
            dst.set_band_description(band, name)
    return path


def write_picture(costmap: Costmap, path: str | Path, labels: tuple[np.ndarray, dict] | None = None,
                  paths: dict[str, np.ndarray] | None = None, title: str = "") -> Path:
    """The costmap over the aerial mosaic, the terrain outlines (``labels``, by default the
    costmap's own) and ``paths`` (name -> (n, 2) waypoints, m)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from skimage.segmentation import find_boundaries

    path = Path(path)
    labels = labels if labels is not None else costmap.terrain_labels()
    fig, ax = plt.subplots(figsize=(7, 5.5), dpi=120)
    ax.imshow(costmap.rgb, origin="lower", extent=costmap.grid.extent_m(), interpolation="nearest")
    shown = ax.imshow(np.ma.masked_invalid(costmap.cot), origin="lower", extent=costmap.grid.extent_m(),
                      cmap="magma", alpha=0.6, interpolation="nearest")
    fig.colorbar(shown, ax=ax, label="predicted CoT")
    if labels is not None:
        ids, georef = labels
        x0, y0 = georef["origin_m"]
        res = georef["resolution_m"]
        edges = find_boundaries(ids, mode="inner")
        ax.contour(edges.astype(float), levels=[0.5], colors="cyan", linewidths=0.6, origin="lower",
                   extent=(x0, x0 + ids.shape[1] * res, y0, y0 + ids.shape[0] * res))
    for (name, xy), colour in zip((paths or {}).items(), ("lime", "white", "deepskyblue", "orange")):
        ax.plot(xy[:, 0], xy[:, 1], "-", color=colour, lw=1.6, label=name)
    if paths:
        ax.legend(loc="upper right", fontsize=7)
    ax.set(xlabel="x (m)", ylabel="y (m)", title=title or "predicted Cost of Transport")
    ax.set_aspect("equal")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
