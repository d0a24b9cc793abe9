"""Extended Q-learning (EQ) as a Stable-Baselines3 off-policy algorithm: the learning stage."""

from __future__ import annotations

import io
import pathlib
import warnings
from collections.abc import Iterable
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.save_util import save_to_zip_file
from stable_baselines3.common.type_aliases import (
    GymEnv,
    MaybeCallback,
    RolloutReturn,
    Schedule,
    TrainFreq,
    TrainFrequencyUnit,
)
from stable_baselines3.common.utils import FloatSchedule
from stable_baselines3.common.vec_env import VecEnv

from eqsb3 import basis as bf
from eqsb3 import serialization as ser
from eqsb3.policies import RBFPolicy

SelfEQ = TypeVar("SelfEQ", bound="EQ")


class EQ(OffPolicyAlgorithm):
    """Extended Q-learning (EQ-learning)

    Paper: S. Enokida, T. Ohashi, T. Yoshida, T. Ejima, "Extended Q-Learning: Reinforcement
    Learning Using Self-Organized State Space", RoboCup 2000 (LNAI 2019, Springer 2001).

    The action-value function is a weighted sum of basis functions, ``U(x, a) =
    sum_m W_m(a) B_m(x)`` (eq. 3, :class:`~eqsb3.policies.RBFPolicy`). This class is the
    *learning stage*: after every environment transition ``(x, a, r, x')`` it applies
    eqs. 9-10 to the weights of the taken action only::

        W_m(a) += alpha * B_m(x) / sum_j B_j(x) * (r + gamma * max_k U(x', k) - U(x, a))

    with no bootstrap (``M(x') = 0``) at a terminal transition and the usual bootstrap at a
    time-limit truncation (SB3's ``timeouts``). With a rectangular basis this is exactly
    tabular Q-learning. The *unification stage* (merging similar basis functions) is an SB3
    callback, :class:`~eqsb3.unification.UnificationCallback`.

    How it maps onto SB3's ``OffPolicyAlgorithm``: EQ's ``collect_rollouts`` is SB3's step loop
    (action selection, ``env.step``, callbacks with the same locals, episode statistics,
    logging, in SB3's order) without the replay-buffer machinery EQ has no use for, and EQ
    learns online at the one place SB3 hands over each step's transitions,
    ``_store_transition``: called exactly once per ``env.step``, it applies eqs. 9-10 to each of
    the ``n_envs`` transitions exactly once, in env order 0, 1, ..., n_envs - 1 (each update
    sees the weights left by the previous one, as if the envs had stepped one after another).
    There is no replay buffer (``replay_buffer`` is None; ``buffer_size`` and ``batch_size``
    have no meaning) and ``gradient_steps=0``, so SB3 never calls ``train``. No transition is
    skipped or applied twice. As nothing happens between two calls of ``collect_rollouts``,
    each call collects up to ``rollout_steps`` vectorized steps (``train_freq`` in SB3's
    terms), never more than the ``total_timesteps`` of ``learn`` leave, which saves SB3's
    per-call overhead; callbacks' ``on_step`` still runs after every step. The next
    observation of a finished episode is the terminal one from ``infos`` (SB3's
    ``terminal_observation``), and
    ``TimeLimit.truncated`` decides whether it bootstraps. Actions come from the Boltzmann rule
    (eq. 27) from the first step: the exploration is the paper's, not epsilon-greedy.

    Stopping and continuing: SB3 calls callbacks' ``on_step`` after ``env.step`` and before the
    step's transitions are learned from (a callback sees the model as it was when it acted).
    When a callback stops training (returns False), EQ still learns that step's transitions
    before ``learn`` returns, exactly as if the step had completed (SB3 itself would drop
    them and keep ``_last_obs`` one step behind). A stop therefore takes effect at the end of
    the step: the model has learned every transition the env produced, ``_last_obs`` is the
    observation after the last step, and ``learn(..., reset_num_timesteps=False)`` continues
    with the next action from there. Saving and loading (``EQ.load``) restart from a reset
    env: the episode in progress is left unfinished, nothing is learned twice.

    The per-step arithmetic runs in numpy on views of the policy's CPU tensors (which stay the
    source of truth for ``state_dict``, ``get_parameters`` and saving). The activations of the
    next observation, computed for the update, are kept with the bytes of that observation and
    the basis version, and reused by the next action selection when the observation still
    holds the same values (a VecEnv that returns one buffer mutated in place is handled: the
    cache is keyed on values, not on the array's identity). ``U(x, .)`` computed to choose the
    action is reused in the TD error unless the weights changed in between (their bytes are
    compared). EQ runs on the CPU only.

    Saving: ``save`` writes SB3's zip with every field as JSON, including the spaces, the
    learning rate and the temperature (each a float or SB3's linear/constant schedule) and the
    policy class (by name), and the weights as a tensor file that loads with
    ``weights_only=True``. :meth:`load` never unpickles unless told to (``allow_pickle=True``,
    for models saved in SB3's own format by older versions, or a custom callable).

    :param policy: the policy model to use (``"RBFPolicy"``)
    :param env: the environment to learn from (if registered in Gym, can be str)
    :param learning_rate: ``alpha`` of eq. 10; a float or a schedule of the progress remaining
        (from 1 to 0)
    :param gamma: the discount factor ``gamma`` (eq. 9)
    :param temperature: ``T`` of the Boltzmann action selection (eq. 27), passed to the policy; a
        float (the paper's) or, beyond the paper, a schedule of the progress remaining (from 1 to
        0, as ``learning_rate``; positive at both ends): the policy's ``T`` is its value at the
        progress after every step, so each action is drawn at the progress of the steps before
        it (the first step of a later ``learn`` call, as SB3's ``alpha``, at the progress where
        the previous call ended)
    :param stats_window_size: window size for the rollout logging, specifying the number of
        episodes to average the reported success rate, mean episode length, and mean reward over
    :param tensorboard_log: the log location for tensorboard (if None, no logging)
    :param policy_kwargs: additional arguments for the policy, see
        :class:`~eqsb3.policies.RBFPolicy` (``basis``, ``grid``, ``centers``, ``covariances``,
        ``width_scale``, ``normalize_output``, ``initial_value``)
    :param verbose: verbosity level: 0 for no output, 1 for info messages, 2 for debug messages
    :param seed: seed for the pseudo random generators (including the Boltzmann draws)
    :param device: must resolve to the CPU (``"auto"`` and ``"cpu"`` are accepted)
    :param _init_setup_model: whether or not to build the policy at the creation of the instance
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"RBFPolicy": RBFPolicy}
    policy: RBFPolicy
    #: vectorized steps per ``collect_rollouts`` call (at most; see the class docstring)
    rollout_steps: ClassVar[int] = 128

    def __init__(
        self,
        policy: str | type[RBFPolicy],
        env: GymEnv | str,
        learning_rate: float | Schedule = 0.25,
        gamma: float = 0.99,
        temperature: float | Schedule = 0.1,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "cpu",
        _init_setup_model: bool = True,
    ) -> None:
        ends = (temperature(1.0), temperature(0.0)) if callable(temperature) else (temperature,)
        if not all(t > 0 for t in ends):
            raise ValueError(f"temperature must be > 0 (a schedule: at its start and end), got {ends}")
        super().__init__(
            policy,
            env,
            learning_rate,
            buffer_size=1,
            learning_starts=0,
            batch_size=1,
            tau=1.0,
            gamma=gamma,
            train_freq=(self.rollout_steps, "step"),
            gradient_steps=0,
            action_noise=None,
            policy_kwargs=_json_ready(policy_kwargs),
            stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log,
            verbose=verbose,
            device="cpu" if str(device) == "auto" else device,
            seed=seed,
            sde_support=False,
            supported_action_spaces=(spaces.Discrete,),
            support_multi_env=True,
        )
        self.temperature: float | Schedule = temperature if callable(temperature) else float(temperature)
        self._temperature_schedule: Schedule | None = None  # set up from a callable temperature
        self._td_abs_sum = 0.0
        self._td_count = 0
        # the policy's activations (b, phi) at the observation whose bytes are _cache_key (its
        # dtype and shape are _cache_layout), valid for the basis version _cache_version
        self._cache_key: bytes | None = None
        self._cache_layout: tuple[np.dtype, tuple[int, ...]] | None = None
        self._cache_version = -1
        self._cache_b: np.ndarray | None = None
        self._cache_phi: np.ndarray | None = None
        # Gumbel noise of the Boltzmann draws, a block of rollout_steps steps from _gumbel_rng
        self._gumbel_block = np.zeros((0,))
        self._gumbel_rng: np.random.Generator | None = None
        self._gumbel_next = 0
        # U(x, .) at the latest action selection (eq. 3) and the bytes of the weights it used
        self._chosen_u: list[list[float]] = []
        self._chosen_weights: bytes | None = None
        if _init_setup_model:
            self._setup_model()

    def _setup_model(self) -> None:
        if self.device.type != "cpu":
            warnings.warn(f"EQ runs on the CPU only; ignoring device={self.device}", stacklevel=2)
            self.device = th.device("cpu")
        if callable(self.temperature):  # T at the progress so far (1 for a new model)
            self._temperature_schedule = FloatSchedule(self.temperature)
        self.policy_kwargs["temperature"] = self._temperature_now()
        super()._setup_model()
        self.replay_buffer = None  # EQ learns online: nothing is replayed
        self.policy.reseed(self.seed)

    def _temperature_now(self) -> float:
        """``T`` of eq. 27 at the current progress: the constant, or the schedule's value."""
        if self._temperature_schedule is None:
            return float(self.temperature)  # type: ignore[arg-type]
        return self._temperature_schedule(self._current_progress_remaining)

    def set_random_seed(self, seed: int | None = None) -> None:
        super().set_random_seed(seed)
        if seed is not None and getattr(self, "policy", None) is not None:
            self.policy.reseed(seed)

    def _excluded_save_params(self) -> list[str]:
        # Keep the saved data JSON (plus SB3's own pickled spaces, schedule and policy class):
        # runtime state is rebuilt by the next learn() (SB3 resets the env when _last_obs is
        # None), train_freq and replay_buffer_class are fixed by EQ's constructor.
        return [
            *super()._excluded_save_params(),
            "_cache_key",
            "_cache_layout",
            "_cache_b",
            "_cache_phi",
            "_cache_version",
            "_gumbel_block",
            "_gumbel_rng",
            "_gumbel_next",
            "_chosen_u",
            "_chosen_weights",
            "_temperature_schedule",
            "_last_obs",
            "_last_original_obs",
            "_last_episode_starts",
            "ep_info_buffer",
            "ep_success_buffer",
            "train_freq",
            "replay_buffer_class",
        ]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        return ["policy"], []

    # ------------------------------------------------------------------ saving
    def save(
        self,
        path: str | pathlib.Path | io.BufferedIOBase,
        exclude: Iterable[str] | None = None,
        include: Iterable[str] | None = None,
    ) -> None:
        """SB3's ``save`` (the same zip: ``data``, ``policy.pth``, ``system_info.txt``), with the
        spaces, the learning rate, the temperature and the policy class as JSON descriptions
        instead of pickles.
        ``lr_schedule`` is not stored: loading rebuilds it from ``learning_rate``, as SB3 does.

        A learning rate or temperature that is a custom callable (not a float or SB3's constant
        or linear schedule) cannot be described: it is pickled as SB3 would, with a warning, and
        :meth:`load` then needs ``allow_pickle=True`` or ``custom_objects``.
        """
        excluded = set(exclude or ()) | set(self._excluded_save_params()) | {"policy", "lr_schedule"}
        excluded -= set(include or ())
        data = {key: value for key, value in self.__dict__.items() if key not in excluded}
        for key in ("observation_space", "action_space"):
            if key in data:
                data[key] = ser.describe_space(data[key]) or data[key]
        if "policy_class" in data:
            data["policy_class"] = ser.describe_class(data["policy_class"], self.policy_aliases)
        for key in ("learning_rate", "temperature"):
            if key not in data:
                continue
            if (described := ser.describe_schedule(data[key])) is None:
                warnings.warn(
                    f"{key} is a custom callable: it is saved as a pickle, and EQ.load will "
                    f"need allow_pickle=True (or custom_objects={{'{key}': ...}})",
                    stacklevel=2,
                )
            else:
                data[key] = described
        save_to_zip_file(path, data=data, params=self.get_parameters(), pytorch_variables=None)

    @classmethod
    def load(  # type: ignore[override]
        cls: type[SelfEQ],
        path: str | pathlib.Path | io.BufferedIOBase,
        env: GymEnv | None = None,
        device: th.device | str = "auto",
        custom_objects: dict[str, Any] | None = None,
        print_system_info: bool = False,
        force_reset: bool = True,
        allow_pickle: bool = False,
        **kwargs: Any,
    ) -> SelfEQ:
        """SB3's ``load``, without unpickling anything from the file unless ``allow_pickle``.

        The archive is checked whole first (checksums, tensors with ``weights_only=True``).
        Fields described as JSON (:meth:`save`) are built from their description; the policy
        class must be a known alias or an ``RBFPolicy`` subclass of an imported module. The
        stored ``lr_schedule`` of older files is skipped (rebuilt from ``learning_rate``).

        :param allow_pickle: unpickle fields stored as cloudpickle payloads (SB3's format, older
            eqsb3 files, a custom learning-rate callable). Unpickling runs whatever code the
            file holds: allow it only for files you trust (then ``save`` again to get a file
            that needs no pickle). ``custom_objects`` replaces a field without unpickling it.
        :raises ModelFileError: (one line, naming the file) when the file is damaged or holds
            a pickled field that was not allowed (the message names the field)
        """
        name = ser.source_name(path)
        data = ser.read_model_data(path)
        safe: dict[str, Any] = {"lr_schedule": None, **(custom_objects or {})}
        for key, value in data.items():
            if key in safe:
                continue
            if ser.is_described(value):
                try:
                    safe[key] = ser.build(value, cls.policy_aliases, RBFPolicy)
                except (KeyError, TypeError, ValueError) as exc:
                    text = " ".join(str(exc).split())
                    message = f"{name}: field {key!r} has a bad description ({text})"
                    raise ser.ModelFileError(message) from None
            elif ser.is_pickled(value) and not allow_pickle:
                raise ser.ModelFileError(
                    f"{name}: field {key!r} is a pickle (SB3's format), and unpickling runs any code the "
                    "file holds: pass allow_pickle=True only for a file you trust"
                )
        return super().load(
            path,
            env=env,
            device=device,
            custom_objects=safe,
            print_system_info=print_system_info,
            force_reset=force_reset,
            **kwargs,
        )

    # ------------------------------------------------------------------ acting
    def _features_of(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Activations ``(b, phi)`` at ``obs``: computed once per observation and basis version.

        The cache is keyed on the observation's values (its bytes, which it keeps), so that an
        env that mutates its observation buffer in place cannot make the activations of one
        step stand for another's.
        """
        key = obs.tobytes()
        if key != self._cache_key or self._cache_version != self.policy.version:
            self._cache_b, self._cache_phi = self.policy.features(_exact_float(obs))
            self._cache_key, self._cache_layout = key, (obs.dtype, obs.shape)
            self._cache_version = self.policy.version
        assert self._cache_b is not None and self._cache_phi is not None
        return self._cache_b, self._cache_phi

    def _features_of_chosen(self) -> tuple[np.ndarray, np.ndarray]:
        """Activations at the observations the latest actions were chosen in (cached by
        :meth:`_sample_action`; recomputed from the cached bytes if a merge changed the basis)."""
        if self._cache_version != self.policy.version:
            assert self._cache_key is not None and self._cache_layout is not None
            dtype, shape = self._cache_layout
            x = np.frombuffer(self._cache_key, dtype=dtype).reshape(shape)
            self._cache_b, self._cache_phi = self.policy.features(_exact_float(x))
            self._cache_version = self.policy.version
        assert self._cache_b is not None and self._cache_phi is not None
        return self._cache_b, self._cache_phi

    def _sample_action(
        self,
        learning_starts: int,
        action_noise: Any = None,
        n_envs: int = 1,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Boltzmann action selection (eq. 27) straight from the policy's numpy views."""
        obs = self._last_obs
        assert isinstance(obs, np.ndarray)
        policy = self.policy
        # the features of obs were cached by the previous _store_transition (x' then, x now)
        if obs.tobytes() != self._cache_key or self._cache_version != policy.version:
            self._features_of(obs)
        u = policy.utilities(self._cache_b, self._cache_phi)  # type: ignore[arg-type]
        # U(x, .) is also the first term of this step's TD errors: kept with the weights it saw
        self._chosen_u, self._chosen_weights = u.tolist(), policy.w_np.tobytes()
        action = policy.select_actions(u, deterministic=False, gumbel=self._next_gumbel(u.shape))
        return action, action

    def _next_gumbel(self, shape: tuple[int, ...]) -> np.ndarray:
        """The next step's Gumbel noise for the Boltzmann draw (eq. 27), from ``policy.rng``.

        Drawn ``rollout_steps`` steps at a time: the same numbers in the same order as one
        draw per step (numpy fills arrays in order), at a fraction of the per-call cost. A new
        generator (``reseed``, ``set_random_seed``) or a new shape starts a new block.
        """
        rng = self.policy.rng
        block = self._gumbel_block
        if self._gumbel_rng is not rng or self._gumbel_next >= len(block) or block.shape[1:] != shape:
            block = self._gumbel_block = rng.gumbel(size=(self.rollout_steps, *shape))
            self._gumbel_rng, self._gumbel_next = rng, 0
        self._gumbel_next += 1
        return block[self._gumbel_next - 1]

    # ------------------------------------------------------------------ learning
    def _store_transition(
        self,
        replay_buffer: ReplayBuffer | None,
        buffer_action: np.ndarray,
        new_obs: np.ndarray | dict[str, np.ndarray],
        reward: np.ndarray,
        dones: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        """Learn from the ``n_envs`` transitions of the latest step (eqs. 9-10), in env order.

        Called by SB3's ``collect_rollouts`` exactly once per ``env.step``, where other
        off-policy algorithms store the step in their replay buffer.
        """
        assert isinstance(new_obs, np.ndarray)
        policy = self.policy
        # x: the observations the actions were chosen in (features cached at action time,
        # recomputed if a merge changed the basis since)
        # (and U(x, .) from the action selection, unless a callback changed the weights since)
        if self._cache_version == policy.version:
            b, phi = self._cache_b, self._cache_phi
            q_cur = self._chosen_u if self._chosen_weights == policy.w_np.tobytes() else None
            self._chosen_weights = None  # used once: the next step chooses anew
        else:
            b, phi = self._features_of_chosen()
            q_cur = None
        # x': the next observations; for an env whose episode ended, VecEnv already reset it
        # and SB3 passes the terminal observation in its info. Their features stay cached for
        # the next action.
        self._last_obs = new_obs
        b_next, phi_next = self._features_of(new_obs)
        discounts = [self.gamma] * len(dones)
        if True in dones.tolist():
            b_next, phi_next = b_next.copy(), phi_next.copy()
            for i in np.flatnonzero(dones):
                # terminal transitions do not bootstrap; time-limit truncations do
                if not infos[i].get("TimeLimit.truncated", False):
                    discounts[i] = 0.0
                terminal = infos[i].get("terminal_observation")
                if terminal is None and discounts[i]:
                    warnings.warn(
                        "a truncated episode without info['terminal_observation']: EQ bootstraps "
                        "from the reset observation (use an SB3 VecEnv)",
                        stacklevel=2,
                    )
                if terminal is not None:
                    tb, tphi = policy.features(np.asarray(terminal, dtype=np.float64).reshape(1, -1))
                    b_next[i], phi_next[i] = tb[0], tphi[0]
        out, out_next = (phi, phi_next) if policy.normalize_output else (b, b_next)
        td = bf.sequential_td_update(
            policy.w_np,
            out,
            phi,
            out_next,
            (buffer_action if buffer_action.ndim == 1 else buffer_action.reshape(-1)).tolist(),
            reward.tolist(),
            discounts,
            float(self.lr_schedule(self._current_progress_remaining)),
            q_cur,
        )
        self._td_abs_sum += sum(map(abs, td))
        self._td_count += len(td)
        self._n_updates += len(td)

    def collect_rollouts(
        self,
        env: VecEnv,
        callback: BaseCallback,
        train_freq: TrainFreq,
        replay_buffer: ReplayBuffer | None,
        action_noise: Any = None,
        learning_starts: int = 0,
        log_interval: int | None = None,
    ) -> RolloutReturn:
        """SB3's ``collect_rollouts`` (``OffPolicyAlgorithm``'s loop), for as many steps as ``learn``
        has left (``rollout_steps`` at most); a step on which a callback stops training is still
        learned from.

        Each step makes SB3's calls in SB3's order, with the same local names handed to the
        callbacks: ``_sample_action``, ``env.step``, ``callback.update_locals`` and ``on_step``,
        ``_update_info_buffer``, ``_store_transition``, the progress remaining, ``_on_step``, then
        one episode count (and ``dump_logs`` every ``log_interval`` episodes) per finished env.
        Left out is what EQ never has: a replay buffer, action noise, gSDE, episode-unit chunks.
        """
        # Switch to eval mode (this affects batch norm / dropout)
        self.policy.set_training_mode(False)
        assert isinstance(env, VecEnv), "You must pass a VecEnv"
        n_envs = env.num_envs
        left = -(-(self._total_timesteps - self.num_timesteps) // n_envs)  # ceil
        train_freq = TrainFreq(max(1, min(train_freq.frequency, left)), TrainFrequencyUnit.STEP)
        # calls that would change nothing are skipped (unless a subclass has its own method):
        # SB3's _update_info_buffer on a step that ends no episode and has no "episode" info,
        # OffPolicyAlgorithm's empty _on_step
        always_info_buffer = type(self)._update_info_buffer is not _SB3_INFO_BUFFER
        own_on_step = type(self)._on_step is not OffPolicyAlgorithm._on_step
        temperature = self._temperature_schedule  # a T schedule: T follows the progress
        num_collected_steps, num_collected_episodes = 0, 0
        callback.on_rollout_start()
        continue_training = True
        while continue_training and num_collected_steps < train_freq.frequency:
            actions, buffer_actions = self._sample_action(learning_starts, action_noise, n_envs)
            new_obs, rewards, dones, infos = env.step(actions)
            self.num_timesteps += n_envs
            num_collected_steps += 1
            # Give access to local variables
            callback.update_locals(locals())
            # SB3 returns here when on_step is falsy; EQ first finishes the step (class docstring)
            continue_training = bool(callback.on_step())
            ended = dones.tolist().count(True)  # envs whose episode ended
            if ended or always_info_buffer or _has_episode_info(infos):
                self._update_info_buffer(infos, dones)
            self._store_transition(replay_buffer, buffer_actions, new_obs, rewards, dones, infos)
            self._update_current_progress_remaining(self.num_timesteps, self._total_timesteps)
            if temperature is not None:
                self.policy.temperature = temperature(self._current_progress_remaining)
            if own_on_step:
                self._on_step()
            for _ in range(ended):
                num_collected_episodes += 1
                self._episode_num += 1
                if log_interval is not None and self._episode_num % log_interval == 0:
                    self.dump_logs()
        if continue_training:
            callback.on_rollout_end()
        return RolloutReturn(num_collected_steps * n_envs, num_collected_episodes, continue_training)

    def train(self, gradient_steps: int, batch_size: int = 1) -> None:
        """Not used: EQ learns online in :meth:`_store_transition` (``gradient_steps=0``)."""

    def dump_logs(self) -> None:
        """Add EQ's training statistics to SB3's log before it is written."""
        if self._td_count:
            self.logger.record("eq/td_error", self._td_abs_sum / self._td_count)
            self._td_abs_sum, self._td_count = 0.0, 0
        self.logger.record("eq/n_basis", self.policy.n_basis)
        self.logger.record("train/learning_rate", self.lr_schedule(self._current_progress_remaining))
        if self._temperature_schedule is not None:
            self.logger.record("train/temperature", self.policy.temperature)  # set after every step
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        super().dump_logs()

    def learn(
        self: SelfEQ,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 4,
        tb_log_name: str = "EQ",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfEQ:
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )


_SB3_INFO_BUFFER = OffPolicyAlgorithm._update_info_buffer


def _has_episode_info(infos: list[dict[str, Any]]) -> bool:
    """Whether an info holds SB3's ``"episode"`` (``_update_info_buffer`` takes it; it takes
    ``"is_success"`` only from an env whose episode ended)."""
    for info in infos:  # noqa: SIM110 (a loop: 4 x cheaper than any() on a generator here)
        if "episode" in info:
            return True
    return False


def _exact_float(obs: np.ndarray) -> np.ndarray:
    """``obs`` as it is when its float64 values are exact (float32, float64: the basis arithmetic
    then gives the same bits as on a float64 copy, and keeps no reference to it), else a float64
    copy."""
    return obs if obs.dtype.char in "fd" else np.array(obs, dtype=np.float64)


def _json_ready(policy_kwargs: dict[str, Any] | None) -> dict[str, Any] | None:
    """Turn array-valued policy kwargs into lists, so that saving stores them as JSON."""
    if policy_kwargs is None:
        return None
    return {
        key: (np.asarray(value).tolist() if isinstance(value, np.ndarray | tuple) else value)
        for key, value in policy_kwargs.items()
    }
