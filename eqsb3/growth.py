"""Where new basis functions come from: growth of the RBF network (beyond the paper).

The paper's basis can only shrink: unification merges functions, nothing adds them, so a
grid too coarse somewhere can never be refined and a space with infinite bounds cannot be
covered at all. :class:`Growth` adds Gaussians in the spirit of Platt's resource-allocating
network (RAN, "A resource-allocating network for function interpolation", Neural
Computation 3(2), 1991): a new function is centred on the visited state ``x`` when

- ``x`` is poorly covered: the largest activation ``max_m B_m(x)`` (eq. 5) is below
  ``coverage``, and
- (optionally, ``error_factor > 0``) the TD error there is large: ``|delta| > error_factor x``
  the running root-mean-square TD error, a threshold that means the same whatever the
  reward scale.

The new function takes the covariance of its nearest neighbour (the most active function at
``x``; with no function yet, ``width`` per axis) and weights that leave ``U(x, .)`` unchanged
(:func:`eqsb3.basis.insertion_weights`). It is appended as the last basis function; the
count never exceeds ``max_basis``. Growth runs inside the unification stage
(:class:`~eqsb3.unification.UnificationCallback` with ``growth=Growth(...)``), which keeps
its ``S`` matrix in step (a new function gets zero rows and columns) and saves both
together.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from eqsb3 import basis as bf
from eqsb3.policies import DEFAULT_CELLS_PER_AXIS, RBFPolicy

#: Standard deviation of a function inserted with no neighbour, on an axis with infinite
#: bounds (a finite axis takes the policy's default grid cell, as a 4-per-axis grid would).
DEFAULT_UNBOUNDED_WIDTH = 1.0


class Growth:
    """Insert Gaussian basis functions where the visited states are poorly covered.

    :param coverage: insert at ``x`` when ``max_m B_m(x) < coverage`` (in (0, 1]); 0.1 means
        ``x`` lies more than 2.15 standard deviations (Mahalanobis) from every centre
    :param error_factor: also require ``|delta(x)| > error_factor`` x the running RMS TD error
        (0: coverage alone decides)
    :param error_beta: smoothing rate of the running mean squared TD error, in (0, 1]
    :param max_basis: never grow beyond this many basis functions (``None``: no cap)
    :param width: standard deviation per axis (a number or one per axis) of a function
        inserted when there is none yet; ``None``: ``width_scale`` x the cell of the policy's
        default grid (4 cells per axis) on finite axes, ``DEFAULT_UNBOUNDED_WIDTH`` on
        infinite ones
    """

    def __init__(
        self,
        coverage: float = 0.1,
        error_factor: float = 0.0,
        error_beta: float = 0.01,
        max_basis: int | None = None,
        width: float | Sequence[float] | None = None,
    ) -> None:
        if not 0.0 < coverage <= 1.0:
            raise ValueError(f"coverage must be in (0, 1], got {coverage}")
        if not error_factor >= 0.0:
            raise ValueError(f"error_factor must be >= 0, got {error_factor}")
        if not 0.0 < error_beta <= 1.0:
            raise ValueError(f"error_beta must be in (0, 1], got {error_beta}")
        if max_basis is not None and max_basis < 1:
            raise ValueError(f"max_basis must be >= 1, got {max_basis}")
        if width is not None and not np.all(np.asarray(width, dtype=np.float64) > 0):
            raise ValueError(f"width must be > 0, got {width}")
        self.coverage = float(coverage)
        self.error_factor = float(error_factor)
        self.error_beta = float(error_beta)
        self.max_basis = None if max_basis is None else int(max_basis)
        self.width = None if width is None else np.asarray(width, dtype=np.float64).tolist()
        #: insertions done so far (cumulative over learn() calls)
        self.n_insertions = 0
        #: running (bias-corrected) mean squared TD error and the number of errors seen
        self.td_ms = 0.0
        self.n_errors = 0

    # ------------------------------------------------------------------ the rule
    def default_covariance(self, policy: RBFPolicy) -> np.ndarray:
        """The covariance of a function inserted into an empty basis, shape (d, d)."""
        space = policy.observation_space
        low, high = space.low.astype(np.float64), space.high.astype(np.float64)  # type: ignore[attr-defined]
        if policy.grid_bounds is not None:
            low, high = (np.asarray(v, dtype=np.float64).reshape(low.shape) for v in policy.grid_bounds)
        if self.width is not None:
            sigma = np.broadcast_to(np.asarray(self.width, dtype=np.float64), low.shape).copy()
        else:
            span = high - low
            sigma = np.where(
                np.isfinite(span),
                policy.width_scale * np.where(np.isfinite(span), span, 0.0) / DEFAULT_CELLS_PER_AXIS,
                DEFAULT_UNBOUNDED_WIDTH,
            )
        return np.diag(sigma**2)

    def wants(self, policy: RBFPolicy, x: np.ndarray, td: float | None = None) -> bool:
        """Whether a function should be inserted at ``x`` (before :meth:`observe` sees ``td``)."""
        if self.max_basis is not None and policy.n_basis >= self.max_basis:
            return False
        if policy.n_basis > 0:
            _, d2 = policy.nearest_basis(x)
            if not np.exp(-0.5 * d2) < self.coverage:  # eq. 5: the largest activation at x
                return False
        if self.error_factor > 0.0 and td is not None and self.n_errors > 0:
            return abs(td) > self.error_factor * np.sqrt(self.mean_squared_error)
        return True

    @property
    def mean_squared_error(self) -> float:
        """The running mean squared TD error (bias-corrected exponential average)."""
        if self.n_errors == 0:
            return 0.0
        return self.td_ms / (1.0 - (1.0 - self.error_beta) ** self.n_errors)

    def observe(self, td: float) -> None:
        """Add one TD error to the running mean square."""
        self.td_ms = (1.0 - self.error_beta) * self.td_ms + self.error_beta * float(td) ** 2
        self.n_errors += 1

    def insert(self, policy: RBFPolicy, x: np.ndarray) -> None:
        """Append a Gaussian centred at ``x`` that keeps ``U(x, .)`` unchanged.

        Its covariance is that of the most active function at ``x`` (its nearest neighbour in
        the neighbour's own metric), or :meth:`default_covariance` in an empty basis; its
        weights come from :func:`eqsb3.basis.insertion_weights`.
        """
        x = np.asarray(x, dtype=np.float64).reshape(-1)
        if policy.n_basis > 0:
            n, _ = policy.nearest_basis(x)
            cov = policy.cov_np[n].copy()
            u = policy.q_values(x[None])[0]
        else:
            cov = self.default_covariance(policy)
            u = np.full(policy.n_actions, policy.initial_value)
        w = bf.insertion_weights(u, policy.normalize_output)
        policy.set_basis(
            np.vstack([policy.mu_np, x[None]]),
            np.concatenate([policy.cov_np, cov[None]]),
            np.vstack([policy.w_np, w[None]]),
        )
        self.n_insertions += 1

    def step(self, policy: RBFPolicy, x: np.ndarray, td: Sequence[float] | None = None) -> int:
        """Grow at each of a batch of visited states, one after another.

        :param policy: the policy to grow
        :param x: the states the actions were taken in, shape (B, d)
        :param td: their TD errors (needed when ``error_factor > 0``)
        :return: the number of functions inserted
        """
        inserted = 0
        for i, xi in enumerate(np.asarray(x, dtype=np.float64).reshape(len(x), -1)):
            delta = None if td is None else float(td[i])
            if self.wants(policy, xi, delta):
                self.insert(policy, xi)
                inserted += 1
            if delta is not None:
                self.observe(delta)
        return inserted

    # ------------------------------------------------------------------ persistence
    def state_dict(self) -> dict[str, Any]:
        """The rule's state (JSON-ready)."""
        return {"n_insertions": self.n_insertions, "td_ms": self.td_ms, "n_errors": self.n_errors}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore a state from :meth:`state_dict`."""
        self.n_insertions = int(state["n_insertions"])
        self.td_ms = float(state["td_ms"])
        self.n_errors = int(state["n_errors"])
