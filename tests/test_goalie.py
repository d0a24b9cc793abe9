"""Tests of eqsb3/Goalie-v0 (envs/goalie.py): the goalkeeping task of the paper's section 4."""

import math
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import eqsb3_envs  # noqa: F401  (registers the env ids)
from eqsb3_envs.goalie import GoalieEnv, ball_goal_angle_deg, to_observation_angle
from eqsb3_envs.scripted import evaluate_scripted, goalie_scripted_policy, goalie_stop_policy

ENV_ID = "eqsb3/Goalie-v0"
LINE = 0.5  # default goalie_line
REACH = 0.12 + 0.05  # default robot_radius + ball_radius


def expected_angle(robot: np.ndarray, ball: np.ndarray) -> float:
    """Independent x: clockwise angle from (goal centre - robot) to (ball - robot), degrees."""
    ang_g = math.degrees(math.atan2(0.0 - robot[1], 0.0 - robot[0]))
    ang_b = math.degrees(math.atan2(ball[1] - robot[1], ball[0] - robot[0]))
    return (ang_g - ang_b) % 360.0


def ball_at_angle(robot_x: float, x_deg: float, distance: float) -> tuple[float, float]:
    """The point ``distance`` from the goalie at eq. 31's angle ``x_deg`` (clockwise from v_g)."""
    ang_g = math.atan2(-LINE, -robot_x)
    ang = ang_g - math.radians(x_deg)
    return robot_x + distance * math.cos(ang), LINE + distance * math.sin(ang)


def test_kwargs_pass_through_make() -> None:
    env = gym.make(
        ENV_ID,
        sensor_noise=3.0,
        slow_speed=0.01,
        fast_speed=0.05,
        shot_speed_range=(0.02, 0.03),
        goal_width=1.2,
    )
    inner = env.unwrapped
    assert isinstance(inner, GoalieEnv)
    assert (inner.sensor_noise, inner.slow_speed, inner.fast_speed) == (3.0, 0.01, 0.05)
    assert inner.shot_speed_range == (0.02, 0.03)
    assert inner.segment_half_width == pytest.approx(0.7)


@pytest.mark.parametrize(
    "x", [359.99998, 359.999999999, -1e-20, -1e-9, 360.0, 720.0 - 1e-13, 0.0, 180.0, -90.0, 1e6]
)
def test_observation_angle_never_360(x: float) -> None:
    value = to_observation_angle(x)
    assert 0.0 <= value < 360.0
    assert 0.0 <= np.float32(value) < np.float32(360.0)
    # the same direction: within float32 rounding of x modulo 360
    assert min(abs(value - x % 360.0), 360.0 - abs(value - x % 360.0)) < 1e-3


@settings(max_examples=200, deadline=None)
@given(
    robot_x=st.floats(-0.6, 0.6),
    ball_x=st.floats(-1.5, 1.5),
    ball_y=st.floats(-0.5, 4.0),
)
def test_angle_matches_independent_geometry(robot_x: float, ball_x: float, ball_y: float) -> None:
    robot, ball = np.array([robot_x, LINE]), np.array([ball_x, ball_y])
    if np.hypot(*(ball - robot)) < 1e-3:
        return
    x = ball_goal_angle_deg((robot_x, LINE), (ball_x, ball_y), (0.0, 0.0))
    expected = expected_angle(robot, ball)
    assert min(abs(x - expected), 360.0 - abs(x - expected)) < 1e-9
    assert 0.0 <= x < 360.0


def test_angle_convention() -> None:
    robot = np.array([0.0, LINE])
    # ball straight in front of the goal, beyond the goalie: it stands between ball and goal
    assert ball_goal_angle_deg(tuple(robot), (0.0, 3.0), (0.0, 0.0)) == pytest.approx(180.0)
    # ball on the goalie's left (-x): x < 180; on its right: x > 180
    assert ball_goal_angle_deg(tuple(robot), (-1.0, LINE), (0.0, 0.0)) == pytest.approx(90.0)
    assert ball_goal_angle_deg(tuple(robot), (1.0, LINE), (0.0, 0.0)) == pytest.approx(270.0)
    assert ball_goal_angle_deg(tuple(robot), (-0.5, 3.0), (0.0, 0.0)) < 180.0
    # the scripted policy moves the goalie left for x < 180
    env = gym.make(ENV_ID)
    obs, info = env.reset(
        seed=0, options={"robot_x": 0.0, "ball_pos": (-1.0, 3.0), "ball_velocity": (0.0, 0.0)}
    )
    assert obs[0] < 180.0
    _, _, _, _, info = env.step(goalie_scripted_policy(obs))
    assert info["robot_pos"][0] < 0.0


def test_motion_and_segment_clipping() -> None:
    env = gym.make(ENV_ID, slow_speed=0.02, fast_speed=0.05)
    env.reset(seed=0, options={"robot_x": 0.0, "ball_pos": (0.0, 3.0), "ball_velocity": (0.0, 0.0)})
    expected = 0.0
    for action, dx in ((4, 0.05), (3, 0.02), (2, 0.0), (1, -0.02), (0, -0.05), (0, -0.05)):
        _, _, _, _, info = env.step(action)
        expected += dx
        assert info["robot_pos"] == pytest.approx([expected, LINE])
    for _ in range(40):
        _, _, _, _, info = env.step(4)
    assert info["robot_pos"][0] == pytest.approx(env.unwrapped.segment_half_width)


@pytest.mark.parametrize(
    ("x_deg", "reward"), [(150.0, 0.0), (159.5, 0.0), (160.5, 1.0), (180.0, 1.0), (199.5, 1.0), (200.5, 0.0)]
)
def test_reward_eq32(x_deg: float, reward: float) -> None:
    env = gym.make(ENV_ID)
    robot_x = 0.1
    ball = ball_at_angle(robot_x, x_deg, 1.5)
    obs, info = env.reset(seed=0, options={"robot_x": robot_x, "ball_pos": ball, "ball_velocity": (0.0, 0.0)})
    assert info["angle_deg"] == pytest.approx(x_deg)
    assert obs[0] == pytest.approx(x_deg, abs=1e-4)
    _, r, terminated, truncated, info = env.step(2)  # stop: the state stays put
    assert expected_angle(info["robot_pos"], info["ball_pos"]) == pytest.approx(x_deg)
    assert (r, terminated, truncated) == (reward, False, False)


def test_reward_is_for_the_state_reached() -> None:
    env = gym.make(ENV_ID, fast_speed=0.05)
    # x = 162 now; one fast step to the right (+x) moves the goalie away from the line
    # ball-goal (the ball is on its left), so the reached x drops below 160: no reward
    ball = ball_at_angle(0.0, 162.0, 1.0)
    env.reset(seed=0, options={"robot_x": 0.0, "ball_pos": ball, "ball_velocity": (0.0, 0.0)})
    _, r, _, _, info = env.step(4)
    reached = expected_angle(info["robot_pos"], info["ball_pos"])
    assert reached < 160.0
    assert r == 0.0


@pytest.mark.parametrize("noise", [0.0, 30.0])
def test_reward_and_termination_match_geometry_over_rollouts(noise: float) -> None:
    env = gym.make(ENV_ID, sensor_noise=noise)
    rng = np.random.default_rng(1)
    _, info = env.reset(seed=1)
    n_terminal = 0
    for _ in range(3000):
        prev_ball = info["ball_pos"]
        _, reward, terminated, truncated, info = env.step(int(rng.integers(5)))
        x = expected_angle(info["robot_pos"], info["ball_pos"])
        assert info["angle_deg"] == pytest.approx(x, abs=1e-9)
        assert reward == (1.0 if abs(180.0 - x) < 20.0 else 0.0)  # eq. 32 on the noise-free x
        in_goal = x <= 90.0 or x >= 270.0  # eq. 31
        # closest approach of this step's ball path to the goalie's centre
        d = info["ball_pos"] - prev_ball
        rel = info["robot_pos"] - prev_ball
        t = np.clip(rel @ d / (d @ d), 0.0, 1.0)
        saved = float(np.hypot(*(rel - t * d))) <= REACH
        left = info["ball_pos"][1] <= 0.0 or abs(info["ball_pos"][0]) > 1.5
        assert terminated == (saved or in_goal or left)
        assert info["saved"] == saved
        assert info["goal_conceded"] == (terminated and not saved and info["on_target"])
        assert info["is_success"] == (terminated and not info["goal_conceded"])
        assert not (terminated and truncated)
        if terminated or truncated:
            n_terminal += 1
            _, info = env.reset()
    assert n_terminal > 20


def test_goal_conceded_by_eq31() -> None:
    env = gym.make(ENV_ID)
    # goalie at the right end of its segment, shot straight at the goal centre: never saved
    _, info = env.reset(
        seed=0, options={"robot_x": 0.6, "ball_pos": (0.0, 3.0), "ball_velocity": (0.0, -0.1)}
    )
    assert info["on_target"]
    steps = 0
    while True:
        _, reward, terminated, _, info = env.step(2)
        steps += 1
        x = expected_angle(info["robot_pos"], info["ball_pos"])
        if terminated:
            break
        assert 90.0 < x < 270.0  # not yet "in the goal"
    assert x <= 90.0 or x >= 270.0
    assert reward == 0.0
    assert (info["saved"], info["goal_conceded"], info["is_success"]) == (False, True, False)
    assert info["steps"] == steps
    assert info["ball_pos"][1] > 0.0  # ended by eq. 31, before the goal line


def test_save() -> None:
    env = gym.make(ENV_ID)
    _, info = env.reset(
        seed=0, options={"robot_x": 0.0, "ball_pos": (0.0, 2.0), "ball_velocity": (0.0, -0.1)}
    )
    while True:
        _, reward, terminated, _, info = env.step(2)
        if terminated:
            break
        assert not info["saved"]
    # the ball path crossed within reach of the goalie centre on this step, not before
    assert info["ball_pos"][1] - LINE <= REACH < info["ball_pos"][1] - LINE + 0.1
    assert (info["saved"], info["goal_conceded"], info["is_success"]) == (True, False, True)
    assert reward == 1.0  # the ball is straight in front: x = 180


def test_fast_ball_cannot_tunnel_through_the_goalie() -> None:
    env = gym.make(ENV_ID)
    # 0.5 m per step is more than the goalie's diameter: the swept check still sees it
    env.reset(seed=0, options={"robot_x": 0.0, "ball_pos": (0.0, 2.0), "ball_velocity": (0.0, -0.5)})
    for _ in range(10):
        _, _, terminated, _, info = env.step(2)
        if terminated:
            break
    assert info["saved"]


def test_wide_shot_is_not_a_goal() -> None:
    env = gym.make(ENV_ID, shot_spread=3.0)
    _, info = env.reset(
        seed=0, options={"robot_x": 0.0, "ball_pos": (1.4, 3.0), "ball_velocity": (0.0, -0.1)}
    )
    assert not info["on_target"]
    while True:
        _, _, terminated, _, info = env.step(2)
        if terminated:
            break
    assert (info["saved"], info["goal_conceded"], info["is_success"]) == (False, False, True)


def test_time_limit_truncates_not_terminates() -> None:
    env = gym.make(ENV_ID)  # registered limit: 200
    env.reset(seed=0, options={"robot_x": 0.0, "ball_pos": (0.0, 3.0), "ball_velocity": (0.0, 0.0)})
    for step in range(1, 201):
        _, reward, terminated, truncated, info = env.step(2)
        assert not terminated
        assert reward == 1.0
        assert truncated == (step == 200)
    assert not info["is_success"]


def test_default_shots_end_well_before_the_time_limit() -> None:
    result = evaluate_scripted(ENV_ID, goalie_stop_policy, n_episodes=200, seed=0)
    assert result["truncated_rate"] == 0.0
    assert 10.0 <= result["mean_episode_length"] <= 100.0


def test_scripted_goalie_beats_standing_still() -> None:
    scripted = evaluate_scripted(ENV_ID, goalie_scripted_policy, n_episodes=300, seed=500)
    stop = evaluate_scripted(ENV_ID, goalie_stop_policy, n_episodes=300, seed=500)
    print(
        f"\ngoalie save rate: scripted {scripted['saved_rate']:.3f}, stop {stop['saved_rate']:.3f}; "
        f"episode length {scripted['mean_episode_length']:.1f}; "
        f"return scripted {scripted['mean_return']:.1f}, stop {stop['mean_return']:.1f}"
    )
    assert scripted["saved_rate"] >= 0.9
    assert stop["saved_rate"] <= 0.5
    assert scripted["mean_return"] > 2 * stop["mean_return"]
    # with the default shot_spread = 1 every shot is on target: success == saved
    assert scripted["success_rate"] == scripted["saved_rate"]
    noisy = evaluate_scripted(ENV_ID, goalie_scripted_policy, 100, seed=500, env_kwargs={"sensor_noise": 3.0})
    assert noisy["saved_rate"] >= 0.8


def test_reset_places_a_live_shot() -> None:
    env = gym.make(ENV_ID)
    for seed in range(200):
        obs, info = env.reset(seed=seed)
        assert obs[0] == pytest.approx(info["angle_deg"], abs=1e-4)
        assert 90.0 < info["angle_deg"] < 270.0
        assert info["on_target"]
        assert 2.0 <= info["ball_pos"][1] <= 4.0
        assert abs(info["ball_pos"][0]) <= 1.5
        assert 0.05 <= np.hypot(*info["ball_velocity"]) <= 0.12
        assert info["ball_velocity"][1] < 0.0  # toward the goal
        assert not (info["saved"] or info["goal_conceded"] or info["is_success"])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"sensor_noise": -1.0}, "sensor_noise must be"),
        ({"slow_speed": 0.0}, "slow_speed must be"),
        ({"fast_speed": -0.1}, "fast_speed must be"),
        ({"slow_speed": 0.05, "fast_speed": 0.04}, "must not exceed fast_speed"),
        ({"shot_speed_range": (0.1, 0.05)}, "low <= high"),
        ({"shot_speed_range": (0.0, 0.05)}, r"shot_speed_range\[0\] must be"),
        ({"goal_width": 0.0}, "goal_width must be"),
        ({"goal_width": 4.0}, "must not exceed field_width"),
        ({"field_length": -4.0}, "field_length must be"),
        ({"goalie_line": 2.5}, "less than half the field_length"),
        ({"segment_half_width": 2.0}, "must not exceed half the field_width"),
        ({"shot_spread": 0.0}, "shot_spread must be"),
    ],
)
def test_bad_arguments(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        GoalieEnv(**kwargs)
    with pytest.raises(ValueError, match=match):
        gym.make(ENV_ID, **kwargs)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"robot_x": 0.9}, "outside the segment"),
        ({"ball_velocity": (0.0, -0.1)}, "needs 'ball_pos'"),
        ({"ball_pos": (0.0, 0.55), "robot_x": 0.0}, "within reach"),
        ({"ball_pos": (-1.0, 0.2), "robot_x": 0.0}, "eq. 31 region"),
        ({"ball_pos": (5.0, 1.0)}, "outside the field"),
    ],
)
def test_bad_reset_options(options: dict[str, Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        GoalieEnv().reset(seed=0, options=options)
