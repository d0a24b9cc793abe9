"""Tests of the shared renderer (envs/render.py), the scripted policies and the evaluation
helper (envs/scripted.py), the package boundaries and scripts/render_frames.py."""

import math
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import eqsb3_envs  # registers the env ids
from eqsb3_envs.render import Canvas
from eqsb3_envs.scripted import (
    ball_scripted_policy,
    evaluate_scripted,
    goalie_scripted_policy,
    goalie_stop_policy,
    make_random_policy,
)

ROOT = Path(__file__).resolve().parents[1]
ENV_IDS = ["eqsb3/BallChase-v0", "eqsb3/Goalie-v0"]


def run_python(code: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300, check=False
    )


# ---- package boundaries and registration ---------------------------------------------------
def test_envs_never_imports_eqsb3() -> None:
    code = (
        "import sys, gymnasium as gym\n"
        "import eqsb3_envs, eqsb3_envs.ball, eqsb3_envs.goalie, eqsb3_envs.render, eqsb3_envs.scripted\n"
        "bad = sorted(m for m in sys.modules if m == 'eqsb3' or m.startswith('eqsb3.'))\n"
        "assert not bad, bad\n"
        "for env_id in ('eqsb3/BallChase-v0', 'eqsb3/Goalie-v0'):\n"
        "    env = gym.make(env_id); env.reset(seed=0); env.step(2)\n"
        "print('ok')\n"
    )
    result = run_python(code)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "ok"


def test_importing_eqsb3_registers_the_envs() -> None:
    code = (
        "import gymnasium as gym\n"
        "import eqsb3\n"
        "for env_id, cls in (('eqsb3/BallChase-v0', 'BallChaseEnv'), ('eqsb3/Goalie-v0', 'GoalieEnv')):\n"
        "    env = gym.make(env_id)\n"
        "    assert type(env.unwrapped).__name__ == cls\n"
        "    assert env.spec.max_episode_steps == 200\n"
        "    env.reset(seed=0); env.step(2)\n"
        "print('ok')\n"
    )
    result = run_python(code)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "ok"


def test_importing_envs_twice_is_harmless() -> None:
    import importlib

    importlib.reload(eqsb3_envs)
    assert gym.spec("eqsb3/BallChase-v0").entry_point == "eqsb3_envs.ball:BallChaseEnv"


# ---- rendering -------------------------------------------------------------------------------
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_render_rgb_array(env_id: str) -> None:
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    assert isinstance(first, np.ndarray)
    assert first.ndim == 3 and first.shape[2] == 3
    assert first.shape[0] > 100 and first.shape[1] > 100
    assert first.dtype == np.uint8
    assert len(np.unique(first.reshape(-1, 3), axis=0)) > 5  # not a blank picture
    for _ in range(5):
        env.step(4)
    second = env.render()
    assert second.shape == first.shape
    assert not np.array_equal(first, second)  # the picture follows the state


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_render_shows_robot_and_ball_colours(env_id: str) -> None:
    from eqsb3_envs import render as draw

    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=2)
    frame = env.render()
    for colour in (draw.ROBOT_BLUE, draw.BALL_ORANGE, draw.FIELD_GREEN):
        assert np.any(np.all(frame == np.array(colour, dtype=np.uint8), axis=-1)), colour


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_render_without_mode_warns_and_returns_none(env_id: str) -> None:
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_human_mode_goes_through_gymnasium_wrapper(env_id: str) -> None:
    # "human" is not native: gym.make wraps the rgb_array render in HumanRendering,
    # which needs pygame (an optional extra, not a project dependency)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        env = gym.make(env_id, render_mode="human")
    assert isinstance(env, gym.wrappers.HumanRendering)
    try:
        import pygame  # noqa: F401
    except ImportError:
        with pytest.raises(gym.error.DependencyNotInstalled):
            env.reset(seed=0)


def test_canvas_shapes_land_where_expected() -> None:
    canvas = Canvas(100, (0.0, 10.0), (0.0, 5.0), background=(0, 0, 0), supersample=1)
    canvas.circle((2.0, 2.5), 1.0, (255, 0, 0))
    canvas.rect(6.0, 1.0, 8.0, 2.0, (0, 255, 0))
    canvas.polygon([(4.0, 4.0), (5.0, 4.0), (4.5, 4.9)], (0, 0, 255))
    canvas.line((0.0, 0.2), (10.0, 0.2), 0.2, (255, 255, 255))
    img = canvas.to_array()
    assert img.shape == (50, 100, 3) and img.dtype == np.uint8
    # pixel (row, col) of world (x, y) is (int((5 - y) * 10), int(x * 10))
    assert tuple(img[25, 20]) == (255, 0, 0)  # circle centre
    assert tuple(img[25, 32]) == (0, 0, 0)  # just outside the circle
    assert tuple(img[35, 70]) == (0, 255, 0)  # inside the rectangle (y = 1.5)
    assert tuple(img[8, 45]) == (0, 0, 255)  # inside the triangle (y = 4.15)
    assert tuple(img[8, 39]) == (0, 0, 0)  # beside the triangle (x = 3.95)
    assert tuple(img[48, 50]) == (255, 255, 255)  # the line at y = 0.2
    assert tuple(img[0, 0]) == (0, 0, 0)


def test_canvas_alpha_clip_and_wedge() -> None:
    canvas = Canvas(40, (-1.0, 1.0), (-1.0, 1.0), background=(0, 0, 0), supersample=1)
    canvas.set_clip((-1.0, -1.0, 0.0, 1.0))  # left half only
    canvas.rect(-1.0, -1.0, 1.0, 1.0, (200, 100, 0), alpha=0.5)
    canvas.set_clip(None)
    canvas.wedge((0.0, 0.0), 0.9, math.radians(-20), math.radians(20), (0, 0, 255))
    img = canvas.to_array()
    assert tuple(img[5, 5]) == (100, 50, 0)  # half-blended, left half
    assert tuple(img[5, 35]) == (0, 0, 0)  # clipped away
    assert tuple(img[20, 30]) == (0, 0, 255)  # inside the wedge, on +x
    assert tuple(img[5, 30]) == (0, 0, 0)  # above the wedge


def test_canvas_rejects_bad_geometry() -> None:
    with pytest.raises(ValueError, match="empty world rectangle"):
        Canvas(10, (1.0, 0.0), (0.0, 1.0))
    with pytest.raises(ValueError, match="must be positive"):
        Canvas(0, (0.0, 1.0), (0.0, 1.0))


def test_render_frames_script(tmp_path: Path) -> None:
    result = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "render_frames.py"), "--out-dir", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    import matplotlib.pyplot as plt

    for name in ("ball_frame.png", "goalie_frame.png"):
        image = plt.imread(tmp_path / name)
        assert image.ndim == 3 and image.shape[0] > 100 and image.shape[1] > 100


# ---- scripted policies -------------------------------------------------------------------
@pytest.mark.parametrize(
    ("image_x", "action"),
    [(-1.0, 0), (-0.6, 0), (-0.3, 1), (-0.05, 2), (0.0, 2), (0.05, 2), (0.3, 3), (0.6, 4), (1.0, 4)],
)
def test_ball_scripted_policy_table(image_x: float, action: int) -> None:
    assert ball_scripted_policy(np.array([image_x, 0.0], dtype=np.float32)) == action


@pytest.mark.parametrize(
    ("x", "action"),
    [
        (95.0, 0),
        (160.0, 0),
        (170.0, 1),
        (178.0, 2),
        (180.0, 2),
        (182.0, 2),
        (190.0, 3),
        (200.0, 4),
        (265.0, 4),
    ],
)
def test_goalie_scripted_policy_table(x: float, action: int) -> None:
    assert goalie_scripted_policy(np.array([x], dtype=np.float32)) == action
    assert goalie_stop_policy(np.array([x], dtype=np.float32)) == 2


def test_random_policy_is_seeded() -> None:
    obs = np.zeros(2, dtype=np.float32)
    a, b = make_random_policy(seed=4), make_random_policy(seed=4)
    seq_a, seq_b = [a(obs) for _ in range(50)], [b(obs) for _ in range(50)]
    assert seq_a == seq_b
    assert set(seq_a) == set(range(5))


# ---- evaluation helper ----------------------------------------------------------------------
def test_evaluate_scripted_is_deterministic_and_complete() -> None:
    first = evaluate_scripted("eqsb3/BallChase-v0", ball_scripted_policy, n_episodes=20, seed=3)
    again = evaluate_scripted("eqsb3/BallChase-v0", ball_scripted_policy, n_episodes=20, seed=3)
    assert first == again
    assert {
        "success_rate",
        "mean_steps_to_goal",
        "mean_episode_length",
        "mean_return",
        "truncated_rate",
    } <= set(first)
    assert first["n_episodes"] == 20
    assert "saved_rate" not in first
    goalie = evaluate_scripted("eqsb3/Goalie-v0", goalie_stop_policy, n_episodes=20, seed=3)
    assert {"saved_rate", "conceded_rate"} <= set(goalie)
    assert goalie["saved_rate"] + goalie["conceded_rate"] == pytest.approx(1.0)


def test_evaluate_scripted_counts_failures() -> None:
    # a policy that only spins never gets the ball: success 0, every episode truncated
    result = evaluate_scripted(
        "eqsb3/BallChase-v0", lambda obs: 0, n_episodes=3, seed=0, env_kwargs={"max_episode_steps": 20}
    )
    assert result["success_rate"] == 0.0
    assert math.isnan(result["mean_steps_to_goal"])
    assert result["truncated_rate"] == 1.0
    assert result["mean_episode_length"] == 20.0


def test_evaluate_scripted_rejects_no_episodes() -> None:
    with pytest.raises(ValueError, match="n_episodes must be positive"):
        evaluate_scripted("eqsb3/Goalie-v0", goalie_stop_policy, n_episodes=0)
