"""Goalkeeping: the real-robot task of section 4 of Enokida et al. (RoboCup 2000), simulated.

A goalie moves sideways along a line in front of its goal while balls are shot at the
goal; an omnidirectional camera gives the angle between the ball and the goal.
"""

import math
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from eqsb3_envs import render as draw

# Actions in order; "left" is -x, the goalie's left as it faces the field (+y).
ACTION_NAMES: tuple[str, ...] = ("left fast", "left slow", "stop", "right slow", "right fast")


def ball_goal_angle_deg(
    robot: tuple[float, float], ball: tuple[float, float], goal: tuple[float, float]
) -> float:
    """The paper's state x (section 4.1), in [0, 360) degrees.

    The angle from ``v_g`` (robot -> goal centre) to ``v_b`` (robot -> ball), measured
    clockwise in the field frame (x right, y toward the opponent side). 180 means the
    robot stands exactly between ball and goal; x < 180 means the ball is on the goalie's
    left (-x side), x > 180 on its right.
    """
    gx, gy = goal[0] - robot[0], goal[1] - robot[1]
    bx, by = ball[0] - robot[0], ball[1] - robot[1]
    # clockwise angle from g to b = counter-clockwise angle from b to g
    angle = math.degrees(math.atan2(bx * gy - by * gx, gx * bx + gy * by)) % 360.0
    return 0.0 if angle >= 360.0 else angle  # -1e-20 % 360 == 360.0 in floating point


def to_observation_angle(x: float) -> float:
    """A float32-safe value of ``x`` wrapped into [0, 360).

    ``x % 360`` can round to 360.0 (e.g. ``-1e-20 % 360`` in float64, or 359.99998 cast
    to float32); such values are wrapped to 0.0, which is the same direction.
    """
    wrapped = float(np.float32(x % 360.0))
    if wrapped >= 360.0:
        wrapped = 0.0
    return wrapped


class GoalieEnv(gym.Env[np.ndarray, int]):
    """
    ## Description

    The goalkeeping task of section 4 of S. Enokida, T. Ohashi, T. Yoshida, T. Ejima,
    "Extended Q-Learning: Reinforcement Learning Using Self-Organized State Space",
    RoboCup 2000. The field frame has x across the field (the goalie's right is +x) and
    y from the goal line (y = 0) toward the opponent half; the goal mouth spans
    `|x| <= goal_width / 2` on the goal line and the goal centre is (0, 0). The goalie's
    centre moves along the line `y = goalie_line`, clipped to `|x| <= segment_half_width`
    (by default a little wider than the goal). Each episode is one shot: a ball starts in
    the far half of the field (`y` in `[field_length / 2, field_length]`, any `x`) and rolls
    in a straight line at constant speed (uniform in `shot_speed_range`, metres per step)
    toward a uniform random point of the goal line within `shot_spread * goal_width / 2`
    of the centre (`shot_spread = 1` aims every shot at the mouth; `> 1` adds wide shots).

    The goalie sees only the angle x of eq. 31 from its omnidirectional camera: the angle
    between `v_b` (robot to ball) and `v_g` (robot to goal centre), **measured clockwise
    from `v_g` to `v_b`** in the field frame, in [0, 360) degrees. x = 180: the goalie is
    exactly between ball and goal; x < 180: the ball is on the goalie's left, so it should
    move left; x > 180: move right. With this sign the paper's learned basis functions,
    ordered by x, read "left fast, left slow, right slow, right fast" (section 4.2).

    ## Action Space

    `Discrete(5)`, lateral motion along the goalie's line (metres per step):

    | Num | Action     | velocity along x |
    |-----|------------|------------------|
    | 0   | left fast  | -fast_speed      |
    | 1   | left slow  | -slow_speed      |
    | 2   | stop       | 0                |
    | 3   | right slow | +slow_speed      |
    | 4   | right fast | +fast_speed      |

    The goalie's position is clipped to its segment. Actions outside the space raise a
    `ValueError`.

    ## Observation Space

    `Box(0, 360, (1,), float32)`: the angle x in degrees. The value is always in
    [0, 360) (never 360.0, even after the float32 cast). With `sensor_noise > 0`, Gaussian
    noise of that standard deviation (degrees) is added and the result wrapped modulo 360.

    ## Rewards

    Eq. 32: `1.0` when `|180 - x| < 20` for the state reached by the step (noise-free x),
    else `0.0` (also on the terminal step).

    ## Starting State

    Goalie uniform on its segment; shot origin, target and speed as in the description.
    A shot is resampled if it would start inside the eq. 31 region or within reach of the
    goalie. All randomness comes from `self.np_random`. `reset(options=...)` accepts
    `{"robot_x": float, "ball_pos": (x, y), "ball_velocity": (vx, vy)}` (any subset;
    the rest is random; a missing velocity is a random shot from the given position).

    ## Episode End

    Each step moves the goalie, then the ball. The episode terminates on the first of:

    1. Save: the ball's path during the step passes within `robot_radius + ball_radius`
       of the goalie's centre (`info["saved"] = True`). Checked first.
    2. Ball "in the goal" by eq. 31: x in [0, 90] or [270, 360), i.e. the ball is past the
       line through the goalie perpendicular to `v_g`; "the goalie doesn't learn in this
       state". The shot is over: it is a goal (`info["goal_conceded"] = True`) if the
       ball's straight path crosses the goal line inside the mouth, else a wide shot.
       The line is tilted when the goalie is off-centre, so a goalie far out of position
       concedes while the ball is still some way from the goal line, as eq. 31 implies.
    3. The ball crosses the goal line or leaves the field (only possible for wide shots or
       unusual geometries): a goal if it crosses inside the mouth.

    Truncation: the registered time limit (`max_episode_steps=200` for
    `eqsb3/Goalie-v0`); with the default sizes and speeds a shot lasts at most about
    90 steps (about 30 on average), so it does not truncate.

    With the defaults, `eqsb3_envs.scripted.goalie_scripted_policy` (keep x near 180) saves
    about 99.7% of the shots and a goalie that never moves about 25%.

    ## Arguments

    | Parameter            | Default        | Description                                              |
    |----------------------|----------------|----------------------------------------------------------|
    | `sensor_noise`       | `0.0`          | std (degrees) of the Gaussian noise added to x           |
    | `slow_speed`         | `0.015`        | metres per step of the slow actions                      |
    | `fast_speed`         | `0.04`         | metres per step of the fast actions                      |
    | `shot_speed_range`   | `(0.05, 0.12)` | (low, high) ball speed, metres per step                  |
    | `goal_width`         | `1.0`          | width of the goal mouth, metres                          |
    | `field_width`        | `3.0`          | width of the field (x), metres                           |
    | `field_length`       | `4.0`          | goal line to far end (y), metres; shots start in the far half |
    | `goalie_line`        | `0.5`          | distance of the goalie's line from the goal line         |
    | `segment_half_width` | `None`         | goalie range `|x| <=` this; `None`: `goal_width / 2 + 0.1` |
    | `robot_radius`       | `0.12`         | goalie radius, metres                                    |
    | `ball_radius`        | `0.05`         | ball radius, metres                                      |
    | `shot_spread`        | `1.0`          | targets within `shot_spread * goal_width / 2` of centre  |
    | `render_mode`        | `None`         | `"rgb_array"` for a top-down numpy picture               |

    `render_mode="rgb_array"` draws the field, the goal, the goalie's segment, the goalie
    with its heading, its omni view (a ring, the rewarded band of eq. 32 and the eq. 31
    boundary), the vectors `v_g` (yellow) and `v_b` (magenta), and the ball with its
    direction of travel. `gym.make(..., render_mode="human")` works through Gymnasium's
    `HumanRendering` wrapper when pygame is installed (it is not a dependency).

    All lengths and speeds must be finite and > 0 (else `ValueError`), with
    `slow_speed <= fast_speed`, `goal_width <= field_width`,
    `segment_half_width <= field_width / 2` and `goalie_line < field_length / 2`.

    ## Info

    Every `reset` and `step` returns:

    - `"angle_deg"`: the noise-free x in [0, 360).
    - `"saved"`: the goalie stopped the ball on this step.
    - `"goal_conceded"`: the shot ended as a goal on this step.
    - `"is_success"`: `True` on the terminal step of a shot that was not conceded (a save,
      or a wide shot that ended), else `False`; with `shot_spread <= 1` this equals `saved`.
    - `"on_target"`: whether the shot's straight path crosses the goal mouth.
    - `"steps"`: steps since the reset.
    - `"robot_pos"`, `"ball_pos"`, `"ball_velocity"`: the state.
    """

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["rgb_array"],
        "render_fps": 10,
        # labels for plots of a policy over this env (e.g. eqsb3's basis-allocation figure)
        "action_names": ACTION_NAMES,
        "observation_names": ("angle x [deg]",),
    }

    def __init__(
        self,
        sensor_noise: float = 0.0,
        slow_speed: float = 0.015,
        fast_speed: float = 0.04,
        shot_speed_range: tuple[float, float] = (0.05, 0.12),
        goal_width: float = 1.0,
        field_width: float = 3.0,
        field_length: float = 4.0,
        goalie_line: float = 0.5,
        segment_half_width: float | None = None,
        robot_radius: float = 0.12,
        ball_radius: float = 0.05,
        shot_spread: float = 1.0,
        render_mode: str | None = None,
    ) -> None:
        if not (math.isfinite(sensor_noise) and sensor_noise >= 0.0):
            raise ValueError(f"sensor_noise must be a finite number >= 0, got {sensor_noise!r}")
        if segment_half_width is None:
            segment_half_width = goal_width / 2 + 0.1
        shot_lo, shot_hi = (float(v) for v in shot_speed_range)
        for name, value in (
            ("slow_speed", slow_speed),
            ("fast_speed", fast_speed),
            ("shot_speed_range[0]", shot_lo),
            ("shot_speed_range[1]", shot_hi),
            ("goal_width", goal_width),
            ("field_width", field_width),
            ("field_length", field_length),
            ("goalie_line", goalie_line),
            ("segment_half_width", segment_half_width),
            ("robot_radius", robot_radius),
            ("ball_radius", ball_radius),
            ("shot_spread", shot_spread),
        ):
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        if slow_speed > fast_speed:
            raise ValueError(f"slow_speed ({slow_speed}) must not exceed fast_speed ({fast_speed})")
        if shot_lo > shot_hi:
            raise ValueError(f"shot_speed_range must be (low, high) with low <= high, got {shot_speed_range}")
        if goal_width > field_width:
            raise ValueError(f"goal_width ({goal_width}) must not exceed field_width ({field_width})")
        if segment_half_width > field_width / 2:
            raise ValueError(
                f"segment_half_width ({segment_half_width}) must not exceed "
                f"half the field_width ({field_width})"
            )
        if goalie_line >= field_length / 2:
            raise ValueError(
                f"goalie_line ({goalie_line}) must be less than half the field_length ({field_length}), "
                "where shots start"
            )
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}"
            )

        self.sensor_noise = float(sensor_noise)
        self.slow_speed = float(slow_speed)
        self.fast_speed = float(fast_speed)
        self.shot_speed_range = (shot_lo, shot_hi)
        self.goal_width = float(goal_width)
        self.field_width = float(field_width)
        self.field_length = float(field_length)
        self.goalie_line = float(goalie_line)
        self.segment_half_width = float(segment_half_width)
        self.robot_radius = float(robot_radius)
        self.ball_radius = float(ball_radius)
        self.shot_spread = float(shot_spread)
        self.render_mode = render_mode

        self.reach = self.robot_radius + self.ball_radius
        self.goal_centre = (0.0, 0.0)
        self._velocities = (-self.fast_speed, -self.slow_speed, 0.0, self.slow_speed, self.fast_speed)

        self.action_space = spaces.Discrete(5)
        self.observation_space = spaces.Box(low=0.0, high=360.0, shape=(1,), dtype=np.float32)

        self.robot_x = 0.0
        self.ball_x = 0.0
        self.ball_y = 0.0
        self.ball_vx = 0.0
        self.ball_vy = 0.0
        self._steps = 0
        self._has_state = False

    # ---- geometry --------------------------------------------------------------------
    def angle_deg(self) -> float:
        """The noise-free state x of the current positions (eq. 31's angle)."""
        return ball_goal_angle_deg(
            (self.robot_x, self.goalie_line), (self.ball_x, self.ball_y), self.goal_centre
        )

    @staticmethod
    def in_goal_region(x: float) -> bool:
        """Eq. 31: the ball counts as in the goal when 0 <= x <= 90 or 270 <= x < 360."""
        return x <= 90.0 or x >= 270.0  # eq. 31

    @staticmethod
    def reward_for(x: float) -> float:
        """Eq. 32: 1 when |180 - x| < 20, else 0."""
        return 1.0 if abs(180.0 - x) < 20.0 else 0.0  # eq. 32

    def goal_line_crossing(self) -> float:
        """The x at which the ball's straight path crosses the goal line (``inf`` if never)."""
        if self.ball_vy >= 0.0:
            return math.inf
        return self.ball_x + self.ball_vx * (-self.ball_y / self.ball_vy)

    def _on_target(self) -> bool:
        return abs(self.goal_line_crossing()) <= self.goal_width / 2

    def _observe(self) -> npt.NDArray[np.float32]:
        x = self.angle_deg()
        if self.sensor_noise > 0.0:
            x = x + float(self.np_random.normal(0.0, self.sensor_noise))  # wraps below
        return np.array([to_observation_angle(x)], dtype=np.float32)

    def _get_info(self, saved: bool = False, conceded: bool = False, ended: bool = False) -> dict[str, Any]:
        return {
            "angle_deg": self.angle_deg(),
            "saved": saved,
            "goal_conceded": conceded,
            "is_success": ended and not conceded,
            "on_target": self._on_target(),
            "steps": self._steps,
            "robot_pos": np.array([self.robot_x, self.goalie_line]),
            "ball_pos": np.array([self.ball_x, self.ball_y]),
            "ball_velocity": np.array([self.ball_vx, self.ball_vy]),
        }

    def _random_shot(self) -> tuple[float, float, float, float]:
        half_w, length = self.field_width / 2, self.field_length
        bx = float(self.np_random.uniform(-half_w, half_w))
        by = float(self.np_random.uniform(length / 2, length))
        return (bx, by, *self._shot_velocity(bx, by))

    def _shot_velocity(self, bx: float, by: float) -> tuple[float, float]:
        target = float(self.np_random.uniform(-1.0, 1.0)) * self.shot_spread * self.goal_width / 2
        speed = float(self.np_random.uniform(*self.shot_speed_range))
        dx, dy = target - bx, -by
        norm = math.hypot(dx, dy)
        return speed * dx / norm, speed * dy / norm

    def _valid_start(self) -> bool:
        ball_robot = math.hypot(self.ball_x - self.robot_x, self.ball_y - self.goalie_line)
        return ball_robot > self.reach and not self.in_goal_region(self.angle_deg())

    # ---- gymnasium API -----------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[npt.NDArray[np.float32], dict[str, Any]]:
        super().reset(seed=seed)
        options = {} if options is None else dict(options)
        unknown = set(options) - {"robot_x", "ball_pos", "ball_velocity"}
        if unknown:
            raise ValueError(
                f"unknown reset options {sorted(unknown)}; expected 'robot_x', 'ball_pos', 'ball_velocity'"
            )

        if "robot_x" in options:
            robot_x = float(options["robot_x"])
            if abs(robot_x) > self.segment_half_width:
                raise ValueError(f"robot_x {robot_x} is outside the segment |x| <= {self.segment_half_width}")
        else:
            robot_x = float(self.np_random.uniform(-self.segment_half_width, self.segment_half_width))
        self.robot_x = robot_x

        if "ball_pos" in options:
            self.ball_x, self.ball_y = (float(v) for v in options["ball_pos"])
            if not (abs(self.ball_x) <= self.field_width / 2 and 0.0 < self.ball_y <= self.field_length):
                raise ValueError(
                    f"ball_pos {options['ball_pos']} is outside the field |x| <= {self.field_width / 2}, "
                    f"0 < y <= {self.field_length}"
                )
            if "ball_velocity" in options:
                self.ball_vx, self.ball_vy = (float(v) for v in options["ball_velocity"])
            else:
                self.ball_vx, self.ball_vy = self._shot_velocity(self.ball_x, self.ball_y)
            if not self._valid_start():
                raise ValueError(
                    f"ball_pos {options['ball_pos']} starts within reach of the goalie "
                    "or in the eq. 31 region"
                )
        else:
            if "ball_velocity" in options:
                raise ValueError("reset option 'ball_velocity' needs 'ball_pos'")
            while True:  # resample the (rare) shots that start already decided
                self.ball_x, self.ball_y, self.ball_vx, self.ball_vy = self._random_shot()
                if self._valid_start():
                    break

        self._steps = 0
        self._has_state = True
        return self._observe(), self._get_info()

    def step(
        self, action: int | np.integer
    ) -> tuple[npt.NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        if not self.action_space.contains(action):
            raise ValueError(
                f"invalid action {action!r} ({type(action).__name__}): expected an int in [0, 5)"
            )
        if not self._has_state:
            raise RuntimeError("call reset() before step()")

        half_seg = self.segment_half_width
        self.robot_x = min(max(self.robot_x + self._velocities[int(action)], -half_seg), half_seg)

        # ball path of this step, and its closest approach to the goalie's centre
        x0, y0 = self.ball_x, self.ball_y
        self.ball_x, self.ball_y = x0 + self.ball_vx, y0 + self.ball_vy
        rx, ry = self.robot_x - x0, self.goalie_line - y0
        speed2 = self.ball_vx**2 + self.ball_vy**2
        t = 0.0 if speed2 == 0.0 else min(max((rx * self.ball_vx + ry * self.ball_vy) / speed2, 0.0), 1.0)
        closest = math.hypot(rx - t * self.ball_vx, ry - t * self.ball_vy)
        self._steps += 1

        x = self.angle_deg()
        reward = self.reward_for(x)  # eq. 32, on the state the step reached
        saved = closest <= self.reach
        left_field = (
            self.ball_y <= 0.0 or abs(self.ball_x) > self.field_width / 2 or self.ball_y > self.field_length
        )
        ended = saved or self.in_goal_region(x) or left_field  # eq. 31
        conceded = ended and not saved and self._on_target()
        obs = self._observe()
        # truncation is left to the TimeLimit wrapper added by gym.make
        return obs, reward, ended, False, self._get_info(saved=saved, conceded=conceded, ended=ended)

    def render(self) -> npt.NDArray[np.uint8] | None:
        return draw.render_frame_or_warn(self, self._render_frame)

    def _render_frame(self, width: int = 360) -> npt.NDArray[np.uint8]:
        half_w, length = self.field_width / 2, self.field_length
        depth = 0.25 * self.goal_width
        margin = 0.05 * self.field_width
        canvas = draw.Canvas(
            width, (-half_w - margin, half_w + margin), (-depth - margin, length + margin), draw.DARK
        )
        canvas.rect(-half_w - margin, -depth - margin, half_w + margin, length + margin, draw.FIELD_GREEN)
        lw = canvas.px(2)
        canvas.line((-half_w, 0.0), (half_w, 0.0), lw, draw.FIELD_LINE)
        canvas.line((-half_w, 0.0), (-half_w, length), lw, draw.FIELD_LINE)
        canvas.line((half_w, 0.0), (half_w, length), lw, draw.FIELD_LINE)
        canvas.line((-half_w, length), (half_w, length), lw, draw.FIELD_LINE)

        # goal: net box behind the goal line, posts, centre mark
        gw = self.goal_width / 2
        canvas.rect(-gw, -depth, gw, 0.0, draw.GOAL_GREY)
        for a, b in (((-gw, 0.0), (-gw, -depth)), ((-gw, -depth), (gw, -depth)), ((gw, -depth), (gw, 0.0))):
            canvas.line(a, b, canvas.px(3), draw.GOAL_FRAME)
        canvas.circle(self.goal_centre, canvas.px(4), draw.GOAL_FRAME)

        # the goalie's segment
        canvas.line(
            (-self.segment_half_width, self.goalie_line),
            (self.segment_half_width, self.goalie_line),
            canvas.px(2),
            (180, 200, 180),
        )

        robot = (self.robot_x, self.goalie_line)
        ball = (self.ball_x, self.ball_y)
        gx, gy = self.goal_centre[0] - self.robot_x, self.goal_centre[1] - self.goalie_line
        g_norm = math.hypot(gx, gy)
        view_r = 0.35 * self.field_width
        # omni view: ring around the robot and the rewarded band of eq. 32 (x within 20 deg of
        # 180, i.e. around the direction pointing away from the goal)
        canvas.ring(robot, view_r, canvas.px(1.5), draw.FIELD_LINE, alpha=0.5)
        away = math.atan2(-gy, -gx)
        canvas.wedge(
            robot, view_r, away - math.radians(20), away + math.radians(20), draw.BAND_CYAN, alpha=0.4
        )
        # eq. 31 boundary: a ball beyond this line (perpendicular to v_g) counts as in the goal
        px, py = -gy / g_norm * view_r, gx / g_norm * view_r
        canvas.line(
            (robot[0] - px, robot[1] - py),
            (robot[0] + px, robot[1] + py),
            canvas.px(1.5),
            (255, 120, 120),
            0.8,
        )
        canvas.line(robot, self.goal_centre, canvas.px(3), draw.GOAL_VECTOR)  # v_g
        canvas.line(robot, ball, canvas.px(3), draw.BALL_VECTOR)  # v_b

        robot_r = max(self.robot_radius, canvas.px(7))
        canvas.circle(robot, robot_r, draw.ROBOT_BLUE)
        # heading: the goalie always faces the field
        canvas.line(robot, (self.robot_x, self.goalie_line + robot_r), canvas.px(3), draw.HEADING)

        ball_r = max(self.ball_radius, canvas.px(6))
        speed = math.hypot(self.ball_vx, self.ball_vy)
        if speed > 0.0:
            arrow_len = 0.2 * self.field_width
            start = (self.ball_x + ball_r * self.ball_vx / speed, self.ball_y + ball_r * self.ball_vy / speed)
            tip = (
                self.ball_x + arrow_len * self.ball_vx / speed,
                self.ball_y + arrow_len * self.ball_vy / speed,
            )
            canvas.arrow(start, tip, canvas.px(2.5), draw.DARK, head=canvas.px(9))
        canvas.circle(ball, ball_r, draw.BALL_ORANGE)
        canvas.ring(ball, ball_r, canvas.px(1.5), draw.DARK)
        return canvas.to_array()
