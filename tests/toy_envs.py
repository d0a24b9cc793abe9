"""Small deterministic-or-seeded environments for testing EQ against hand computations."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces


class WalkEnv(gym.Env[np.ndarray, np.int64]):
    """A point in the unit square moved by 5 actions; reaching the top-right corner pays 1.

    Actions: 0 left, 1 down, 2 stay, 3 up, 4 right, each of length ``step`` plus Gaussian
    noise. Observation: the position, a float32 Box [0, 1]^2. Reward 1 and ``terminated`` when
    both coordinates exceed ``goal``; a ``TimeLimit`` (``max_steps``) truncates.
    """

    metadata = {"render_modes": []}  # noqa: RUF012

    def __init__(self, step: float = 0.1, noise: float = 0.02, goal: float = 0.8) -> None:
        self.observation_space = spaces.Box(0.0, 1.0, shape=(2,), dtype=np.float32)
        self.action_space = spaces.Discrete(5)
        self.step_size, self.noise, self.goal = step, noise, goal
        self.pos = np.zeros(2)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self.pos = self.np_random.uniform(0.0, 0.5, size=2)
        return self.pos.astype(np.float32), {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        moves = np.array([[-1, 0], [0, -1], [0, 0], [0, 1], [1, 0]], dtype=np.float64)
        self.pos = np.clip(
            self.pos + self.step_size * moves[int(action)] + self.noise * self.np_random.normal(size=2), 0, 1
        )
        done = bool(np.all(self.pos > self.goal))
        return self.pos.astype(np.float32), float(done), done, False, {"is_success": done}


def make_walk(max_steps: int = 30, **kwargs: Any) -> gym.Env:
    """A :class:`WalkEnv` under a ``TimeLimit``, so episodes end both ways."""
    return gym.wrappers.TimeLimit(WalkEnv(**kwargs), max_episode_steps=max_steps)


class ScriptedObsEnv(gym.Env[np.ndarray, np.int64]):
    """Emits a fixed sequence of 1-D observations and rewards, whatever the action.

    ``observations[0]`` is the reset observation; step ``t`` returns ``observations[t + 1]``
    and ``rewards[t]``; the last step is terminal when ``terminal`` is set.
    """

    metadata = {"render_modes": []}  # noqa: RUF012

    def __init__(
        self,
        observations: list[float],
        rewards: list[float],
        terminal: bool = False,
        n_actions: int = 2,
        high: float = 2.0,
    ) -> None:
        self.observation_space = spaces.Box(-high, high, shape=(1,), dtype=np.float32)
        self.action_space = spaces.Discrete(n_actions)
        self.observations, self.rewards, self.terminal = observations, rewards, terminal
        self.t = 0
        self.actions: list[int] = []

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self.t = 0
        return np.array([self.observations[0]], dtype=np.float32), {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        self.actions.append(int(action))
        reward = self.rewards[self.t]
        self.t += 1
        last = self.t >= len(self.rewards)
        obs = np.array([self.observations[self.t]], dtype=np.float32)
        return obs, reward, last and self.terminal, last and not self.terminal, {}


class Recorder(gym.Wrapper):
    """Appends every transition ``(x, a, r, x', terminated, truncated)`` to a shared list."""

    def __init__(self, env: gym.Env, log: list[tuple]) -> None:
        super().__init__(env)
        self.log = log
        self._obs: np.ndarray | None = None

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict]:
        obs, info = self.env.reset(**kwargs)
        self._obs = obs
        return obs, info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.log.append((self._obs, int(action), float(reward), obs, terminated, truncated))
        self._obs = obs
        return obs, reward, terminated, truncated, info
