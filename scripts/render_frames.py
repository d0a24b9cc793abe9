"""Render one mid-episode frame of each env to ``results/ball_frame.png`` and ``results/goalie_frame.png``.

Usage: ``python scripts/render_frames.py [--out-dir results] [--seed 3]``. Each env runs an episode
with its scripted policy (:mod:`eqsb3_envs.scripted`) once to learn its length, then replays it
with the same seed and renders the frame at that fraction of it.
"""

import argparse
from pathlib import Path

import gymnasium as gym

from eqsb3.report import pyplot
from eqsb3_envs.scripted import Policy, ball_scripted_policy, goalie_scripted_policy


def run_episode(env: gym.Env, policy: Policy, seed: int, max_steps: float = float("inf")) -> int:
    """Reset with ``seed`` and step ``policy`` until the episode ends or ``max_steps``; return the steps."""
    obs, _ = env.reset(seed=seed)
    steps, done = 0, False
    while not done and steps < max_steps:
        obs, _, terminated, truncated, _ = env.step(policy(obs))
        steps, done = steps + 1, terminated or truncated
    return steps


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
        env = gym.make(env_id, render_mode="rgb_array")
        run_episode(env, policy, args.seed, max(1, int(fraction * run_episode(env, policy, args.seed))))
        frame = env.render()
        env.close()
        pyplot().imsave(args.out_dir / name, frame)
        print(f"{env_id}: {frame.shape} frame -> {args.out_dir / name}")  # type: ignore[union-attr]


if __name__ == "__main__":
    main()
