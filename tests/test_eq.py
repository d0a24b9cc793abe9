"""The learning stage (eqs. 3, 9-11) against independent computations."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.utils import LinearSchedule
from toy_envs import Recorder, ScriptedObsEnv, make_walk

from eqsb3 import EQ, RBFPolicy


def tabular_q_learning(
    transitions: list[tuple],
    edges: list[np.ndarray],
    n_actions: int,
    alpha: float | Sequence[float],
    gamma: float,
) -> np.ndarray:
    """Plain tabular Q-learning (eqs. 1-2) on a grid with half-open cells, written from scratch.

    ``alpha`` is one learning rate, or one per transition.
    """
    shape = tuple(len(e) - 1 for e in edges)
    q = np.zeros((*shape, n_actions))
    alphas = [alpha] * len(transitions) if isinstance(alpha, float | int) else list(alpha)

    def cell(x: np.ndarray) -> tuple[int, ...]:
        # half-open [e_k, e_k+1); the upper bound of the space belongs to the last cell
        return tuple(
            min(int(np.searchsorted(e, float(v), side="right")) - 1, len(e) - 2)
            for e, v in zip(edges, x, strict=True)
        )

    for (x, a, r, x_next, terminated, _truncated), rate in zip(transitions, alphas, strict=True):
        s, s_next = cell(x), cell(x_next)
        future = 0.0 if terminated else gamma * q[s_next].max()  # a truncation still bootstraps
        q[(*s, a)] += rate * (r + future - q[(*s, a)])  # eq. 1
    return q.reshape(-1, n_actions)


@pytest.mark.parametrize("n_envs", [1, 4])
def test_rectangular_eq_is_tabular_q_learning(n_envs: int) -> None:
    log: list[tuple] = []
    # long steps, a near goal: hundreds of rewarded transitions, most of the table learned
    env = make_vec_env(
        lambda: Recorder(make_walk(max_steps=25, step=0.25, goal=0.5), log), n_envs=n_envs, seed=3
    )
    model = EQ(
        "RBFPolicy",
        env,
        learning_rate=0.25,
        gamma=0.99,
        temperature=0.1,
        policy_kwargs=dict(basis="rectangular", grid=(4, 4)),
        seed=0,
    )
    model.learn(4000)
    assert len(log) == 4000
    assert any(t[4] for t in log) and any(t[5] for t in log)  # both episode ends occur
    assert sum(t[2] for t in log) >= 100
    edges = [np.linspace(0.0, 1.0, 5)] * 2
    q = tabular_q_learning(log, edges, 5, alpha=0.25, gamma=0.99)
    assert np.count_nonzero(q) >= 25 and np.abs(q).max() > 0.1  # much of the table was learned
    np.testing.assert_array_equal(np.asarray(model.policy.weights), q)  # to the last bit


@pytest.mark.parametrize("n_envs", [1, 4])
def test_a_learning_rate_schedule_is_followed_step_by_step(n_envs: int) -> None:
    log: list[tuple] = []
    env = make_vec_env(
        lambda: Recorder(make_walk(max_steps=25, step=0.25, goal=0.5), log), n_envs=n_envs, seed=2
    )
    schedule = LinearSchedule(0.5, 0.05, 1.0)
    model = EQ(
        "RBFPolicy", env, learning_rate=schedule, policy_kwargs=dict(basis="rectangular", grid=(4, 4)), seed=0
    )
    total = 2000
    model.learn(total)
    # SB3's progress remaining when vector step k (0-based) is learned: 1 - k * n_envs / total
    alphas = [0.5 + (0.05 - 0.5) * ((i // n_envs) * n_envs / total) for i in range(len(log))]
    q = tabular_q_learning(log, [np.linspace(0.0, 1.0, 5)] * 2, 5, alpha=alphas, gamma=0.99)
    assert sum(t[2] for t in log) >= 50
    np.testing.assert_allclose(np.asarray(model.policy.weights), q, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("n_envs", [1, 4])
def test_a_temperature_schedule_sets_t_before_every_draw(n_envs: int) -> None:
    env = make_vec_env(lambda: make_walk(max_steps=25, step=0.25, goal=0.5), n_envs=n_envs, seed=2)
    model = EQ(
        "RBFPolicy", env, temperature=LinearSchedule(2.0, 0.05, 1.0), policy_kwargs=dict(grid=(3, 3)), seed=0
    )
    policy, draw = model.policy, model.policy.select_actions
    seen: list[tuple[float, np.ndarray, np.ndarray]] = []  # per draw: T, U(x, .), the actions drawn

    def recording(u: np.ndarray, deterministic: bool, gumbel: np.ndarray | None = None) -> np.ndarray:
        actions = draw(u, deterministic, gumbel)
        seen.append((policy.temperature, u.copy(), actions))
        return actions

    policy.select_actions = recording  # type: ignore[method-assign]
    total = 1200
    model.learn(total)
    assert len(seen) == total // n_envs
    # by hand: T from 2 down to 0.05 over the budget; vector step k (0-based) draws with T at the
    # progress after its k previous steps, and after the last step T is the schedule's end
    expected_t = [2.0 + (0.05 - 2.0) * (k * n_envs / total) for k in range(len(seen))]
    np.testing.assert_allclose([t for t, _, _ in seen], expected_t, rtol=1e-12)
    assert policy.temperature == pytest.approx(0.05, rel=1e-12)
    # eq. 27 by the Gumbel-max identity, from the policy's stream (seed 0) drawn in step order
    noise = np.random.default_rng(0).gumbel(size=(len(seen), n_envs, 5))  # 5 actions
    expected = [(u * (1.0 / t) + g).argmax(axis=1) for (t, u, _), g in zip(seen, noise, strict=True)]
    np.testing.assert_array_equal(np.array([a for _, _, a in seen]), np.array(expected))
    at_start = [(u * (1.0 / 2.0) + g).argmax(axis=1) for (_, u, _), g in zip(seen, noise, strict=True)]
    assert not np.array_equal(np.array(at_start), np.array(expected))  # T = 2 throughout draws otherwise


def test_a_temperature_must_stay_positive() -> None:
    env = make_vec_env(lambda: make_walk(), n_envs=1, seed=0)
    with pytest.raises(ValueError, match="temperature must be > 0"):
        EQ("RBFPolicy", env, temperature=LinearSchedule(0.5, 0.0, 1.0))
    with pytest.raises(ValueError, match="temperature must be > 0"):
        EQ("RBFPolicy", env, temperature=0.0)


def _one_step_model(terminal: bool, normalize_output: bool = False) -> tuple[EQ, ScriptedObsEnv]:
    env = ScriptedObsEnv(observations=[0.5, 1.0], rewards=[1.0], terminal=terminal)
    model = EQ(
        "RBFPolicy",
        env,
        learning_rate=0.5,
        gamma=0.9,
        temperature=0.1,
        policy_kwargs=dict(
            centers=[[0.0], [1.0]], covariances=[[1.0], [1.0]], normalize_output=normalize_output
        ),
        seed=0,
    )
    model.policy.weights.copy_(th.tensor([[1.0, 0.0], [0.0, 2.0]], dtype=th.float64))
    return model, env


def test_gaussian_update_by_hand_truncated() -> None:
    model, env = _one_step_model(terminal=False)
    model.learn(1)
    a = env.actions[0]
    # x = 0.5: B = (e^-1/8, e^-1/8), normalized (1/2, 1/2); x' = 1: B = (e^-1/2, 1)
    bx = math.exp(-0.125)
    u_x = [1.0 * bx, 2.0 * bx]  # eq. 3 with W(0) = (1, 0), W(1) = (0, 2)
    m_next = max(1.0 * math.exp(-0.5), 2.0 * 1.0)  # eq. 11 -> 2
    td = 1.0 + 0.9 * m_next - u_x[a]  # eq. 9, truncation bootstraps
    expected = np.array([[1.0, 0.0], [0.0, 2.0]])
    expected[:, a] += 0.5 * 0.5 * td  # eq. 10: alpha * 1/2 for each function
    np.testing.assert_allclose(np.asarray(model.policy.weights), expected, rtol=1e-12)


def test_gaussian_update_by_hand_terminal() -> None:
    model, env = _one_step_model(terminal=True)
    model.learn(1)
    a = env.actions[0]
    u_x = [math.exp(-0.125), 2.0 * math.exp(-0.125)]
    td = 1.0 - u_x[a]  # eq. 9 with M(x') = 0 at a terminal transition
    expected = np.array([[1.0, 0.0], [0.0, 2.0]])
    expected[:, a] += 0.5 * 0.5 * td
    np.testing.assert_allclose(np.asarray(model.policy.weights), expected, rtol=1e-12)


def test_gaussian_update_by_hand_normalized_output() -> None:
    model, env = _one_step_model(terminal=False, normalize_output=True)
    model.learn(1)
    a = env.actions[0]
    # normalized output: U(x) = sum W phi; at x = 0.5 phi = (1/2, 1/2)
    u_x = [0.5, 1.0]
    e = math.exp(-0.5)
    m_next = max(1.0 * e / (e + 1.0), 2.0 * 1.0 / (e + 1.0))
    td = 1.0 + 0.9 * m_next - u_x[a]
    expected = np.array([[1.0, 0.0], [0.0, 2.0]])
    expected[:, a] += 0.5 * 0.5 * td
    np.testing.assert_allclose(np.asarray(model.policy.weights), expected, rtol=1e-12)


def test_far_from_every_centre_is_finite() -> None:
    # centres far outside the observed range: every B_m(x) underflows to 0
    env = ScriptedObsEnv(observations=[0.0, 0.1, 0.2], rewards=[1.0, 1.0], terminal=True)
    model = EQ(
        "RBFPolicy", env, policy_kwargs=dict(centers=[[300.0], [301.0]], covariances=[[1.0], [1.0]]), seed=0
    )
    model.learn(2)
    w = np.asarray(model.policy.weights)
    assert np.all(np.isfinite(w))
    # the nearer function (centre 300) takes the normalized step (log-domain eq. 10); the other
    # gets exp(-(301^2 - 300^2) / 2) = exp(-300.5) of it
    assert w[0].max() > 0.1
    assert w[1].max() < 1e-120 * w[0].max()


def test_a_large_batch_is_computed_in_chunks_with_the_same_values(monkeypatch: pytest.MonkeyPatch) -> None:
    import eqsb3.policies

    # 3 x 3 Gaussians on a 2-D box, a batch of 1001 points, chunks of 7 rows (the last one short)
    policy = EQ("RBFPolicy", make_walk(), policy_kwargs=dict(grid=[3, 3]), seed=0).policy
    x = np.random.default_rng(0).uniform(-0.5, 1.5, size=(1001, 2))
    monkeypatch.setattr(eqsb3.policies, "CHUNK_ELEMENTS", 7 * policy.mu_np.size)
    b, phi = policy.features(x)
    # eq. 5 by hand, diagonal covariances: B_m(x) = exp(-1/2 sum_i (x_i - mu_mi)^2 / sigma_mi^2)
    var = np.einsum("nii->ni", policy.cov_np)
    expected = np.exp(-0.5 * (((x[:, None, :] - policy.mu_np) ** 2) / var).sum(axis=2))
    np.testing.assert_allclose(b, expected, rtol=1e-12)
    np.testing.assert_allclose(phi, expected / expected.sum(axis=1, keepdims=True), rtol=1e-12)  # eq. 10
    monkeypatch.setattr(eqsb3.policies, "CHUNK_ELEMENTS", 10**12)  # one piece: the same bits
    whole_b, whole_phi = policy.features(x)
    assert np.array_equal(b, whole_b) and np.array_equal(phi, whole_phi)
    # the rectangular basis too: every point of the box in exactly one of the 9 cells (eq. 4)
    cells = EQ("RBFPolicy", make_walk(), policy_kwargs=dict(basis="rectangular", grid=[3, 3]), seed=0).policy
    inside = np.random.default_rng(1).uniform(0, 1, size=(1001, 2))
    whole = cells.features(inside)[0]
    monkeypatch.setattr(eqsb3.policies, "CHUNK_ELEMENTS", 7 * cells.mu_np.size)
    chunked = cells.features(inside)[0]
    assert np.array_equal(chunked, whole) and np.all(chunked.sum(axis=1) == 1.0)
    index = np.minimum((inside * 3).astype(int), 2)  # the cell of each point along each axis, by hand
    assert len({tuple(i) for i in index[chunked.argmax(axis=1) == 0]}) == 1  # one cell holds them


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("d", [1, 2, 3])
def test_one_observation_has_the_batch_values_to_the_bit(d: int, dtype: type) -> None:
    # the per-step path for one observation (diagonal Gaussians, computed on (d, N)) against
    # the batch path on the same observation beside another, and against eq. 5 by hand
    space = spaces.Box(-1.0, 1.0, (d,), dtype)
    policy = RBFPolicy(space, spaces.Discrete(3), grid=[3] * d, width_scale=0.7)
    rng = np.random.default_rng(d)
    var = np.einsum("nii->ni", policy.cov_np)
    for _ in range(20):
        x = rng.uniform(-1.5, 1.5, size=(1, d)).astype(dtype)
        b1, phi1 = policy.features(x)
        b2, phi2 = policy.features(np.concatenate([x, np.zeros((1, d), dtype)]))
        assert np.array_equal(b1, b2[:1]) and np.array_equal(phi1, phi2[:1])
        by_hand = np.exp(-0.5 * (((x.astype(np.float64) - policy.mu_np) ** 2) / var).sum(axis=1))  # eq. 5
        np.testing.assert_allclose(b1[0], by_hand, rtol=1e-12)
        np.testing.assert_allclose(phi1[0], by_hand / by_hand.sum(), rtol=1e-12)  # eq. 10


def test_predict_greedy_and_boltzmann() -> None:
    model, _ = _one_step_model(terminal=False)
    obs = np.array([[0.5], [1.0]], dtype=np.float32)
    q = model.policy.q_values(obs)
    bx = math.exp(-0.125)
    np.testing.assert_allclose(q, [[bx, 2 * bx], [math.exp(-0.5), 2.0]])  # eq. 3
    action, _ = model.predict(obs, deterministic=True)
    np.testing.assert_array_equal(action, q.argmax(axis=1))
    for mode in (True, False):
        model.policy.set_training_mode(mode)
        np.testing.assert_array_equal(model.policy.q_values(obs), q)
    # stochastic predictions follow eq. 27
    many = np.repeat(obs[:1], 20000, axis=0)
    actions, _ = model.predict(many, deterministic=False)
    p1 = 1.0 / (1.0 + math.exp((bx - 2 * bx) / 0.1))
    assert abs(actions.mean() - p1) < 0.01


def test_same_seed_same_result_and_seed_matters() -> None:
    def run(seed: int) -> np.ndarray:
        env = make_vec_env(lambda: make_walk(), n_envs=2, seed=seed)
        model = EQ("RBFPolicy", env, policy_kwargs=dict(grid=(3, 3)), seed=seed)
        model.learn(1500)
        return np.asarray(model.policy.weights).copy()

    np.testing.assert_array_equal(run(1), run(1))
    assert not np.array_equal(run(1), run(2))


def test_set_env_and_continue() -> None:
    model = EQ("RBFPolicy", make_vec_env(lambda: make_walk(goal=0.6), n_envs=1, seed=0), seed=0)
    model.learn(3000)
    assert np.abs(np.asarray(model.policy.weights)).max() > 0
    model.set_env(make_vec_env(lambda: make_walk(step=0.05, goal=0.6), n_envs=1, seed=1))
    before = np.asarray(model.policy.weights).copy()
    model.learn(300, reset_num_timesteps=False)
    assert model.num_timesteps == 3300
    assert not np.array_equal(before, np.asarray(model.policy.weights))


def test_learns_better_than_random() -> None:
    """Smoke: 8k steps of EQ reach the corner much faster than uniform random actions."""

    def mean_steps(policy: object, n: int = 100) -> float:
        env = make_walk(max_steps=60)
        lengths = []
        for ep in range(n):
            obs, _ = env.reset(seed=1000 + ep)
            for t in range(1, 61):  # noqa: B007  (t is read after the loop)
                obs, _, term, trunc, _ = env.step(policy(obs))  # type: ignore[operator]
                if term or trunc:
                    break
            lengths.append(t)
        return float(np.mean(lengths))

    rng = np.random.default_rng(0)
    random_steps = mean_steps(lambda obs: int(rng.integers(5)))
    model = EQ(
        "RBFPolicy",
        make_vec_env(lambda: make_walk(max_steps=60), n_envs=1, seed=0),
        policy_kwargs=dict(basis="rectangular", grid=(5, 5)),
        seed=0,
    )
    model.learn(8000)
    learned = mean_steps(lambda obs: int(model.predict(obs, deterministic=False)[0]))
    assert learned < 0.6 * random_steps, (learned, random_steps)


def test_refuses_spaces_it_cannot_handle() -> None:
    import gymnasium as gym

    with pytest.raises(ValueError, match="finite observation bounds"):
        EQ("RBFPolicy", "CartPole-v1", policy_kwargs=dict(grid=(2, 2, 2, 2)))
    assert EQ("RBFPolicy", "CartPole-v1").policy.n_basis == 0  # no grid: starts empty, for growth
    # explicit centres and covariances work on unbounded spaces
    model = EQ(
        "RBFPolicy", "CartPole-v1", policy_kwargs=dict(centers=np.zeros((2, 4)), covariances=np.ones((2, 4)))
    )
    assert model.policy.n_basis == 2
    with pytest.raises(ValueError, match="Discrete"):
        RBFPolicy(gym.spaces.Box(0, 1, (2,)), gym.spaces.Box(0, 1, (1,)))
    with pytest.raises(ValueError, match="flat Box"):
        RBFPolicy(gym.spaces.Discrete(3), gym.spaces.Discrete(2))
    with pytest.raises(ValueError, match="temperature"):
        EQ("RBFPolicy", make_walk(), temperature=0.0)


def test_learns_the_ball_task_better_than_random() -> None:
    """Smoke, on the paper's task: 100 trials of EQ (the paper's readings) beat random actions."""
    from stable_baselines3.common.callbacks import StopTrainingOnMaxEpisodes

    from eqsb3_envs.scripted import evaluate_scripted, make_random_policy

    model = EQ(
        "RBFPolicy",
        make_vec_env("eqsb3/BallChase-v0", n_envs=1, seed=0),
        learning_rate=0.25,
        gamma=0.99,
        temperature=0.1,
        policy_kwargs=dict(basis="gaussian", grid=(4, 4)),
        seed=0,
    )
    model.learn(10**6, callback=StopTrainingOnMaxEpisodes(100))

    def eq_policy(obs: np.ndarray) -> int:
        return int(model.predict(obs, deterministic=False)[0])  # the paper's rule, eq. 27

    learned = evaluate_scripted("eqsb3/BallChase-v0", eq_policy, n_episodes=40, seed=777)
    random = evaluate_scripted("eqsb3/BallChase-v0", make_random_policy(5, seed=1), n_episodes=40, seed=777)
    # steps to the ball, a failure counting as the time limit (the paper's metric)
    assert learned["mean_episode_length"] < 0.6 * random["mean_episode_length"], (learned, random)
    assert learned["success_rate"] > random["success_rate"] + 0.3


def test_weights_changed_by_a_callback_before_learning_are_used() -> None:
    """U(x, a) of the TD error (eq. 9) is read with the weights as they are when the step is
    learned: a callback that rewrites them in place after the action was chosen is seen."""
    from stable_baselines3.common.callbacks import BaseCallback

    class Rewrite(BaseCallback):
        def _on_step(self) -> bool:
            self.model.policy.weights.copy_(th.tensor([[3.0, 0.0], [0.0, 1.0]], dtype=th.float64))
            return True

    model, env = _one_step_model(terminal=False)
    model.learn(1, callback=Rewrite())
    a = env.actions[0]
    bx = math.exp(-0.125)  # x = 0.5: B = (e^-1/8, e^-1/8), normalized (1/2, 1/2)
    u_x = [3.0 * bx, 1.0 * bx]  # eq. 3 with the rewritten W(0) = (3, 0), W(1) = (0, 1)
    m_next = max(3.0 * math.exp(-0.5), 1.0 * 1.0)  # x' = 1: B = (e^-1/2, 1)
    td = 1.0 + 0.9 * m_next - u_x[a]  # eq. 9
    expected = np.array([[3.0, 0.0], [0.0, 1.0]])
    expected[:, a] += 0.5 * 0.5 * td  # eq. 10
    np.testing.assert_allclose(np.asarray(model.policy.weights), expected, rtol=1e-12)
