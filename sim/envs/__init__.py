"""Environments: ``HexapodTerrain-v0`` (gymnasium) and a dm_env task over the same physics."""

import gymnasium

gymnasium.register(
    id="HexapodTerrain-v0",
    entry_point="sim.envs.hexapod_terrain:HexapodTerrainEnv",
    max_episode_steps=1000,
)
