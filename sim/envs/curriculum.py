"""A terrain curriculum for ``HexapodTerrain-v0``: the level moves per reset with the
distance the last episode walked (legged_gym's rule, ``update_terrain_level``).

After an episode that walked more than ``promote_fraction`` of the segment the level
goes up one; after one that walked less than ``demote_fraction`` of what the episode's
duration would cover at ``expected_speed_m_s`` (and was not promoted), it goes down one;
levels are clipped to ``[0, levels - 1]`` and the env's difficulty is
``level / (levels - 1)``. ``info`` carries ``difficulty_level`` at every reset and step.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from sim.envs.core import check_number


class TerrainCurriculum(gym.Wrapper):
    """Wrap a ``HexapodTerrain-v0`` env (any wrappers around it are fine)."""

    def __init__(self, env: gym.Env, levels: int = 10, start_level: int = 0, promote_fraction: float = 0.5,
                 demote_fraction: float = 0.5, expected_speed_m_s: float = 0.015) -> None:
        super().__init__(env)
        whole = [isinstance(v, int) and not isinstance(v, bool) for v in (levels, start_level)]
        if not all(whole) or levels < 2 or not 0 <= start_level < levels:
            raise ValueError(f"need integer levels >= 2 and 0 <= start_level < levels, got {levels!r}, "
                             f"{start_level!r}")
        for name, value in (("promote_fraction", promote_fraction), ("demote_fraction", demote_fraction)):
            check_number(name, value, 0.0, 1.0)
        check_number("expected_speed_m_s", expected_speed_m_s, 1e-4, 1.0)
        self.levels, self.level = levels, start_level
        self.promote_fraction, self.demote_fraction = promote_fraction, demote_fraction
        self.expected_speed_m_s = expected_speed_m_s
        self._distance_m: float | None = None  # of the episode now running
        self._time_s = 0.0

    @property
    def difficulty(self) -> float:
        return self.level / (self.levels - 1)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        if self._distance_m is not None:
            self.level = self._next_level(self._distance_m, self._time_s)
        self.env.unwrapped.set_difficulty(self.difficulty)
        obs, info = self.env.reset(seed=seed, options=options)
        self._distance_m, self._time_s = 0.0, 0.0
        return obs, {**info, "difficulty_level": self.level}

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._distance_m = info["episode_distance_m"]
        self._time_s += self.env.unwrapped.task.control_dt_s
        return obs, reward, terminated, truncated, {**info, "difficulty_level": self.level}

    def _next_level(self, distance_m: float, time_s: float) -> int:
        segment_m = self.env.unwrapped.task.config.segment_length_m
        if distance_m > self.promote_fraction * segment_m:
            return min(self.level + 1, self.levels - 1)
        if distance_m < self.demote_fraction * self.expected_speed_m_s * time_s:
            return max(self.level - 1, 0)
        return self.level
