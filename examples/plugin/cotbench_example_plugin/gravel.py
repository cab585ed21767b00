"""A terrain: gravel, small rigid stones bedded in a layer of loose sand on the floor.

The stones are a field of 4 cm granite blocks (``Blocks`` on a 6 cm pitch, tops 8-14 mm
above the floor, rugged); the sand fills between them to 10 mm as a soft layer (Bekker-
Wong and Janosi-Hanamoto: SCM's set). Parameters, with units and sources:

- sand: k_phi 0.2e6 N/m^(n+2), k_c 0, n 1.1, cohesion 0 Pa, friction 30 deg, Janosi K
  0.01 m, unloading stiffness 4e7 Pa/m, damping 3e4 Pa s/m: Project Chrono's SCM demos'
  loose granular soil (``SCMTerrain::SetSoilParameters`` in ``demo_VEH_SCM`` and the Viper
  rover demos); friction drawn in 28-32 deg (dry sand 28 deg: Wong, *Theory of Ground
  Vehicles*, 4th ed., Table 2.3).
- sand on PVC: friction 0.4-0.5 (grains rolling between the layer and the floor; an
  assumption, between the fabric's 0.35 and the turf backing's 0.65).
- rubber on granite: friction 0.6-0.7 (rubber on dry rough stone, engineering tables'
  0.6-0.8; the blocks' rubber-on-varnished-wood is 0.5-0.6).
"""

from __future__ import annotations

from sim.terrain import TerrainType
from sim.terrain.spec import Blocks, Contact, Layer, Look, Range, SoilSpec, TerrainSpec

SAND = SoilSpec(bekker_kphi=Range(0.2e6, 0.2e6), bekker_n=1.1, elastic_k_pa_m=4.0e7, damping_pa_s_m=3.0e4,
                cohesion_pa=0.0, friction_deg=Range(28.0, 32.0), janosi_m=0.01)
STONES = Blocks(pitch_m=0.06, gap_m=0.02, base_height_m=Range(0.010, 0.012), plateau_amplitude_m=Range(0.001, 0.002),
                rugged_amplitude_m=Range(0.002, 0.003), rugged_fraction=Range(0.5, 0.8),
                height_limits_m=(0.008, 0.014), top_slope_deg=Range(0.0, 20.0),
                contact=Contact(friction=Range(0.6, 0.7)), look=Look((0.55, 0.55, 0.53), "pvc"))

GRAVEL = TerrainType(
    "gravel", 64,
    TerrainSpec("gravel", layer=Layer(0.010, SAND, Contact(friction=Range(0.4, 0.5)), Look((0.76, 0.68, 0.50), "pvc")),
                blocks=STONES),
    "small rigid stones bedded in 10 mm of loose sand on the floor", "#b8a07a")
