"""Environments over one physics: ``HexapodTerrain-v0`` (gymnasium) and a dm_control
suite domain (``sim.envs.suite``)."""

import gymnasium

gymnasium.register(
    id="HexapodTerrain-v0",
    entry_point="sim.envs.hexapod_terrain:HexapodTerrainEnv",
    max_episode_steps=1000,
)
