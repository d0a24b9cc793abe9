"""Tiny numpy-only drawing helpers for the envs' ``rgb_array`` renders.

No display or drawing library is needed: a :class:`Canvas` maps a rectangle of the
world (metres, y pointing up) onto a pixel grid and fills shapes by evaluating an
inside-test on the pixel centres of each shape's bounding box. Shapes are drawn at
``supersample`` times the output resolution and averaged down, which gives cheap
anti-aliasing.

Colours are RGB triples of ints in [0, 255]; ``alpha`` in [0, 1] blends a shape over
what is already drawn.
"""

from collections.abc import Callable, Sequence

import gymnasium as gym
import numpy as np
import numpy.typing as npt

Color = tuple[int, int, int]
Point = tuple[float, float] | Sequence[float] | npt.NDArray[np.floating]

# A shared palette so both envs read the same way.
FIELD_GREEN: Color = (46, 139, 70)
FIELD_LINE: Color = (235, 235, 235)
ROBOT_BLUE: Color = (30, 60, 200)
HEADING: Color = (255, 255, 255)
CONE_YELLOW: Color = (255, 230, 80)
BALL_ORANGE: Color = (255, 120, 0)
GOAL_GREY: Color = (200, 200, 210)
GOAL_FRAME: Color = (40, 40, 40)
BAND_CYAN: Color = (120, 230, 255)
GOAL_VECTOR: Color = (240, 240, 60)
BALL_VECTOR: Color = (230, 70, 200)
DARK: Color = (20, 20, 20)


class Canvas:
    """An RGB pixel buffer showing the world rectangle ``xlim`` x ``ylim``.

    Args:
        width: output width in pixels.
        xlim: world ``(x_min, x_max)`` shown across the width.
        ylim: world ``(y_min, y_max)`` shown from the bottom row to the top row.
        background: fill colour.
        supersample: internal resolution factor used for anti-aliasing.

    The output height follows from the world aspect ratio.
    """

    def __init__(
        self,
        width: int,
        xlim: tuple[float, float],
        ylim: tuple[float, float],
        background: Color = (255, 255, 255),
        supersample: int = 2,
    ) -> None:
        if width <= 0 or supersample <= 0:
            raise ValueError(f"width and supersample must be positive, got {width}, {supersample}")
        if xlim[1] <= xlim[0] or ylim[1] <= ylim[0]:
            raise ValueError(f"empty world rectangle xlim={xlim}, ylim={ylim}")
        self.supersample = int(supersample)
        self.xlim = (float(xlim[0]), float(xlim[1]))
        self.ylim = (float(ylim[0]), float(ylim[1]))
        self.width = int(width)
        self.height = max(1, round(width * (ylim[1] - ylim[0]) / (xlim[1] - xlim[0])))
        self._w = self.width * self.supersample
        self._h = self.height * self.supersample
        # pixels per world unit, at the internal resolution
        self.scale = self._w / (self.xlim[1] - self.xlim[0])
        self._buf = np.empty((self._h, self._w, 3), dtype=np.float32)
        self._buf[:] = np.asarray(background, dtype=np.float32)
        self._clip: tuple[float, float, float, float] | None = None

    def set_clip(self, box: tuple[float, float, float, float] | None) -> None:
        """Restrict drawing to the world box ``(x_min, y_min, x_max, y_max)`` (``None``: no clip)."""
        self._clip = box

    # ---- coordinates -------------------------------------------------------------
    def to_px(self, x: npt.ArrayLike, y: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """World coordinates -> internal (column, row) pixel coordinates (float)."""
        col = (np.asarray(x, dtype=np.float64) - self.xlim[0]) * self.scale
        row = (self.ylim[1] - np.asarray(y, dtype=np.float64)) * self.scale
        return col, row

    def px(self, n_output_pixels: float) -> float:
        """A length given in output pixels, expressed in world units."""
        return n_output_pixels * self.supersample / self.scale

    # ---- core fill -----------------------------------------------------------------
    def _fill(
        self,
        bbox: tuple[float, float, float, float],
        inside: Callable[[np.ndarray, np.ndarray], np.ndarray],
        color: Color,
        alpha: float,
    ) -> None:
        """Blend ``color`` into pixels whose centre (world coords) passes ``inside``.

        ``bbox`` is the world box (x_min, y_min, x_max, y_max) holding the shape.
        """
        if self._clip is not None:
            cx0, cy0, cx1, cy1 = self._clip
            bbox = (max(bbox[0], cx0), max(bbox[1], cy0), min(bbox[2], cx1), min(bbox[3], cy1))
            if bbox[0] > bbox[2] or bbox[1] > bbox[3]:
                return
        c0, r1 = self.to_px(bbox[0], bbox[1])
        c1, r0 = self.to_px(bbox[2], bbox[3])
        i0, i1 = max(int(np.floor(r0)), 0), min(int(np.ceil(r1)) + 1, self._h)
        j0, j1 = max(int(np.floor(c0)), 0), min(int(np.ceil(c1)) + 1, self._w)
        if i0 >= i1 or j0 >= j1:
            return
        cols = np.arange(j0, j1, dtype=np.float64) + 0.5
        rows = np.arange(i0, i1, dtype=np.float64) + 0.5
        wx = self.xlim[0] + cols / self.scale
        wy = self.ylim[1] - rows / self.scale
        gx, gy = np.meshgrid(wx, wy)
        mask = inside(gx, gy)
        if self._clip is not None:
            cx0, cy0, cx1, cy1 = self._clip
            mask &= (gx >= cx0) & (gx <= cx1) & (gy >= cy0) & (gy <= cy1)
        if not mask.any():
            return
        region = self._buf[i0:i1, j0:j1]
        col = np.asarray(color, dtype=np.float32)
        if alpha >= 1.0:
            region[mask] = col
        else:
            region[mask] = (1.0 - alpha) * region[mask] + alpha * col

    # ---- shapes --------------------------------------------------------------------
    def fill(self, color: Color) -> None:
        """Fill the whole canvas."""
        self._buf[:] = np.asarray(color, dtype=np.float32)

    def rect(self, x0: float, y0: float, x1: float, y1: float, color: Color, alpha: float = 1.0) -> None:
        """Axis-aligned filled rectangle between corners (x0, y0) and (x1, y1)."""
        xa, xb = min(x0, x1), max(x0, x1)
        ya, yb = min(y0, y1), max(y0, y1)
        self._fill(
            (xa, ya, xb, yb),
            lambda gx, gy: (gx >= xa) & (gx <= xb) & (gy >= ya) & (gy <= yb),
            color,
            alpha,
        )

    def circle(self, center: Point, radius: float, color: Color, alpha: float = 1.0) -> None:
        """Filled disc of world radius ``radius``."""
        cx, cy = float(center[0]), float(center[1])
        r2 = radius * radius
        self._fill(
            (cx - radius, cy - radius, cx + radius, cy + radius),
            lambda gx, gy: (gx - cx) ** 2 + (gy - cy) ** 2 <= r2,
            color,
            alpha,
        )

    def ring(self, center: Point, radius: float, width: float, color: Color, alpha: float = 1.0) -> None:
        """Circle outline of world radius ``radius`` and world line width ``width``."""
        cx, cy = float(center[0]), float(center[1])
        r_in, r_out = max(radius - width / 2, 0.0), radius + width / 2
        self._fill(
            (cx - r_out, cy - r_out, cx + r_out, cy + r_out),
            lambda gx, gy: (
                ((gx - cx) ** 2 + (gy - cy) ** 2 <= r_out**2) & ((gx - cx) ** 2 + (gy - cy) ** 2 >= r_in**2)
            ),
            color,
            alpha,
        )

    def line(self, p0: Point, p1: Point, width: float, color: Color, alpha: float = 1.0) -> None:
        """Segment from ``p0`` to ``p1`` with round caps and world width ``width``."""
        x0, y0, x1, y1 = float(p0[0]), float(p0[1]), float(p1[0]), float(p1[1])
        h = width / 2
        dx, dy = x1 - x0, y1 - y0
        len2 = dx * dx + dy * dy

        def inside(gx: np.ndarray, gy: np.ndarray) -> np.ndarray:
            if len2 == 0.0:
                t = np.zeros_like(gx)
            else:
                t = np.clip(((gx - x0) * dx + (gy - y0) * dy) / len2, 0.0, 1.0)
            return (gx - (x0 + t * dx)) ** 2 + (gy - (y0 + t * dy)) ** 2 <= h * h

        self._fill((min(x0, x1) - h, min(y0, y1) - h, max(x0, x1) + h, max(y0, y1) + h), inside, color, alpha)

    def polygon(self, points: npt.ArrayLike, color: Color, alpha: float = 1.0) -> None:
        """Filled simple polygon (even-odd rule) given as an (n, 2) array of world points."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        if len(pts) < 3:
            return
        xs, ys = pts[:, 0], pts[:, 1]
        edges = list(zip(pts, np.roll(pts, -1, axis=0), strict=True))

        def inside(gx: np.ndarray, gy: np.ndarray) -> np.ndarray:
            result = np.zeros(gx.shape, dtype=bool)
            for (xa, ya), (xb, yb) in edges:
                if ya == yb:
                    continue
                crosses = (ya > gy) != (yb > gy)
                x_cross = xa + (gy - ya) * (xb - xa) / (yb - ya)
                result ^= crosses & (gx < x_cross)
            return result

        self._fill((xs.min(), ys.min(), xs.max(), ys.max()), inside, color, alpha)

    def wedge(
        self,
        center: Point,
        radius: float,
        start_rad: float,
        end_rad: float,
        color: Color,
        alpha: float = 1.0,
        n_arc: int = 48,
    ) -> None:
        """Filled circular sector from angle ``start_rad`` to ``end_rad`` (counter-clockwise).

        Used for the ball env's camera cone and the goalie's reward band.
        """
        if end_rad < start_rad:
            end_rad += 2 * np.pi
        angles = np.linspace(start_rad, end_rad, n_arc)
        cx, cy = float(center[0]), float(center[1])
        arc = np.stack([cx + radius * np.cos(angles), cy + radius * np.sin(angles)], axis=1)
        self.polygon(np.vstack([[cx, cy], arc]), color, alpha)

    def arrow(self, p0: Point, p1: Point, width: float, color: Color, head: float | None = None) -> None:
        """A line from ``p0`` to ``p1`` with a triangular head at ``p1``."""
        x0, y0, x1, y1 = float(p0[0]), float(p0[1]), float(p1[0]), float(p1[1])
        length = float(np.hypot(x1 - x0, y1 - y0))
        if length == 0.0:
            return
        head = 3.0 * width if head is None else head
        ux, uy = (x1 - x0) / length, (y1 - y0) / length
        bx, by = x1 - head * ux, y1 - head * uy
        self.line((x0, y0), (bx, by), width, color)
        self.polygon(
            [
                (x1, y1),
                (bx - 0.6 * head * uy, by + 0.6 * head * ux),
                (bx + 0.6 * head * uy, by - 0.6 * head * ux),
            ],
            color,
        )

    # ---- output --------------------------------------------------------------------
    def to_array(self) -> npt.NDArray[np.uint8]:
        """The picture as a ``uint8`` array of shape ``(height, width, 3)``."""
        s = self.supersample
        img = self._buf.reshape(self.height, s, self.width, s, 3).mean(axis=(1, 3))
        return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def render_frame_or_warn(
    env: gym.Env, draw_frame: Callable[[], npt.NDArray[np.uint8]]
) -> npt.NDArray[np.uint8] | None:
    """``Env.render`` for both tasks: the frame in ``"rgb_array"`` mode, else Gymnasium's warning.

    :param env: the env being rendered (its ``render_mode`` decides)
    :param draw_frame: draws the current top-down frame
    :return: the frame, or None without a render mode
    """
    if env.render_mode is None:
        gym.logger.warn(
            "You are calling render method without specifying any render mode. "
            'Pass render_mode="rgb_array" to the constructor or to gym.make.'
        )
        return None
    return draw_frame()
