"""Hand-written policies for the two tasks and a seeded evaluation helper.

They are the paper's "natural hand-designed solutions" (sections 3.2 and 4.2) and serve
as references for what a learned policy should reach:

- :func:`ball_scripted_policy`: ball on the left, go left; on the right, go right;
  straight ahead, go straight.
- :func:`goalie_scripted_policy`: move so that the ball-goal angle ``x`` stays near 180
  degrees (robot between ball and goal), fast when far from it, slow when near.
"""

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt

import eqsb3_envs  # noqa: F401  (registers the env ids)

Policy = Callable[[npt.NDArray[np.float32]], int]

# Action indices (both envs order their five actions from leftmost to rightmost).
BALL_TURN_LEFT, BALL_FORWARD_LEFT, BALL_FORWARD, BALL_FORWARD_RIGHT, BALL_TURN_RIGHT = range(5)
GOALIE_LEFT_FAST, GOALIE_LEFT_SLOW, GOALIE_STOP, GOALIE_RIGHT_SLOW, GOALIE_RIGHT_FAST = range(5)


def ball_scripted_policy(
    obs: npt.NDArray[np.float32], dead_band: float = 0.1, turn_threshold: float = 0.5
) -> int:
    """Steer toward the ball seen at image position ``obs[0]`` (-1 left edge, +1 right edge).

    ``|obs[0]| <= dead_band``: forward; ``dead_band < |obs[0]| <= turn_threshold``: forward-left
    or forward-right; beyond ``turn_threshold`` (including a ball out of view, held at the
    edge): turn in place toward it.
    """
    image_x = float(obs[0])
    if image_x < -turn_threshold:
        return BALL_TURN_LEFT
    if image_x < -dead_band:
        return BALL_FORWARD_LEFT
    if image_x > turn_threshold:
        return BALL_TURN_RIGHT
    if image_x > dead_band:
        return BALL_FORWARD_RIGHT
    return BALL_FORWARD


def goalie_scripted_policy(
    obs: npt.NDArray[np.float32], band_deg: float = 4.0, fast_beyond_deg: float = 12.0
) -> int:
    """Keep the ball-goal angle ``x = obs[0]`` at 180 degrees.

    ``x < 180`` means the ball is on the goalie's left (see :class:`eqsb3_envs.goalie.GoalieEnv`),
    so the goalie moves left; ``x > 180``, right. Within ``band_deg`` of 180 it stops; beyond
    ``fast_beyond_deg`` it moves fast, in between slowly.
    """
    error = float(obs[0]) - 180.0
    if error < -fast_beyond_deg:
        return GOALIE_LEFT_FAST
    if error < -band_deg:
        return GOALIE_LEFT_SLOW
    if error > fast_beyond_deg:
        return GOALIE_RIGHT_FAST
    if error > band_deg:
        return GOALIE_RIGHT_SLOW
    return GOALIE_STOP


def goalie_stop_policy(obs: npt.NDArray[np.float32]) -> int:
    """The baseline that never moves."""
    return GOALIE_STOP


def make_random_policy(n_actions: int = 5, seed: int | None = None) -> Policy:
    """A uniformly random policy with its own seeded generator."""
    rng = np.random.default_rng(seed)

    def policy(obs: npt.NDArray[np.float32]) -> int:
        return int(rng.integers(n_actions))

    return policy


def evaluate_scripted(
    env_id: str,
    policy: Policy,
    n_episodes: int = 200,
    seed: int = 0,
    env_kwargs: dict[str, Any] | None = None,
) -> dict[str, float]:
    """Run ``policy`` for ``n_episodes`` episodes of ``gym.make(env_id, **env_kwargs)``.

    Episode ``i`` is reset with ``seed + i``, so two policies evaluated with the same
    ``seed`` face the same placements (common random numbers). An episode counts as a
    success when its last ``info["is_success"]`` is true.

    Returns a dict with ``success_rate``, ``mean_steps_to_goal`` (mean length of the
    successful episodes, ``nan`` if none), ``mean_episode_length``, ``mean_return``,
    ``truncated_rate``, ``n_episodes``, and, for envs that report them, ``saved_rate`` and
    ``conceded_rate`` (goalie).
    """
    if n_episodes <= 0:
        raise ValueError(f"n_episodes must be positive, got {n_episodes}")
    env = gym.make(env_id, **(env_kwargs or {}))
    lengths: list[int] = []
    success_lengths: list[int] = []
    returns: list[float] = []
    n_truncated = n_saved = n_conceded = 0
    reports_saves = False
    try:
        for episode in range(n_episodes):
            obs, info = env.reset(seed=seed + episode)
            total, steps = 0.0, 0
            terminated = truncated = False
            while not (terminated or truncated):
                obs, reward, terminated, truncated, info = env.step(policy(obs))
                total += float(reward)
                steps += 1
            lengths.append(steps)
            returns.append(total)
            n_truncated += int(truncated and not terminated)
            if info.get("is_success", False):
                success_lengths.append(steps)
            if "saved" in info:
                reports_saves = True
                n_saved += int(info["saved"])
                n_conceded += int(info["goal_conceded"])
    finally:
        env.close()
    result: dict[str, float] = {
        "success_rate": len(success_lengths) / n_episodes,
        "mean_steps_to_goal": float(np.mean(success_lengths)) if success_lengths else float("nan"),
        "mean_episode_length": float(np.mean(lengths)),
        "mean_return": float(np.mean(returns)),
        "truncated_rate": n_truncated / n_episodes,
        "n_episodes": float(n_episodes),
    }
    if reports_saves:
        result["saved_rate"] = n_saved / n_episodes
        result["conceded_rate"] = n_conceded / n_episodes
    return result
