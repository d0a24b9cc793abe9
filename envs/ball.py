"""Ball chasing: the simulation task of section 3 of Enokida et al. (RoboCup 2000).

A wheeled robot on a flat square field has to reach a ball placed at random; it sees
the ball through a forward-looking camera and chooses one of five motions.
"""

import math
import operator
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from eqsb3_envs import render as draw

# (linear, angular) speed of each action, as multiples of (linear_speed, angular_speed_deg).
# Positive angular speed turns counter-clockwise, i.e. to the robot's left.
ACTION_SPEEDS: tuple[tuple[float, float], ...] = (
    (0.0, 1.0),  # 0: turn left in place
    (1.0, 0.5),  # 1: forward-left
    (1.0, 0.0),  # 2: forward
    (1.0, -0.5),  # 3: forward-right
    (0.0, -1.0),  # 4: turn right in place
)
ACTION_NAMES: tuple[str, ...] = ("turn left", "forward-left", "forward", "forward-right", "turn right")


def _wrap_deg(angle: float) -> float:
    """Wrap an angle in degrees into (-180, 180]."""
    wrapped = math.fmod(angle + 180.0, 360.0)
    if wrapped <= 0.0:
        wrapped += 360.0
    return wrapped - 180.0


class BallChaseEnv(gym.Env[np.ndarray, int]):
    """
    ## Description

    The ball-chasing task of section 3 of S. Enokida, T. Ohashi, T. Yoshida, T. Ejima,
    "Extended Q-Learning: Reinforcement Learning Using Self-Organized State Space",
    RoboCup 2000. A robot on a flat square field of side `field_size` (centred on the
    origin, metres) has to "get" a ball placed at random. It sees the ball through a
    forward camera with horizontal field of view `fov_deg` and picks one of five motions
    (unicycle kinematics). The paper's sensor space is two-dimensional (its 4 x 4 grid of
    initial basis functions tiles it): here, where the ball is across the image and how far
    away it is.

    Angles: the heading is measured counter-clockwise from the +x axis; the ball's
    *bearing* is its direction relative to the heading, counter-clockwise positive, in
    (-180, 180] degrees: a ball on the robot's left has a positive bearing.

    ## Action Space

    `Discrete(5)`, ordered from hardest left to hardest right (2 is straight ahead).
    With `v = linear_speed` (metres per step) and `w = angular_speed_deg` (degrees per step):

    | Num | Action        | linear speed | angular speed  |
    |-----|---------------|--------------|----------------|
    | 0   | turn left     | 0            | +w (left)      |
    | 1   | forward-left  | v            | +w / 2         |
    | 2   | forward       | v            | 0              |
    | 3   | forward-right | v            | -w / 2         |
    | 4   | turn right    | 0            | -w (right)     |

    One step turns the heading by the angular speed and moves the robot by the linear
    speed along the step's mean heading (exact for straight lines, second order on arcs).
    The robot's centre is then clipped to the field: it cannot leave it (it slides along
    the boundary). Actions outside the space raise a `ValueError`.

    ## Observation Space

    `Box(-1, 1, (2,), float32)`:

    | Num | Observation                                        | Min | Max |
    |-----|----------------------------------------------------|-----|-----|
    | 0   | horizontal image position of the ball              | -1  | 1   |
    | 1   | distance cue (stands for its vertical image position) | -1 | 1 |

    - `obs[0] = -bearing / (fov_deg / 2)`: -1 is the left image edge, +1 the right edge,
      0 straight ahead. When the ball is outside the field of view, `obs[0]` is held at the
      edge on the side where the ball left the image (-1 left, +1 right), as a tracking
      camera reports the last-seen side; it stays there until the ball is seen again. A ball
      that starts outside the view is reported on the side of its bearing.
    - `obs[1] = 2 * distance / field_diagonal - 1`: -1 for a ball touching the robot,
      +1 for a ball one field diagonal away (the farthest possible), linear in between (a
      monotone stand-in for the ball's height in the image of a camera tilted down at the
      field). It is the true distance also when the ball is out of view.
    - With `sensor_noise > 0`, independent Gaussian noise of that standard deviation is
      added to both components, then they are clipped back into [-1, 1]: observations are
      always inside the space.

    ## Rewards

    Eq. 28 of the paper: `1.0` on the step the robot gets the ball (robot-ball distance
    `<= catch_radius` after the move), `0.0` on every other step.

    ## Starting State

    Robot position uniform over the field, heading uniform in [-180, 180) degrees; ball
    position uniform over the field, resampled until it is farther than `catch_radius`
    from the robot. All randomness comes from `self.np_random`.
    `reset(options=...)` accepts `{"robot_pose": (x, y, heading_deg), "ball_pos": (x, y)}`
    (either or both) to place them by hand; a placement outside the field, or a ball within
    the catch radius, raises a `ValueError`.

    ## Episode End

    1. Termination: the robot gets the ball (the rewarded step).
    2. Truncation: the time limit of the registered env (`max_episode_steps=200` for
       `eqsb3/BallChase-v0`), applied by Gymnasium's `TimeLimit` wrapper. A truncated
       episode is never terminated.

    With the defaults, the hand-written policy `eqsb3_envs.scripted.ball_scripted_policy` gets
    the ball from every one of 1000 seeded placements in about 23 steps on average, so the
    limit is several times the typical episode; a uniformly random policy gets it within
    200 steps in only about 12-16% of the placements.

    ## Arguments

    | Parameter           | Type    | Default | Description                                              |
    |---------------------|---------|---------|----------------------------------------------------------|
    | `sensor_noise`      | float   | `0.0`   | std of the Gaussian noise added to each observation      |
    | `fov_deg`           | float   | `90.0`  | camera horizontal field of view, in (0, 360] degrees     |
    | `linear_speed`      | float   | `0.1`   | metres per step of the forward actions                   |
    | `angular_speed_deg` | float   | `20.0`  | degrees per step of the in-place turns (half on arcs)    |
    | `field_size`        | float   | `4.0`   | side of the square field, metres                         |
    | `catch_radius`      | float   | `0.2`   | robot-ball distance at which the robot gets the ball     |
    | `render_mode`       | str     | `None`  | `"rgb_array"` for a top-down numpy picture               |

    `render_mode="rgb_array"` draws the field, the robot with its heading, the camera cone,
    the catch radius and the ball, plus a strip below the field showing `obs[0]` (where the
    camera sees the ball). `gym.make(..., render_mode="human")` works through Gymnasium's
    `HumanRendering` wrapper when pygame is installed (it is not a dependency).
    Invalid values raise `ValueError`: negative or non-finite noise, `fov_deg` outside
    (0, 360], non-positive speeds or sizes, `catch_radius >= field_size / 2`.

    ```python
    >>> import gymnasium as gym
    >>> import eqsb3_envs
    >>> env = gym.make("eqsb3/BallChase-v0", sensor_noise=0.05, fov_deg=120)
    >>> obs, info = env.reset(seed=0)

    ```

    ## Info

    Every `reset` and `step` returns (the agent sees only the observation):

    - `"distance"`: robot-ball distance (metres, noise-free).
    - `"bearing_deg"`: ball bearing relative to the heading, in (-180, 180].
    - `"in_view"`: whether the ball is inside the field of view.
    - `"is_success"`: `True` on the step the robot gets the ball (read by SB3's `Monitor`
      and `EvalCallback`), else `False`.

    The pose and the ball are attributes, not info (DummyVecEnv deep-copies every info dict
    on every step): `env.unwrapped.robot_pos`, `.robot_heading_deg`, `.ball_pos`.
    """

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["rgb_array"],
        "render_fps": 10,
        # labels for plots of a policy over this env (e.g. eqsb3's basis-allocation figure)
        "action_names": ACTION_NAMES,
        "observation_names": ("image x", "distance cue"),
    }

    def __init__(
        self,
        sensor_noise: float = 0.0,
        fov_deg: float = 90.0,
        linear_speed: float = 0.1,
        angular_speed_deg: float = 20.0,
        field_size: float = 4.0,
        catch_radius: float = 0.2,
        render_mode: str | None = None,
    ) -> None:
        if not (math.isfinite(sensor_noise) and sensor_noise >= 0.0):
            raise ValueError(f"sensor_noise must be a finite number >= 0, got {sensor_noise!r}")
        if not (0.0 < fov_deg <= 360.0):
            raise ValueError(f"fov_deg must be in (0, 360] degrees, got {fov_deg!r}")
        for name, value in (
            ("linear_speed", linear_speed),
            ("angular_speed_deg", angular_speed_deg),
            ("field_size", field_size),
            ("catch_radius", catch_radius),
        ):
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        if catch_radius >= field_size / 2:
            raise ValueError(
                f"catch_radius ({catch_radius}) must be smaller than half the field_size ({field_size})"
            )
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}"
            )

        self.sensor_noise = float(sensor_noise)
        self.fov_deg = float(fov_deg)
        self.linear_speed = float(linear_speed)
        self.angular_speed_deg = float(angular_speed_deg)
        self.field_size = float(field_size)
        self.catch_radius = float(catch_radius)
        self.render_mode = render_mode

        self.half_field = self.field_size / 2
        self.half_fov = self.fov_deg / 2
        self.field_diagonal = math.sqrt(2.0) * self.field_size

        self.action_space = spaces.Discrete(len(ACTION_SPEEDS))
        self.observation_space = spaces.Box(low=-1.0, high=1.0, shape=(2,), dtype=np.float32)

        # state: robot (x, y, heading in radians), ball (x, y)
        self.robot_x = 0.0
        self.robot_y = 0.0
        self.robot_heading = 0.0
        self.ball_x = 0.0
        self.ball_y = 0.0
        self._steps = 0
        self._in_view = True
        self._bearing = 0.0  # bearing of the ball at the last observation, degrees
        self._last_distance = 0.0  # robot-ball distance at the last observation
        self._last_side = -1.0  # image edge (-1 left, +1 right) where the ball was last seen
        self._has_state = False
        self._last_obs: npt.NDArray[np.float32] | None = None

    # ---- geometry ------------------------------------------------------------------
    def _distance(self) -> float:
        return math.hypot(self.ball_x - self.robot_x, self.ball_y - self.robot_y)

    def _bearing_deg(self) -> float:
        """Ball direction relative to the heading, counter-clockwise, in (-180, 180]."""
        world = math.degrees(math.atan2(self.ball_y - self.robot_y, self.ball_x - self.robot_x))
        return _wrap_deg(world - math.degrees(self.robot_heading))

    def _observe(self) -> npt.NDArray[np.float32]:
        bearing = self._bearing = self._bearing_deg()
        was_in_view = self._in_view
        self._in_view = abs(bearing) <= self.half_fov
        if self._in_view:
            image_x = -bearing / self.half_fov
        else:
            if was_in_view or not self._has_state:
                # it just left the image (or starts outside it): on the side of its bearing
                self._last_side = -1.0 if bearing > 0.0 else 1.0
            image_x = self._last_side
        distance = self._last_distance = self._distance()
        distance_cue = 2.0 * min(distance / self.field_diagonal, 1.0) - 1.0
        if self.sensor_noise > 0.0:
            noise = self.np_random.normal(0.0, self.sensor_noise, size=2)
            image_x, distance_cue = image_x + float(noise[0]), distance_cue + float(noise[1])
        # clipped in Python floats: this runs every step, and numpy calls on two numbers cost more
        return np.array([min(max(image_x, -1.0), 1.0), min(max(distance_cue, -1.0), 1.0)], dtype=np.float32)

    def _get_info(self, is_success: bool) -> dict[str, Any]:
        # Kept small: SB3's DummyVecEnv deep-copies every info dict on every step.
        return {
            "distance": self._last_distance,
            "bearing_deg": self._bearing,
            "in_view": self._in_view,
            "is_success": is_success,
        }

    @property
    def robot_pos(self) -> npt.NDArray[np.float64]:
        """The robot's position ``(x, y)`` in metres."""
        return np.array([self.robot_x, self.robot_y])

    @property
    def robot_heading_deg(self) -> float:
        """The robot's heading in degrees, counter-clockwise from +x, in (-180, 180]."""
        return _wrap_deg(math.degrees(self.robot_heading))

    @property
    def ball_pos(self) -> npt.NDArray[np.float64]:
        """The ball's position ``(x, y)`` in metres."""
        return np.array([self.ball_x, self.ball_y])

    def _check_in_field(self, name: str, x: float, y: float) -> None:
        if not (abs(x) <= self.half_field and abs(y) <= self.half_field):
            raise ValueError(
                f"{name} ({x}, {y}) is outside the field [-{self.half_field}, {self.half_field}]^2"
            )

    # ---- gymnasium API ---------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[npt.NDArray[np.float32], dict[str, Any]]:
        super().reset(seed=seed)
        options = {} if options is None else dict(options)
        unknown = set(options) - {"robot_pose", "ball_pos"}
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)}; expected 'robot_pose', 'ball_pos'")

        h = self.half_field
        if "robot_pose" in options:
            x, y, heading_deg = (float(v) for v in options["robot_pose"])
            self._check_in_field("robot_pose", x, y)
            self.robot_x, self.robot_y = x, y
            self.robot_heading = math.radians(_wrap_deg(heading_deg))
        else:
            x, y = self.np_random.uniform(-h, h, size=2)
            self.robot_x, self.robot_y = float(x), float(y)
            self.robot_heading = float(self.np_random.uniform(-math.pi, math.pi))

        if "ball_pos" in options:
            bx, by = (float(v) for v in options["ball_pos"])
            self._check_in_field("ball_pos", bx, by)
            self.ball_x, self.ball_y = bx, by
            if self._distance() <= self.catch_radius:
                raise ValueError(
                    f"ball_pos ({bx}, {by}) is within catch_radius {self.catch_radius} of the robot"
                )
        else:
            while True:  # rejection sampling: the ball never starts within the catch radius
                bx, by = self.np_random.uniform(-h, h, size=2)
                self.ball_x, self.ball_y = float(bx), float(by)
                if self._distance() > self.catch_radius:
                    break

        self._steps = 0
        self._has_state = False
        obs = self._observe()
        self._has_state = True
        self._last_obs = obs
        return obs, self._get_info(is_success=False)

    def step(
        self, action: int | np.integer
    ) -> tuple[npt.NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        try:  # Discrete(5).contains, without its per-call conversions
            index = operator.index(action)
        except TypeError:
            index = -1
        if not 0 <= index < 5:
            raise ValueError(
                f"invalid action {action!r} ({type(action).__name__}): expected an int in [0, 5)"
            )
        if not self._has_state:
            raise RuntimeError("call reset() before step()")

        v_scale, w_scale = ACTION_SPEEDS[index]
        v = v_scale * self.linear_speed
        w = math.radians(w_scale * self.angular_speed_deg)
        mid_heading = self.robot_heading + 0.5 * w
        h = self.half_field
        self.robot_x = min(max(self.robot_x + v * math.cos(mid_heading), -h), h)
        self.robot_y = min(max(self.robot_y + v * math.sin(mid_heading), -h), h)
        self.robot_heading = math.radians(_wrap_deg(math.degrees(self.robot_heading + w)))
        self._steps += 1

        caught = self._distance() <= self.catch_radius
        reward = 1.0 if caught else 0.0  # eq. 28
        obs = self._observe()
        self._last_obs = obs
        # truncation is left to the TimeLimit wrapper added by gym.make
        return obs, reward, caught, False, self._get_info(is_success=caught)

    def render(self) -> npt.NDArray[np.uint8] | None:
        return draw.render_frame_or_warn(self, self._render_frame)

    def _render_frame(self, width: int = 480) -> npt.NDArray[np.uint8]:
        h = self.half_field
        margin = 0.06 * self.field_size
        strip = 0.12 * self.field_size  # room below the field for the camera strip
        canvas = draw.Canvas(width, (-h - margin, h + margin), (-h - margin - strip, h + margin), draw.DARK)
        canvas.rect(-h - margin, -h - margin, h + margin, h + margin, draw.FIELD_GREEN)
        lw = canvas.px(2)
        for a, b in (((-h, -h), (h, -h)), ((h, -h), (h, h)), ((h, h), (-h, h)), ((-h, h), (-h, -h))):
            canvas.line(a, b, lw, draw.FIELD_LINE)

        robot = (self.robot_x, self.robot_y)
        heading_deg = math.degrees(self.robot_heading)
        cone_radius = self.field_diagonal  # the camera sees to the far side; clipped to the field
        canvas.set_clip((-h, -h, h, h))  # the camera cone stays on the field
        if self.fov_deg >= 360.0:
            canvas.circle(robot, cone_radius, draw.CONE_YELLOW, alpha=0.3)
        else:
            canvas.wedge(
                robot,
                cone_radius,
                math.radians(heading_deg - self.half_fov),
                math.radians(heading_deg + self.half_fov),
                draw.CONE_YELLOW,
                alpha=0.35,
            )
        canvas.set_clip(None)
        canvas.ring(robot, self.catch_radius, canvas.px(1.5), draw.FIELD_LINE, alpha=0.8)

        robot_r = max(0.6 * self.catch_radius, canvas.px(9))
        canvas.circle(robot, robot_r, draw.ROBOT_BLUE)
        nose = (
            self.robot_x + 2.2 * robot_r * math.cos(self.robot_heading),
            self.robot_y + 2.2 * robot_r * math.sin(self.robot_heading),
        )
        canvas.arrow(robot, nose, canvas.px(3.5), draw.HEADING, head=canvas.px(9))

        ball_r = max(0.25 * self.catch_radius, canvas.px(8))
        canvas.circle((self.ball_x, self.ball_y), ball_r, draw.BALL_ORANGE)
        canvas.ring((self.ball_x, self.ball_y), ball_r, canvas.px(1.5), draw.DARK)

        # the camera image as a strip below the field: where the agent sees the ball (obs[0])
        y_mid = -h - margin - strip / 2
        half_strip = strip * 0.3
        canvas.rect(-h, y_mid - half_strip, h, y_mid + half_strip, (60, 60, 60))
        canvas.line((0.0, y_mid - half_strip), (0.0, y_mid + half_strip), canvas.px(1), (150, 150, 150))
        if self._last_obs is not None:
            marker_x = float(self._last_obs[0]) * h
            colour = draw.BALL_ORANGE if self._in_view else (150, 90, 40)
            canvas.circle((marker_x, y_mid), half_strip * 0.8, colour)
        return canvas.to_array()
