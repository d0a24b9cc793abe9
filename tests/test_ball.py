"""Tests of eqsb3/BallChase-v0 (envs/ball.py): the ball-chasing task of the paper's section 3."""

import math
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import eqsb3_envs  # noqa: F401  (registers the env ids)
from eqsb3_envs.ball import BallChaseEnv
from eqsb3_envs.scripted import ball_scripted_policy, evaluate_scripted, make_random_policy

ENV_ID = "eqsb3/BallChase-v0"


def place(env: gym.Env, robot: tuple[float, float, float], ball: tuple[float, float]) -> np.ndarray:
    obs, _ = env.reset(seed=0, options={"robot_pose": robot, "ball_pos": ball})
    return obs


def test_kwargs_pass_through_make() -> None:
    env = gym.make(
        ENV_ID,
        sensor_noise=0.1,
        fov_deg=120.0,
        linear_speed=0.2,
        angular_speed_deg=30.0,
        field_size=6.0,
        catch_radius=0.3,
    )
    inner = env.unwrapped
    assert isinstance(inner, BallChaseEnv)
    assert (inner.sensor_noise, inner.fov_deg, inner.linear_speed) == (0.1, 120.0, 0.2)
    assert (inner.angular_speed_deg, inner.field_size, inner.catch_radius) == (30.0, 6.0, 0.3)


def test_reset_never_places_ball_within_catch_radius() -> None:
    env = gym.make(ENV_ID, field_size=1.0, catch_radius=0.4)  # a crowded field: rejections happen
    for seed in range(300):
        _, info = env.reset(seed=seed)
        assert info["distance"] > 0.4
        assert not info["is_success"]


def test_observation_geometry() -> None:
    env = gym.make(ENV_ID, fov_deg=90.0)
    inner = env.unwrapped
    # robot at the origin facing +y; ball 1 m away, 30 degrees to its left (counter-clockwise)
    angle = math.radians(90.0 + 30.0)
    ball = (math.cos(angle), math.sin(angle))
    obs, info = env.reset(seed=0, options={"robot_pose": (0.0, 0.0, 90.0), "ball_pos": ball})
    assert info["bearing_deg"] == pytest.approx(30.0)
    assert info["in_view"]
    assert obs[0] == pytest.approx(-30.0 / 45.0, abs=1e-6)  # left of centre is negative
    assert obs[1] == pytest.approx(2.0 * 1.0 / inner.field_diagonal - 1.0, abs=1e-6)
    # same ball on the right
    angle = math.radians(90.0 - 30.0)
    obs = place(env, (0.0, 0.0, 90.0), (math.cos(angle), math.sin(angle)))
    assert obs[0] == pytest.approx(30.0 / 45.0, abs=1e-6)
    # straight ahead, and the farthest possible ball (a field diagonal away)
    obs = place(env, (0.0, 0.0, 0.0), (1.5, 0.0))
    assert obs[0] == pytest.approx(0.0, abs=1e-6)
    obs = place(env, (-2.0, -2.0, 45.0), (2.0, 2.0))
    assert obs == pytest.approx([0.0, 1.0], abs=1e-6)


def test_out_of_view_is_held_at_the_edge_it_left() -> None:
    env = gym.make(ENV_ID, fov_deg=90.0, angular_speed_deg=20.0)
    # ball 1 m ahead-left at bearing 40 degrees: visible near the left edge
    angle = math.radians(40.0)
    obs = place(env, (0.0, 0.0, 0.0), (math.cos(angle), math.sin(angle)))
    assert obs[0] == pytest.approx(-40.0 / 45.0, abs=1e-6)
    bearings = []
    # turning right moves the ball further left: it leaves through the left edge and stays
    # reported there while its bearing grows past 180 (to the right side, from behind)
    for _ in range(13):  # 40 + 13 * 20 = 300 degrees = -60: still outside the view
        obs, _, terminated, _, info = env.step(4)
        assert not terminated
        bearings.append(info["bearing_deg"])
        assert not info["in_view"]
        assert obs[0] == -1.0
    assert min(bearings) < 0.0 < max(bearings)  # the bearing did change side
    obs, _, _, _, info = env.step(4)  # bearing -80 + ... -> -40: back in view from the right edge
    assert info["in_view"]
    assert info["bearing_deg"] == pytest.approx(-40.0)
    assert obs[0] == pytest.approx(40.0 / 45.0, abs=1e-5)
    # distance cue is kept while out of view
    assert obs[1] == pytest.approx(2.0 / env.unwrapped.field_diagonal - 1.0, abs=1e-5)


def test_ball_starting_out_of_view_reported_on_its_side() -> None:
    env = gym.make(ENV_ID, fov_deg=90.0)
    assert place(env, (0.0, 0.0, 0.0), (-1.0, 0.5))[0] == -1.0  # behind-left
    assert place(env, (0.0, 0.0, 0.0), (-1.0, -0.5))[0] == 1.0  # behind-right


def test_unicycle_motion_by_hand() -> None:
    v, w = 0.1, 20.0
    env = gym.make(ENV_ID, linear_speed=v, angular_speed_deg=w)
    place(env, (0.0, 0.0, 0.0), (1.5, 1.5))
    env.step(2)  # forward
    assert env.unwrapped.robot_pos == pytest.approx([v, 0.0])
    env.step(0)  # turn left in place
    assert env.unwrapped.robot_pos == pytest.approx([v, 0.0])
    assert env.unwrapped.robot_heading_deg == pytest.approx(w)
    env.step(1)  # forward-left: half the turn, along the mean heading
    mid = math.radians(w + w / 4)
    assert env.unwrapped.robot_pos == pytest.approx([v + v * math.cos(mid), v * math.sin(mid)])
    assert env.unwrapped.robot_heading_deg == pytest.approx(1.5 * w)
    env.step(3)  # forward-right undoes the heading change of forward-left
    assert env.unwrapped.robot_heading_deg == pytest.approx(w)
    env.step(4)
    assert env.unwrapped.robot_heading_deg == pytest.approx(0.0, abs=1e-9)


def test_robot_cannot_leave_the_field() -> None:
    env = gym.make(ENV_ID, field_size=4.0, linear_speed=0.3)
    place(env, (1.9, 0.0, 0.0), (-1.5, -1.5))  # facing the +x wall
    for _ in range(5):
        env.step(2)
    assert env.unwrapped.robot_pos == pytest.approx([2.0, 0.0])


def test_reward_and_termination_eq28() -> None:
    v, r = 0.1, 0.2
    env = gym.make(ENV_ID, linear_speed=v, catch_radius=r)
    # ball 1.5 steps beyond the catch radius straight ahead: not caught after one step,
    # caught after two (distance computed by hand: r + 1.5 v - k v)
    place(env, (0.0, 0.0, 0.0), (r + 1.5 * v, 0.0))
    _, reward, terminated, truncated, info = env.step(2)
    assert info["distance"] == pytest.approx(r + 0.5 * v)
    assert (reward, terminated, truncated, info["is_success"]) == (0.0, False, False, False)
    _, reward, terminated, truncated, info = env.step(2)
    assert info["distance"] == pytest.approx(r - 0.5 * v)
    assert (reward, terminated, truncated, info["is_success"]) == (1.0, True, False, True)


def test_turning_in_place_never_catches() -> None:
    env = gym.make(ENV_ID, catch_radius=0.2)
    place(env, (0.0, 0.0, 0.0), (0.2001, 0.0))  # just outside the catch radius
    for action in (0, 4, 0, 0, 4):
        _, reward, terminated, _, info = env.step(action)
        assert (reward, terminated) == (0.0, False)
        assert info["distance"] == pytest.approx(0.2001)


def test_reward_matches_distance_over_random_rollouts() -> None:
    env = gym.make(ENV_ID)
    rng = np.random.default_rng(5)
    env.reset(seed=5)
    n_caught = 0
    for _ in range(5000):
        _, reward, terminated, truncated, info = env.step(int(rng.integers(5)))
        distance = float(np.hypot(*(env.unwrapped.robot_pos - env.unwrapped.ball_pos)))
        assert info["distance"] == pytest.approx(distance)
        assert reward == (1.0 if distance <= env.unwrapped.catch_radius else 0.0)
        assert terminated == (reward == 1.0) == info["is_success"]
        assert not (terminated and truncated)
        n_caught += int(terminated)
        if terminated or truncated:
            env.reset()
    assert n_caught > 0


def test_time_limit_truncates_not_terminates() -> None:
    env = gym.make(ENV_ID)  # registered limit: 200
    place(env, (-1.5, -1.5, 0.0), (1.5, 1.5))
    for step in range(1, 201):
        _, reward, terminated, truncated, _ = env.step(0)  # spin in place forever
        assert not terminated
        assert reward == 0.0
        assert truncated == (step == 200)
    short = gym.make(ENV_ID, max_episode_steps=5)
    place(short, (-1.5, -1.5, 0.0), (1.5, 1.5))
    flags = [short.step(0)[2:4] for _ in range(5)]
    assert flags == [(False, False)] * 4 + [(False, True)]


def test_scripted_policy_gets_the_ball() -> None:
    result = evaluate_scripted(ENV_ID, ball_scripted_policy, n_episodes=300, seed=1000)
    print(
        f"\nscripted ball policy: success {result['success_rate']:.3f}, "
        f"mean steps to the ball {result['mean_steps_to_goal']:.1f}"
    )
    assert result["success_rate"] >= 0.95
    assert 10.0 <= result["mean_steps_to_goal"] <= 60.0
    random_result = evaluate_scripted(ENV_ID, make_random_policy(seed=0), n_episodes=100, seed=1000)
    print(f"random policy: success {random_result['success_rate']:.3f}")
    assert random_result["success_rate"] < 0.5
    assert random_result["mean_episode_length"] > 3 * result["mean_steps_to_goal"]


def test_scripted_policy_copes_with_noise_and_wide_fov() -> None:
    for kwargs in ({"sensor_noise": 0.1}, {"fov_deg": 120.0}):
        result = evaluate_scripted(ENV_ID, ball_scripted_policy, n_episodes=100, seed=0, env_kwargs=kwargs)
        assert result["success_rate"] >= 0.95, kwargs


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"sensor_noise": -0.1}, "sensor_noise must be"),
        ({"sensor_noise": float("nan")}, "sensor_noise must be"),
        ({"fov_deg": 0.0}, r"fov_deg must be in \(0, 360\]"),
        ({"fov_deg": 400.0}, r"fov_deg must be in \(0, 360\]"),
        ({"fov_deg": -10.0}, r"fov_deg must be in \(0, 360\]"),
        ({"linear_speed": 0.0}, "linear_speed must be"),
        ({"angular_speed_deg": -5.0}, "angular_speed_deg must be"),
        ({"field_size": -1.0}, "field_size must be"),
        ({"catch_radius": 0.0}, "catch_radius must be"),
        ({"catch_radius": 3.0}, "smaller than half the field_size"),
    ],
)
def test_bad_arguments(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        BallChaseEnv(**kwargs)
    with pytest.raises(ValueError, match=match):
        gym.make(ENV_ID, **kwargs)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"ball_pos": (0.0, 0.1), "robot_pose": (0.0, 0.0, 0.0)}, "within catch_radius"),
        ({"ball_pos": (5.0, 0.0)}, "outside the field"),
        ({"robot_pose": (0.0, -2.5, 0.0)}, "outside the field"),
    ],
)
def test_bad_reset_options(options: dict[str, Any], match: str) -> None:
    env = BallChaseEnv()
    with pytest.raises(ValueError, match=match):
        env.reset(seed=0, options=options)
