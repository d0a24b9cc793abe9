"""The RBF-network "policy" of EQ-learning: ``U(x, a) = sum_m W_m(a) B_m(x)`` (eq. 3)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Literal

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import PyTorchObs, Schedule

from eqsb3 import basis as bf
from eqsb3 import serialization as ser

BasisKind = Literal["gaussian", "rectangular"]

#: Default Gaussian width: ``sigma_i = DEFAULT_WIDTH_SCALE * cell size along axis i``. The paper
#: gives no width; see the README ("Gaussian width") for the measurement behind this value.
DEFAULT_WIDTH_SCALE = 1.15
#: Default cells per observation axis (the paper's 4 x 4 grid in 2-D).
DEFAULT_CELLS_PER_AXIS = 4

_BASIS_BUFFERS = ("centers", "covariances", "weights", "cell_low", "cell_high", "space_high")


class RBFPolicy(BasePolicy):
    """Radial-basis-function network over a continuous observation space (eqs. 3-5, 27).

    The action-value function is ``U(x, a) = sum_m W_m(a) B_m(x)`` (eq. 3) with rectangular
    (eq. 4) or Gaussian (eq. 5) basis functions ``B_m``. Basis functions start on a regular
    ``grid`` over the observation space's finite bounds, centred at the cell midpoints; the
    unification stage (:class:`~eqsb3.unification.UnificationCallback`) later merges them, so
    the number of functions ``N`` changes during training.

    Rectangular cells are half-open, ``[low, high)`` per axis, except that the upper bound of
    the space belongs to the last cell: every observation lies in exactly one cell and
    EQ-learning is exactly tabular Q-learning.

    All state lives in torch buffers (``centers`` (N, d), ``covariances`` (N, d, d), ``weights``
    (N, K), plus the cell edges of a rectangular basis), so ``state_dict``, SB3's
    ``get_parameters`` and saving work as for any SB3 policy. They are float64 and CPU-only:
    EQ's per-step arithmetic runs in numpy on views of the same memory (on tensors this small,
    torch's per-operation overhead would dominate SB3's whole step loop).

    :param observation_space: a ``Box`` observation space (flat, any dimension)
    :param action_space: a ``Discrete`` action space with ``K`` actions
    :param lr_schedule: learning-rate schedule (unused by the policy: EQ applies it in ``train``)
    :param basis: ``"gaussian"`` (eq. 5) or ``"rectangular"`` (eq. 4)
    :param grid: cells per observation axis; default 4 per axis
    :param centers: explicit centres, shape (N, d), instead of a grid (Gaussian basis only)
    :param covariances: explicit covariances (N, d, d), or per-axis variances (N, d)
        (Gaussian basis only; default: from ``width_scale`` and the grid cell size)
    :param grid_bounds: ``[low, high]`` of the region the grid covers (default: the
        observation space's bounds), e.g. ``[[90], [270]]`` for the goalie, whose angle never
        leaves (90, 270) during an episode. Outside it a rectangular basis has no active cell:
        ``U = 0`` and nothing is learned there.
    :param width_scale: Gaussian standard deviation per axis as a multiple of the grid cell
        size (eq. 5)
    :param temperature: ``T`` of the Boltzmann action selection (eq. 27)
    :param normalize_output: ``False`` (the paper): ``U = sum_m W_m B_m`` (eq. 3).
        ``True``: ``U = sum_m W_m B_m / sum_j B_j``, the normalized RBF network whose exact LMS
        gradient is the normalized step of eq. 10; identical for a rectangular basis.
    :param initial_value: initial value of every weight ``W_m(a)`` (the paper: 0)

    On an observation space with infinite bounds (e.g. CartPole-v1's velocities) and no
    explicit ``centers``, the Gaussian basis starts empty (``N = 0``, ``U = 0``): growth
    (``UnificationCallback(growth=Growth(...))``) places the functions where the agent goes.
    A policy with no basis function learns nothing.

    Far from every Gaussian (possible only with explicit centres on an unbounded space), the
    unnormalized ``U`` is 0 whatever the weights, while the normalized step of eq. 10 still
    goes to the nearest function: repeated visits there keep growing its weights. Use
    ``normalize_output=True`` or centres that cover the states the env visits.
    """

    centers: th.Tensor
    covariances: th.Tensor
    weights: th.Tensor
    cell_low: th.Tensor
    cell_high: th.Tensor
    space_high: th.Tensor

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Schedule | None = None,
        basis: BasisKind = "gaussian",
        grid: Sequence[int] | None = None,
        centers: Sequence[Sequence[float]] | np.ndarray | None = None,
        covariances: Sequence[Any] | np.ndarray | None = None,
        grid_bounds: Sequence[Sequence[float]] | None = None,
        width_scale: float = DEFAULT_WIDTH_SCALE,
        temperature: float = 0.1,
        normalize_output: bool = False,
        initial_value: float = 0.0,
        **kwargs: Any,
    ) -> None:
        kwargs.pop("use_sde", None)  # passed by OffPolicyAlgorithm to every policy
        kwargs.pop("normalize_images", None)  # saved by BaseModel; observations are not images
        if not isinstance(observation_space, spaces.Box) or len(observation_space.shape) != 1:
            raise ValueError(
                f"RBFPolicy needs a flat Box observation space, got {observation_space}; "
                "wrap the env (e.g. gymnasium.wrappers.FlattenObservation)"
            )
        if not isinstance(action_space, spaces.Discrete):
            raise ValueError(f"RBFPolicy needs a Discrete action space, got {action_space}")
        if basis not in ("gaussian", "rectangular"):
            raise ValueError(f"basis must be 'gaussian' or 'rectangular', not {basis!r}")
        if not temperature > 0:
            raise ValueError(f"temperature must be > 0, got {temperature}")
        if not width_scale > 0:
            raise ValueError(f"width_scale must be > 0, got {width_scale}")
        super().__init__(observation_space, action_space, normalize_images=False, **kwargs)

        self.basis = basis
        self.grid = None if grid is None else tuple(int(g) for g in grid)
        self.grid_bounds = (
            None if grid_bounds is None else [np.asarray(v, dtype=np.float64).tolist() for v in grid_bounds]
        )
        self.width_scale = float(width_scale)
        self.temperature = float(temperature)
        self.normalize_output = bool(normalize_output)
        self.initial_value = float(initial_value)
        self._user_centers = None if centers is None else np.asarray(centers, dtype=np.float64).tolist()
        self._user_covariances = (
            None if covariances is None else np.asarray(covariances, dtype=np.float64).tolist()
        )
        self.n_actions = int(action_space.n)
        self.rng = np.random.default_rng()
        #: Bumped whenever the basis geometry changes (a merge, a load): cached activations
        #: computed under an older version are stale.
        self.version = 0
        self._build()

    # ------------------------------------------------------------------ construction
    def _build(self) -> None:
        low = self.observation_space.low.astype(np.float64)
        high = self.observation_space.high.astype(np.float64)
        d = low.shape[0]
        if self.grid_bounds is not None:
            low, high = (np.asarray(v, dtype=np.float64).reshape(d) for v in self.grid_bounds)
            if not np.all(high > low):
                raise ValueError(f"grid_bounds must have high > low, got {self.grid_bounds}")
        finite = bool(np.all(np.isfinite(low)) and np.all(np.isfinite(high)))
        grid = self.grid or (DEFAULT_CELLS_PER_AXIS,) * d

        if self.basis == "rectangular":
            if self._user_centers is not None or self._user_covariances is not None:
                raise ValueError("explicit centers/covariances are for the Gaussian basis; use grid")
            if not finite:
                raise ValueError("the rectangular basis needs finite observation bounds")
            cell_low, cell_high, centers = bf.grid_cells(low, high, grid)
            half = 0.5 * (cell_high - cell_low)
            covariances = np.stack([np.diag(h**2) for h in half])  # for drawing only
            space_high = high
        else:
            if self._user_centers is not None:
                centers = np.asarray(self._user_centers, dtype=np.float64).reshape(-1, d)
                cell = (high - low) / np.asarray(grid) if finite else None
            elif not finite:
                if self.grid is not None:
                    raise ValueError(
                        f"grid {self.grid} needs finite observation bounds; set grid_bounds, pass "
                        "centers/covariances, or leave grid unset to start with no basis functions"
                    )
                # no grid can be placed: start with no basis functions, for growth to place them
                centers = np.zeros((0, d))
                cell = None
            else:
                _, _, centers = bf.grid_cells(low, high, grid)
                cell = (high - low) / np.asarray(grid, dtype=np.float64)
            if self._user_covariances is not None:
                cov = np.asarray(self._user_covariances, dtype=np.float64)
                if cov.ndim == 2:
                    cov = np.stack([np.diag(v) for v in cov])
                covariances = cov.reshape(centers.shape[0], d, d)
            elif cell is not None:
                sigma = self.width_scale * cell  # eq. 5: sigma_i = width_scale x cell size
                covariances = np.repeat(np.diag(sigma**2)[None], centers.shape[0], axis=0)
            elif centers.shape[0] == 0:
                covariances = np.zeros((0, d, d))
            else:
                raise ValueError("explicit centers on an unbounded space need explicit covariances")
            cell_low = cell_high = np.zeros((0, d))
            space_high = high if finite else np.zeros(d)
            if not np.all(np.linalg.eigvalsh(covariances) > 0):
                raise ValueError("every covariance must be symmetric positive definite")

        weights = np.full((centers.shape[0], self.n_actions), self.initial_value, dtype=np.float64)
        self._set_buffers(
            centers=centers,
            covariances=covariances,
            weights=weights,
            cell_low=cell_low,
            cell_high=cell_high,
            space_high=space_high,
        )

    def _set_buffers(self, **arrays: np.ndarray) -> None:
        for name, value in arrays.items():
            array = np.ascontiguousarray(value, dtype=np.float64)
            self.register_buffer(name, th.from_numpy(array.copy()))
        self._refresh()

    def _refresh(self) -> None:
        """Rebuild the numpy views of the buffers and the quantities derived from them."""
        for name in _BASIS_BUFFERS:
            tensor = getattr(self, name)
            if tensor.device.type != "cpu":
                raise ValueError("RBFPolicy keeps its buffers on the CPU (use device='cpu')")
        # numpy views share memory with the tensors: writing to them updates the state_dict
        self.w_np: np.ndarray = self.weights.numpy()
        self.mu_np: np.ndarray = self.centers.numpy()
        self.cov_np: np.ndarray = self.covariances.numpy()
        self.low_np: np.ndarray = self.cell_low.numpy()
        self.high_np: np.ndarray = self.cell_high.numpy()
        self.space_high_np: np.ndarray = self.space_high.numpy()
        self.precisions: np.ndarray = np.linalg.inv(self.cov_np) if len(self.cov_np) else self.cov_np
        off_diag = self.cov_np - np.einsum("nii->ni", self.cov_np)[..., None] * np.eye(self.cov_np.shape[-1])
        self._diagonal = bool(np.all(off_diag == 0))
        #: the one-observation path of features() applies: Gaussians, diagonal covariances, N > 0
        self._diagonal_gaussians = self.basis == "gaussian" and self._diagonal and len(self.mu_np) > 0
        self._half_inv_var: np.ndarray = -0.5 * np.einsum("nii->ni", self.precisions)
        # the same numbers axis by axis, (d, N), for the one-observation path of features()
        self._mu_t: np.ndarray = np.ascontiguousarray(self.mu_np.T)
        self._half_inv_var_t: np.ndarray = np.ascontiguousarray(self._half_inv_var.T)
        self.version += 1

    def _apply(self, fn: Any, recurse: bool = True) -> RBFPolicy:
        # .to(device) / .double() replace the buffers: rebuild the numpy views afterwards
        super()._apply(fn, recurse)
        if all(hasattr(self, name) for name in _BASIS_BUFFERS):
            self._refresh()
        return self

    def _load_from_state_dict(
        self,
        state_dict: dict[str, th.Tensor],
        prefix: str,
        local_metadata: dict[str, Any],
        strict: bool,
        missing_keys: list[str],
        unexpected_keys: list[str],
        error_msgs: list[str],
    ) -> None:
        # The number of basis functions changes with every merge: take the stored shapes
        # (not an error) before torch copies the values in.
        for name in _BASIS_BUFFERS:
            key = prefix + name
            if key in state_dict and tuple(state_dict[key].shape) != tuple(getattr(self, name).shape):
                self.register_buffer(name, th.empty(state_dict[key].shape, dtype=th.float64))
        super()._load_from_state_dict(
            state_dict, prefix, local_metadata, strict, missing_keys, unexpected_keys, error_msgs
        )
        self._refresh()

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            basis=self.basis,
            grid=self.grid,
            grid_bounds=self.grid_bounds,
            centers=self._user_centers,
            covariances=self._user_covariances,
            width_scale=self.width_scale,
            temperature=self.temperature,
            normalize_output=self.normalize_output,
            initial_value=self.initial_value,
        )
        return data

    def save(self, path: str) -> None:
        """SB3's policy file (``th.save`` of the state dict and the constructor parameters),
        with the spaces as JSON descriptions, so that :meth:`load` needs no pickle."""
        data = self._get_constructor_parameters()
        for key in ("observation_space", "action_space"):
            data[key] = ser.describe_space(data[key])
        th.save({"state_dict": self.state_dict(), "data": data}, path)

    @classmethod
    def load(cls, path: str, device: th.device | str = "auto") -> RBFPolicy:  # type: ignore[override]
        """Read a file written by :meth:`save` with ``torch.load(weights_only=True)``: tensors,
        numbers, strings and containers only, never a pickle.

        :raises ModelFileError: (one line, naming the file) when it cannot be read
        """
        try:
            saved = th.load(path, map_location="cpu", weights_only=True)
            data = dict(saved["data"])
            for key in ("observation_space", "action_space"):
                data[key] = ser.build(data[key], {}, object)
            model = cls(**data)
            model.load_state_dict(saved["state_dict"])
        except Exception as exc:  # torch and the constructor raise many types for a bad file
            first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
            raise ser.ModelFileError(f"{path}: not a readable RBFPolicy file ({first})") from None
        return model

    # ------------------------------------------------------------------ basis state
    @property
    def n_basis(self) -> int:
        """The current number of basis functions ``N``."""
        return int(self.centers.shape[0])

    @property
    def diagonal_axes(self) -> tuple[np.ndarray, np.ndarray] | None:
        """``(centers.T, -precisions[:, i, i].T / 2)``, both (d, N), when every covariance is
        diagonal (:func:`eqsb3.basis.nearest_basis`'s fast path), else None."""
        return (self._mu_t, self._half_inv_var_t) if self._diagonal else None

    def nearest_basis(self, x: np.ndarray) -> tuple[int, float]:
        """The function most active at ``x`` (shape (d,)) and its squared Mahalanobis distance
        (eq. 15): :func:`eqsb3.basis.nearest_basis` on this basis, by its fast path when diagonal."""
        return bf.nearest_basis(x, self.mu_np, self.precisions, self.diagonal_axes)

    def set_basis(self, centers: np.ndarray, covariances: np.ndarray, weights: np.ndarray) -> None:
        """Replace the Gaussian basis (used by the unification stage after a merge or an insertion).

        :param centers: shape (N, d)
        :param covariances: shape (N, d, d)
        :param weights: shape (N, K)
        """
        if self.basis != "gaussian":
            raise ValueError("only a Gaussian basis can be reshaped")
        d = self.observation_space.shape[0]
        self._set_buffers(
            centers=np.reshape(centers, (-1, d)),
            covariances=np.reshape(covariances, (-1, d, d)),
            weights=np.reshape(weights, (-1, self.n_actions)),
        )

    def reseed(self, seed: int | None) -> None:
        """Seed the generator of the Boltzmann draws (eq. 27)."""
        self.rng = np.random.default_rng(seed)

    # ------------------------------------------------------------------ evaluation
    def features(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Activations of every basis function at every observation.

        :param x: observations, shape (B, d)
        :return: ``(b, phi)``: ``b[i, m] = B_m(x_i)`` (eqs. 4-5) and
            ``phi[i, m] = B_m(x_i) / sum_j B_j(x_i)`` (eq. 10), both (B, N)
        """
        # this runs once per step: in-place ufuncs keep it to a few numpy calls
        if self._diagonal_gaussians and x.shape[0] == 1:
            # one observation (a step of one env): the same arithmetic on (d, N), bit for bit
            # float64 arithmetic on float32 observations (exact): cast in the ufunc, not by its
            # slower mixed-type loop
            diff = np.subtract(x.T, self._mu_t, dtype=np.float64)
            np.multiply(diff, diff, out=diff)
            np.multiply(diff, self._half_inv_var_t, out=diff)
            d = diff.shape[0]
            if d == 2:  # numpy reduces two numbers to their sum, one number to itself
                z1 = diff[0:1] + diff[1:2]  # -d^2 / 2, eq. 15, shape (1, N)
            else:
                z1 = diff[0:1] if d == 1 else np.add.reduce(diff, axis=0, keepdims=True)
            b1 = np.exp(z1)  # eq. 5
            total1 = np.add.reduce(b1, axis=None)
            if total1 > 1e-250:
                return b1, b1 / total1  # eq. 10
            return b1, bf.normalized_gaussian_activations(-2.0 * z1)  # eq. 10
        if x.shape[0] * self.mu_np.size > CHUNK_ELEMENTS:  # a large batch (a figure's mesh): in chunks
            rows = max(1, CHUNK_ELEMENTS // self.mu_np.size)  # of the (B, N, d) temporaries below
            parts = [self.features(x[i : i + rows]) for i in range(0, x.shape[0], rows)]
            return np.concatenate([b for b, _ in parts]), np.concatenate([phi for _, phi in parts])
        if self.basis == "rectangular":
            b = bf.rectangular_activations(x, self.low_np, self.high_np, self.space_high_np)  # eq. 4
            return b, bf.normalize_activations(b)  # eq. 10
        if self.mu_np.shape[0] == 0:  # no basis function yet: U = 0 and nothing to update
            b = np.zeros((x.shape[0], 0))
            return b, b
        if self._diagonal:
            diff = x[:, None, :] - self.mu_np
            np.multiply(diff, diff, out=diff)
            np.multiply(diff, self._half_inv_var, out=diff)
            z = _sum_last_axis(diff)  # -d^2 / 2, eq. 15 with diagonal covariances
        else:
            z = -0.5 * bf.mahalanobis_sq(x, self.mu_np, self.precisions)  # eq. 15
        b = np.exp(z)  # eq. 5
        total = np.add.reduce(b, axis=1, keepdims=True)
        if np.minimum.reduce(total, axis=None) > 1e-250:
            return b, b / total  # eq. 10
        # far from every centre the sum underflows: take the ratio in the log domain
        return b, bf.normalized_gaussian_activations(-2.0 * z)  # eq. 10

    def utilities(self, b: np.ndarray, phi: np.ndarray) -> np.ndarray:
        """``U(x, .)`` from the activations of :meth:`features` (eq. 3), shape (B, K)."""
        return (phi if self.normalize_output else b) @ self.w_np  # eq. 3

    def q_values(self, obs: np.ndarray | th.Tensor) -> np.ndarray:
        """``U(x, a)`` (eq. 3) for a batch of observations.

        :param obs: shape (B, d) (or (d,) for one observation)
        :return: numpy array of shape (B, K)
        """
        x = obs.detach().cpu().numpy() if isinstance(obs, th.Tensor) else np.asarray(obs)
        x = np.asarray(x, dtype=np.float64).reshape(-1, self.observation_space.shape[0])
        return self.utilities(*self.features(x))

    def action_probabilities(self, obs: np.ndarray | th.Tensor) -> np.ndarray:
        """Boltzmann action probabilities ``p(x, a)`` (eq. 27), shape (B, K)."""
        return bf.boltzmann(self.q_values(obs), self.temperature)  # eq. 27

    def select_actions(
        self, u: np.ndarray, deterministic: bool, gumbel: np.ndarray | None = None
    ) -> np.ndarray:
        """Greedy argmax, or a Boltzmann draw with temperature T (eq. 27), per row of ``u``
        (from :attr:`rng`, or from Gumbel noise ``gumbel`` drawn from it beforehand)."""
        if deterministic:
            return u.argmax(axis=1)
        return bf.sample_boltzmann(u, self.temperature, self.rng, gumbel)  # eq. 27

    def _predict(self, observation: PyTorchObs, deterministic: bool = False) -> th.Tensor:
        assert isinstance(observation, th.Tensor)
        actions = self.select_actions(self.q_values(observation), deterministic)
        return th.as_tensor(actions, dtype=th.long)

    def forward(self, obs: th.Tensor, deterministic: bool = False) -> th.Tensor:
        return self._predict(obs, deterministic=deterministic)


#: the most elements of the (B, N, d) temporaries of :meth:`RBFPolicy.features` (8 MB of float64)
CHUNK_ELEMENTS = 1 << 20


def _sum_last_axis(a: np.ndarray) -> np.ndarray:
    """``np.add.reduce(a, axis=-1)`` to the bit, cheaper on the 1- and 2-D observations of the
    shipped tasks: numpy reduces two numbers to their sum and one number to itself."""
    d = a.shape[-1]
    if d == 2:
        return a[..., 0] + a[..., 1]
    if d == 1:
        return a[..., 0]
    return np.add.reduce(a, axis=-1)
