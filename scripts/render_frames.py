"""Render one mid-episode frame of each env to ``results/ball_frame.png`` and ``results/goalie_frame.png``.

Usage: ``python scripts/render_frames.py [--out-dir results] [--seed 3]``. Each env runs an
episode with its scripted policy (from :mod:`eqsb3_envs.scripted`) once to learn its length, then
replays it with the same seed and renders the frame halfway through.
"""

import argparse
from pathlib import Path

import gymnasium as gym
import matplotlib
import numpy as np
import numpy.typing as npt

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from eqsb3_envs.scripted import Policy, ball_scripted_policy, goalie_scripted_policy


def _run(env: gym.Env, policy: Policy, seed: int, max_steps: int | None) -> int:
    """Reset with ``seed`` and step ``policy`` until the episode ends or ``max_steps``; return the steps."""
    obs, _ = env.reset(seed=seed)
    steps = 0
    while max_steps is None or steps < max_steps:
        obs, _, terminated, truncated, _ = env.step(policy(obs))
        steps += 1
        if terminated or truncated:
            break
    return steps


def mid_episode_frame(env_id: str, policy: Policy, seed: int, fraction: float = 0.5) -> npt.NDArray[np.uint8]:
    """The ``rgb_array`` frame ``fraction`` of the way through the seeded scripted episode."""
    env = gym.make(env_id, render_mode="rgb_array")
    try:
        length = _run(env, policy, seed, None)
        _run(env, policy, seed, max(1, int(fraction * length)))
        frame = env.render()
    finally:
        env.close()
    assert frame is not None
    return frame


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", type=Path, default=Path(__file__).resolve().parents[1] / "results")
    parser.add_argument("--seed", type=int, default=3)
    args = parser.parse_args()
    args.out_dir.mkdir(parents=True, exist_ok=True)
    for env_id, policy, name, fraction in (
        ("eqsb3/BallChase-v0", ball_scripted_policy, "ball_frame.png", 0.3),
        ("eqsb3/Goalie-v0", goalie_scripted_policy, "goalie_frame.png", 0.5),
    ):
        frame = mid_episode_frame(env_id, policy, args.seed, fraction)
        path = args.out_dir / name
        plt.imsave(path, frame)
        print(f"{env_id}: {frame.shape} frame -> {path}")


if __name__ == "__main__":
    main()
