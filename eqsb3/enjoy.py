"""``python -m eqsb3.enjoy``: watch a trained agent and measure its steps to the goal.

::

    python -m eqsb3.enjoy --run runs/ball_eq/eq_seed0_20250101-120000
    python -m eqsb3.enjoy --run RUN --episodes 20 --stochastic --seed 3
    python -m eqsb3.enjoy --run RUN --episodes 3 --video ball.gif     # or ball.mp4

The model class and the env come from the run's config.yaml; the episodes are measured by
training's protocol (:mod:`eqsb3.evaluation`), greedy or ``--stochastic`` (EQ: eq. 27),
seeded. A model file that cannot be read (or an EQ model holding a pickle, without
``--allow-pickle``) is one line naming the file, exit status 2. ``--video`` records the
``rgb_array`` rendering with imageio (``pip install 'eqsb3[video]'``; .mp4: imageio-ffmpeg).
"""

from __future__ import annotations

import argparse
import importlib.util
import math
from collections.abc import Sequence
from functools import partial
from pathlib import Path

import numpy as np
from gymnasium.wrappers import RenderCollection
from stable_baselines3.common.env_util import make_vec_env

from eqsb3.config import Config, ConfigError, load_config, resolve_algorithm, vec_normalize_kwargs
from eqsb3.eq import EQ
from eqsb3.evaluation import evaluate
from eqsb3.schema import PositiveInt, cli_error, convert, one_line, run_cli
from eqsb3.serialization import LOAD_ERRORS
from eqsb3.train import load_statistics

PROG = "eqsb3.enjoy"
VIDEO_FORMATS = (".gif", ".mp4")


def check_video_support(path: str) -> None:
    """:raises ConfigError: when ``--video PATH`` has another extension or imageio is missing"""
    suffix = Path(path).suffix.lower()
    if suffix not in VIDEO_FORMATS:
        raise ConfigError("--video", f"expected a .gif or .mp4 file, found {path!r}")
    needed = ["imageio"] + (["imageio_ffmpeg"] if suffix == ".mp4" else [])
    for module in needed:
        if importlib.util.find_spec(module) is None:
            install = "pip install 'eqsb3[video]'"
            raise ConfigError("--video", f"expected {module} to be installed for {suffix} videos: {install}")


def write_video(path: str | Path, frames: Sequence[np.ndarray], fps: int) -> None:
    """Write frames as a GIF (imageio's pillow plugin) or an MP4 (imageio-ffmpeg)."""
    import imageio.v3 as iio

    path, video = Path(path), np.stack(frames)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix.lower() == ".gif":
        iio.imwrite(path, video, extension=".gif", duration=int(1000 / fps), loop=0)
        return
    h, w = video.shape[1:3]  # H.264 with yuv420p needs even sides: repeat the last row / column if odd
    video = np.pad(video, ((0, 0), (0, h % 2), (0, w % 2), (0, 0)), mode="edge")
    iio.imwrite(path, video, extension=".mp4", fps=fps, macro_block_size=1)


def load_run(run_dir: str | Path) -> Config:
    """The config of a run folder (:raises ConfigError: when it has none)."""
    path = Path(run_dir) / "config.yaml"
    if not path.is_file():
        raise ConfigError("--run", f"expected a run folder with a config.yaml, found {str(run_dir)!r}")
    return load_config(str(path))


def build_parser() -> argparse.ArgumentParser:
    """The command-line parser of ``python -m eqsb3.enjoy``."""
    parser = argparse.ArgumentParser(
        prog=PROG, description="Run a trained agent and print its steps to the goal."
    )
    parser.add_argument("--run", required=True, help="a run folder written by python -m eqsb3.train")
    parser.add_argument("--model", help="the model file (default: <run>/model.zip; a checkpoint works too)")
    parser.add_argument("--episodes", type=int, default=5, help="episodes to run (default: 5)")
    help_stochastic = "the algorithm's stochastic rule (EQ: Boltzmann, eq. 27), seeded (default: greedy)"
    parser.add_argument("--stochastic", action="store_true", help=help_stochastic)
    parser.add_argument("--seed", type=int, default=0, help="seed of the placements and draws (default: 0)")
    parser.add_argument("--video", metavar="FILE", help="record the episodes to a .gif or .mp4 file")
    parser.add_argument("--fps", type=int, default=10, help="video frames per second (default: 10)")
    pickle_help = "EQ: also load a model saved in SB3's pickled format; unpickling runs any code the file "
    pickle_help += "holds, so only for a file you trust"
    parser.add_argument("--allow-pickle", action="store_true", help=pickle_help)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``python -m eqsb3.enjoy`` (exit status 2 on a usage error or an unreadable model)."""
    args = build_parser().parse_args(argv)
    try:
        convert(args.episodes, PositiveInt, "--episodes")
        if args.video is not None:
            check_video_support(args.video)
        config = load_run(args.run)
        model_path = Path(args.model) if args.model else Path(args.run) / "model.zip"
        if not model_path.is_file():
            raise ConfigError("--model", f"expected a model .zip, found no file {str(model_path)!r}")
        algo_cls = resolve_algorithm(config.algo.name)
        try:
            extra = {"allow_pickle": True} if args.allow_pickle and issubclass(algo_cls, EQ) else {}
            model = algo_cls.load(model_path, device=config.algo.device, **extra)
        except LOAD_ERRORS as exc:
            text = one_line(exc)
            text = text if text.startswith(str(model_path)) else f"{model_path}: {text}"
            raise ConfigError("--model", f"expected a readable model file, found {text}") from None
        wrapper = partial(RenderCollection, pop_frames=False, reset_clean=False) if args.video else None
        env = make_vec_env(config.env.id, 1, args.seed, wrapper_class=wrapper, env_kwargs=config.env.kwargs)
        if vec_normalize_kwargs(config) is not None:  # the run's statistics, frozen (as RL Zoo's enjoy)
            env = load_statistics(model_path, env, "--model")
            env.training = env.norm_reward = False
    except ConfigError as exc:
        return cli_error(PROG, exc)
    rule = "stochastic" if args.stochastic else "greedy"
    try:
        result = evaluate(model, env, n_episodes=args.episodes, rule=rule, seed=args.seed)
        # every reset and step (make_vec_env renders rgb_array), but the last reset's: an unplayed episode
        frames: list[np.ndarray] = env.envs[0].render()[:-1] if args.video else []  # type: ignore[attr-defined]
    finally:
        env.close()
    success = "" if math.isnan(result.success_rate) else f", success {100 * result.success_rate:.0f}%"
    print(
        f"{PROG}: {args.run} ({config.algo.name}, {model_path.name}): {result.n_episodes} episodes, {rule}: "
        f"mean steps to the goal {result.mean_steps_to_goal:.1f}{success}"
    )
    print("  episode lengths: " + " ".join(str(int(n)) for n in result.episode_lengths))
    if args.video is not None:
        write_video(args.video, frames, args.fps)
        print(f"  video: {args.video} ({len(frames)} frames)")
    return 0


if __name__ == "__main__":
    run_cli(main)
