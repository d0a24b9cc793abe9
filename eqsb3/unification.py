"""The unification stage of EQ-learning (eqs. 12-23) as a Stable-Baselines3 callback."""

from __future__ import annotations

import io
import json
import os
import time
from typing import Any, ClassVar, Literal

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import Figure, TensorBoardOutputFormat

from eqsb3 import basis as bf
from eqsb3.growth import Growth

CountOn = Literal["reward", "step", "episode"]
COUNT_ON: tuple[str, ...] = ("reward", "step", "episode")


class UnificationCallback(BaseCallback):
    """Merge pairs of similar basis functions of an :class:`~eqsb3.eq.EQ` model (eqs. 12-23).

    The callback keeps the N x N matrix ``S`` (eqs. 17-18), ``S_nm(0) = 0`` and
    ``S_nm(t+1) = (1 - beta) S_nm(t) + beta s_n(m)``, where ``s_n(m)`` (eq. 16) combines the K-L
    information number of the Boltzmann action distributions at the two centres (eqs. 12-14)
    and the Mahalanobis distance from centre n to centre m in n's metric (eq. 15). ``S`` is not
    symmetric and its diagonal stays 0.

    When its counter ``t`` advances (``count_on``), ``S`` is updated with the current ``s`` once
    per advance (two rewarded envs in one vectorized step advance it twice), then the single
    pair with the largest ``S_nm > threshold`` is merged into one Gaussian by eqs. 19-23: at
    most one merge per update. The merged pair's rows and columns of ``S`` are removed and the
    new function gets ``S = 0`` rows and columns; it is appended as the last basis function.

    Order within an SB3 step: ``env.step`` -> this callback (``S`` update, maybe a merge) ->
    EQ's ``_store_transition`` applies eqs. 9-10 with the basis as it is after the merge.

    Growth (beyond the paper, off by default): with ``growth=Growth(...)`` the stage also
    inserts Gaussians where the visited states are poorly covered (:mod:`eqsb3.growth`),
    before its ``S`` update, at the state each action was taken in. An inserted function is
    appended last with zero rows and columns of ``S``, like a merged one, so growth and
    merging mix freely; ``merge=False`` keeps growth alone.

    Scale-free similarity (beyond the paper, off by default): with ``gap_temperature=c``
    the Boltzmann distributions compared by the K-L term use ``T = c`` x the mean action-value
    gap at the centres (:func:`eqsb3.basis.value_gap_temperature`) instead of the policy's
    ``T``: eq. 16 then means the same whatever the reward scale. ``count_on="episode"``
    makes the counter independent of how often the task rewards. ``value_weight=c`` also
    tells apart functions at different heights of the value function (scale-free too:
    :func:`eqsb3.basis.similarity_matrix`).

    Logs ``eq/n_basis``, ``eq/merges`` and ``eq/insertions`` (cumulative) to the SB3 logger and, when a
    TensorBoard output is configured and ``log_figure`` is on, the figure
    ``eq/basis_allocation`` (centres, 1-sigma ellipses, coloured by greedy action, over the
    greedy action map) at the start of training, after merges (at most
    :attr:`figure_time_share` of the wall time goes to drawing) and at the end.

    :param a: weight of the K-L information number in eq. 16 (paper: 1)
    :param b: weight of the Mahalanobis distance in eq. 16 (paper: 0.5)
    :param beta: summation rate of eq. 18, in [0, 1] (paper: 0.1)
    :param threshold: ``th``: a pair merges when ``S_nm > th`` (paper: 0.25)
    :param weight_rule: eq. 23 as printed (``"paper"``, ``W_n + W_m`` for Gaussians) or the
        value-preserving reading ``W_n B_n(mu_new) + W_m B_m(mu_new)`` (``"preserve"``)
    :param count_on: when ``t`` advances: on every transition with a non-zero reward
        (``"reward"``, the paper: "when the robot is accorded with the reinforcement signal"),
        on every transition (``"step"``) or at every episode end (``"episode"``)
    :param min_basis: never merge below this many basis functions
    :param temperature: ``T`` of the Boltzmann distributions compared by the K-L term
        (eqs. 12-14); default: the policy's own ``T`` (eq. 27), as in the paper (with EQ's
        ``temperature`` schedule: its value at the time)
    :param gap_temperature: instead, that ``T`` as a multiple of the mean action-value gap at
        the centres (scale-free; exclusive with ``temperature``)
    :param value_weight: weight of the value term added to eq. 16 (0: the paper's eq. 16)
    :param growth: insert basis functions too (:class:`~eqsb3.growth.Growth`); ``None``: the
        paper (the basis only shrinks)
    :param merge: merge pairs (the paper); ``False`` with ``growth`` grows only
    :param log_figure: draw the basis allocation to TensorBoard
    :param verbose: 1 prints every merge
    """

    #: the largest share of the training's wall time spent drawing allocation figures after
    #: merges (the first and the final figure are always drawn)
    figure_time_share: ClassVar[float] = 0.02

    def __init__(
        self,
        a: float = 1.0,
        b: float = 0.5,
        beta: float = 0.1,
        threshold: float = 0.25,
        weight_rule: bf.WeightRule = "preserve",
        count_on: CountOn = "reward",
        min_basis: int = 1,
        temperature: float | None = None,
        gap_temperature: float | None = None,
        value_weight: float = 0.0,
        growth: Growth | None = None,
        merge: bool = True,
        log_figure: bool = True,
        verbose: int = 0,
    ) -> None:
        super().__init__(verbose)
        if weight_rule not in bf.WEIGHT_RULES:
            raise ValueError(f"weight_rule must be one of {bf.WEIGHT_RULES}, not {weight_rule!r}")
        if count_on not in COUNT_ON:
            raise ValueError(f"count_on must be one of {COUNT_ON}, not {count_on!r}")
        if not 0.0 <= beta <= 1.0:
            raise ValueError(f"beta must be in [0, 1], got {beta}")
        if min_basis < 1:
            raise ValueError(f"min_basis must be >= 1, got {min_basis}")
        self.a, self.b, self.beta, self.threshold = float(a), float(b), float(beta), float(threshold)
        self.weight_rule = weight_rule
        self.count_on = count_on
        self.min_basis = int(min_basis)
        if temperature is not None and not temperature > 0:
            raise ValueError(f"temperature must be > 0, got {temperature}")
        self.temperature = temperature
        if gap_temperature is not None and not gap_temperature > 0:
            raise ValueError(f"gap_temperature must be > 0, got {gap_temperature}")
        if gap_temperature is not None and temperature is not None:
            raise ValueError("give temperature or gap_temperature, not both")
        self.gap_temperature = gap_temperature
        if not value_weight >= 0:
            raise ValueError(f"value_weight must be >= 0, got {value_weight}")
        self.value_weight = float(value_weight)
        self.growth = growth
        self.merge_pairs = bool(merge)
        self.log_figure = log_figure
        #: the matrix S of eqs. 17-18, [n, m] = S_nm
        self.S: np.ndarray | None = None
        #: how often the counter t of eq. 18 has advanced
        self.t = 0
        #: merges done so far (cumulative over learn() calls)
        self.n_merges = 0
        #: allocation figures written, and the seconds spent drawing and writing them
        self.n_figures = 0
        self.figure_seconds = 0.0
        self._figure_clock: float | None = None  # when the first figure was drawn
        self._figure_pending = False
        # the activations at the centres and center_distances, for _basis_policy at _basis_version
        self._basis_policy: Any = None
        self._basis_version = -1
        self._center_features: tuple[np.ndarray, np.ndarray] | None = None
        self._center_distances: np.ndarray | None = None

    # ------------------------------------------------------------------ SB3 hooks
    def _on_training_start(self) -> None:
        policy = self.model.policy
        if getattr(policy, "basis", None) != "gaussian":
            raise ValueError("UnificationCallback needs an EQ model with a Gaussian basis (eqs. 19-23)")
        n = policy.n_basis
        if self.S is None or self.S.shape != (n, n):
            self.S = np.zeros((n, n))  # eq. 17
        self._log_counts()
        self._draw(force=True)

    @property
    def n_insertions(self) -> int:
        """Insertions done so far by growth (0 without growth)."""
        return 0 if self.growth is None else self.growth.n_insertions

    def _log_counts(self) -> None:
        self.logger.record("eq/n_basis", self.model.policy.n_basis)
        self.logger.record("eq/merges", self.n_merges)
        self.logger.record("eq/insertions", self.n_insertions)

    def _follow_basis(self) -> None:
        """Give functions appended since ``S`` was last sized zero rows and columns (eq. 17)."""
        assert self.S is not None
        n, k = self.model.policy.n_basis, self.S.shape[0]
        if n > k:
            s_new = np.zeros((n, n))
            s_new[:k, :k] = self.S
            self.S = s_new

    def _on_step(self) -> bool:
        if self.growth is not None:
            self.grow()
        if not self.merge_pairs:
            return True
        # the non-zero entries counted on plain floats (cheaper than numpy on a few envs)
        if self.count_on == "reward":
            rewards = self.locals["rewards"].tolist()
            ticks = len(rewards) - rewards.count(0.0)
        elif self.count_on == "step":
            ticks = len(self.locals["rewards"])
        else:
            ticks = self.locals["dones"].tolist().count(True)
        if ticks:
            self.update(ticks)
        return True

    # ------------------------------------------------------------------ the stage itself
    def td_errors(self, x: np.ndarray) -> list[float]:
        """TD errors (eq. 9) of the latest step's transitions under the current weights.

        ``x`` are the states the actions were taken in; the next states are ``new_obs``, or
        the terminal observation of an episode that ended (no bootstrap unless truncated).
        """
        policy = self.model.policy
        x_next = np.array(self.locals["new_obs"], dtype=np.float64).reshape(len(x), -1)
        discounts = np.full(len(x), self.model.gamma)
        for i in np.flatnonzero(self.locals["dones"]):
            info = self.locals["infos"][i]
            if not info.get("TimeLimit.truncated", False):
                discounts[i] = 0.0
            if info.get("terminal_observation") is not None:
                x_next[i] = np.asarray(info["terminal_observation"], dtype=np.float64).reshape(-1)
        actions = np.asarray(self.locals["actions"]).reshape(-1)
        u = policy.q_values(x)
        rewards = np.asarray(self.locals["rewards"], dtype=np.float64)
        target = rewards + discounts * policy.q_values(x_next).max(axis=1)  # eqs. 9, 11
        return (target - u[np.arange(len(x)), actions]).tolist()  # eq. 9

    def grow(self) -> int:
        """Let :attr:`growth` insert functions at the latest step's states (before they are learned).

        :return: the number of functions inserted
        """
        assert self.growth is not None and self.S is not None
        x = np.asarray(self.model._last_obs, dtype=np.float64)  # SB3's state before env.step
        td = self.td_errors(x) if self.growth.error_factor > 0 else None
        inserted = self.growth.step(self.model.policy, x, td)
        if inserted:
            self._follow_basis()
            self._log_counts()
            if self.verbose >= 1:
                print(f"EQ growth at step {self.num_timesteps}: {self.model.policy.n_basis} functions")
            self._draw()
        return inserted

    def kl_temperature(self, u_at_centers: np.ndarray) -> float:
        """``T`` of the distributions compared by eq. 14: the policy's, fixed, or from the value gaps."""
        if self.gap_temperature is not None:
            return bf.value_gap_temperature(u_at_centers, self.gap_temperature)
        return self.model.policy.temperature if self.temperature is None else self.temperature

    def similarities(self) -> np.ndarray:
        """``s_n(m)`` (eq. 16) for the model's current basis, shape (N, N).

        The activations at the centres and the centre-to-centre distances depend on the basis
        only: they are computed once per basis version (``policy.version``), and only the
        values ``U(mu_n, .)`` (the weights) are evaluated at every update.
        """
        policy = self.model.policy
        if self._basis_policy is not policy or self._basis_version != policy.version:
            x = np.asarray(policy.mu_np, dtype=np.float64).reshape(-1, policy.observation_space.shape[0])
            self._center_features = policy.features(x)
            self._center_distances = bf.center_distances(policy.mu_np, policy.precisions)
            self._basis_policy, self._basis_version = policy, policy.version
        assert self._center_features is not None
        u = policy.utilities(*self._center_features)  # U(mu_n, .): eqs. 12-13 at the centres
        temperature = self.kl_temperature(u)
        args = (policy.mu_np, policy.precisions, u, temperature, self.a, self.b, self._center_distances)
        return bf.similarity_matrix(*args, value_weight=self.value_weight)

    def update(self, ticks: int = 1) -> bool:
        """Advance ``t`` by ``ticks`` (eq. 18), then merge the most similar pair if above ``th``.

        :return: whether a merge happened
        """
        assert self.S is not None
        self._follow_basis()
        s = self.similarities()
        keep = (1.0 - self.beta) ** ticks
        self.S = keep * self.S + (1.0 - keep) * s  # eq. 18 applied `ticks` times with the same s
        self.t += ticks
        n_basis = self.S.shape[0]
        if n_basis <= max(self.min_basis, 1):
            return False
        n, m = divmod(int(np.argmax(self.S)), n_basis)  # the row and column of the largest S_nm
        if not self.S[n, m] > self.threshold:
            return False
        self.merge(int(n), int(m))
        return True

    def merge(self, n: int, m: int) -> None:
        """Replace basis functions n and m by their unification (eqs. 19-23)."""
        policy = self.model.policy
        assert self.S is not None
        mu, cov, w = policy.mu_np, policy.cov_np, policy.w_np
        mu_new, cov_new, w_new = bf.merge(
            mu[n], cov[n], w[n], mu[m], cov[m], w[m], self.weight_rule, policy.normalize_output
        )
        rest = [k for k in range(policy.n_basis) if k not in (n, m)]
        policy.set_basis(
            np.vstack([mu[rest], mu_new[None]]),
            np.concatenate([cov[rest], cov_new[None]]),
            np.vstack([w[rest], w_new[None]]),
        )
        s_new = np.zeros((len(rest) + 1, len(rest) + 1))
        s_new[: len(rest), : len(rest)] = self.S[np.ix_(rest, rest)]
        self.S = s_new
        self.n_merges += 1
        self._log_counts()
        if self.verbose >= 1:
            print(f"EQ unification at step {self.num_timesteps}: merged {n} and {m}, {policy.n_basis} left")
        self._draw()

    def _on_rollout_end(self) -> None:
        if self._figure_pending:
            self._draw()  # a merge the time budget held back

    def _on_training_end(self) -> None:
        self._draw(force=True)  # the final allocation

    def _draw(self, force: bool = False) -> None:
        """Write the basis allocation to TensorBoard now, and close the figure.

        The figure goes straight to the TensorBoard outputs (not through ``logger.record``,
        where a figure replaced before the next dump would never be closed), so at most one
        figure is open at a time. Drawings after merges are limited to
        :attr:`figure_time_share` of the training's wall time: a merge that comes while the
        budget is spent is drawn later (at a rollout end or the next merge) with the basis as
        it then is. The first and the final allocation are always drawn (``force``).
        """
        if not self.log_figure:
            return
        outputs = [f for f in self.logger.output_formats if isinstance(f, TensorBoardOutputFormat)]
        if not outputs:
            return
        started = time.perf_counter()
        if self._figure_clock is None:
            self._figure_clock = started
        if not force and self.figure_seconds > self.figure_time_share * (started - self._figure_clock):
            self._figure_pending = True
            return
        from eqsb3.basis_figure import plot_basis_allocation

        metadata = getattr(self.training_env, "metadata", None) or {}
        fig = plot_basis_allocation(
            self.model.policy,
            title=f"{self.model.policy.n_basis} basis functions ({self.n_merges} merges, "
            f"{self.n_insertions} insertions), step {self.num_timesteps}",
            action_names=metadata.get("action_names"),
            axis_labels=metadata.get("observation_names"),
        )
        key, excluded = "eq/basis_allocation", ("stdout", "log", "json", "csv")
        try:
            for output in outputs:
                output.write({key: Figure(fig, close=False)}, {key: excluded}, self.num_timesteps)
        finally:
            import matplotlib.pyplot as plt  # imported by eqsb3.basis_figure, which set the backend

            plt.close(fig)
        self._figure_pending = False
        self.n_figures += 1
        self.figure_seconds += time.perf_counter() - started

    # ------------------------------------------------------------------ persistence
    def state_dict(self) -> dict[str, Any]:
        """The callback's state: ``S``, ``t``, the merge count and growth's state (JSON and arrays only)."""
        state: dict[str, Any] = {
            "S": None if self.S is None else self.S.copy(),
            "t": self.t,
            "n_merges": self.n_merges,
        }
        if self.growth is not None:
            state["growth"] = self.growth.state_dict()
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore a state from :meth:`state_dict`."""
        self.S = None if state["S"] is None else np.asarray(state["S"], dtype=np.float64).copy()
        self.t = int(state["t"])
        self.n_merges = int(state["n_merges"])
        if self.growth is not None and state.get("growth") is not None:
            self.growth.load_state_dict(state["growth"])

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the state to an ``.npz`` file (no pickle)."""
        state = self.state_dict()
        meta = json.dumps({key: value for key, value in state.items() if key != "S"})
        s = np.zeros((0, 0)) if state["S"] is None else state["S"]
        buffer = io.BytesIO()
        np.savez(buffer, S=s, has_S=np.array(state["S"] is not None), meta=np.array(meta))
        with open(path, "wb") as f:
            f.write(buffer.getvalue())

    def load(self, path: str | os.PathLike[str]) -> None:
        """Read a state written by :meth:`save`."""
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            s = data["S"] if bool(data["has_S"]) else None
            self.load_state_dict({"S": s, **meta})
