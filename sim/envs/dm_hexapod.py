"""The same locomotion task behind DeepMind's ``dm_env`` interface.

    env = sim.envs.dm_hexapod.load("walk", terrain="blocks")
    timestep = env.reset()
"""

from __future__ import annotations

import dm_env
import numpy as np
from dm_env import specs

from sim.envs.core import STATE_SIZE, HexapodTask, TaskConfig

TASKS = ("walk",)


class HexapodWalk(dm_env.Environment):
    """Walk along +x; reward = forward velocity - energy per distance + alive bonus, as
    in ``HexapodTerrain-v0``. Episodes end (discount 0) when the torso tips over, and are
    cut (discount 1) after ``time_limit_steps``."""

    def __init__(self, config: TaskConfig, time_limit_steps: int = 1000, seed: int | None = None) -> None:
        self._task = HexapodTask(config)
        self._rng = np.random.default_rng(seed)
        self._limit = time_limit_steps
        self._steps = 0
        self._reset_next = True

    def reset(self) -> dm_env.TimeStep:
        self._steps, self._reset_next = 0, False
        return dm_env.restart(self._observation(self._task.reset(self._rng)))

    def step(self, action) -> dm_env.TimeStep:
        if self._reset_next:
            return self.reset()
        state, terms, fallen = self._task.step(np.asarray(action))
        self._steps += 1
        reward = terms["reward_forward"] + terms["reward_energy"] + terms["reward_healthy"]
        obs = self._observation(state)
        if fallen:
            self._reset_next = True
            return dm_env.termination(reward, obs)
        if self._steps >= self._limit:
            self._reset_next = True
            return dm_env.truncation(reward, obs)
        return dm_env.transition(reward, obs)

    def _observation(self, state: np.ndarray) -> dict[str, np.ndarray]:
        return {"state": state, "power_w": np.array(self._task.power_w)}

    def observation_spec(self):
        return {
            "state": specs.Array((STATE_SIZE,), np.float64, name="state"),
            "power_w": specs.Array((), np.float64, name="power_w"),
        }

    def action_spec(self):
        n = self._task.config.action_size
        return specs.BoundedArray((n,), np.float64, -np.ones(n), np.ones(n), name="action")


def load(task: str = "walk", terrain: str = "flat", seed: int | None = None, **config) -> HexapodWalk:
    """A task by name on one terrain type (``config``: other :class:`TaskConfig` fields)."""
    if task not in TASKS:
        raise ValueError(f"unknown task {task!r}; expected one of {', '.join(TASKS)}")
    time_limit = config.pop("time_limit_steps", 1000)
    return HexapodWalk(TaskConfig(terrains=(terrain,), **config), time_limit_steps=time_limit, seed=seed)
