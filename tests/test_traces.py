"""Watkins's Q(lambda) (``EQ(trace_decay=...)``, beyond the paper), against independent computations.

With a rectangular basis EQ with traces must be tabular Watkins's Q(lambda), written here from
scratch (Sutton and Barto 1998, fig. 7.14), to the bit, over transitions the env recorded;
with Gaussians, two steps worked out by hand from eqs. 3, 5, 9 and 10.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from stable_baselines3.common.env_util import make_vec_env
from test_exact import ALPHA, EDGES, GAMMA, StopAt, walk
from toy_envs import Recorder

from eqsb3 import EQ
from eqsb3 import basis as bf

LAMBDA = 0.8


def tabular_watkins(
    log: list[tuple], n_envs: int, lam: float, replacing: bool, restarts: tuple[int, ...] = ()
) -> np.ndarray:
    """Tabular Watkins's Q(lambda) over the transitions of ``n_envs`` envs stepped in turn.

    ``log[t * n_envs + i]`` is env ``i``'s transition at vector step ``t``. An action counts as
    greedy when its value was the largest of its cell's when it was chosen (before the updates
    of its vector step); after a non-greedy action the env's trace is cut, after an episode's
    end it restarts, as it does at each index in ``restarts`` (a reset env: a loaded model).
    """
    shape = tuple(len(e) - 1 for e in EDGES)
    q = np.zeros((*shape, 5))
    traces = [np.zeros_like(q) for _ in range(n_envs)]

    def cell(x: np.ndarray) -> tuple[int, ...]:
        return tuple(
            min(int(np.searchsorted(e, float(v), side="right")) - 1, len(e) - 2)
            for e, v in zip(EDGES, x, strict=True)
        )

    for start in range(0, len(log), n_envs):
        step = log[start : start + n_envs]
        greedy = [q[cell(x)][a] == q[cell(x)].max() for x, a, *_ in step]
        for i, (x, a, r, x_next, terminated, truncated) in enumerate(step):
            if start + i in restarts:
                traces[i][...] = 0.0
            s, s_next = cell(x), cell(x_next)
            if greedy[i]:
                traces[i] *= GAMMA * lam
            else:
                traces[i][...] = 0.0
            if replacing:
                traces[i][(*s, a)] = 1.0
            else:
                traces[i][(*s, a)] += 1.0
            future = 0.0 if terminated else GAMMA * q[s_next].max()
            delta = r + future - q[(*s, a)]
            q += (ALPHA * delta) * traces[i]
            if terminated or truncated:
                traces[i][...] = 0.0
    return q.reshape(-1, 5)


def traced_eq(env: object, trace: str) -> EQ:
    kwargs = dict(basis="rectangular", grid=(4, 4))
    return EQ("RBFPolicy", env, ALPHA, GAMMA, trace_decay=LAMBDA, trace=trace, policy_kwargs=kwargs, seed=0)


@pytest.mark.parametrize("trace", ["replacing", "accumulating"])
@pytest.mark.parametrize("n_envs", [1, 4])
def test_rectangular_eq_with_traces_is_tabular_watkins(n_envs: int, trace: str) -> None:
    log: list[tuple] = []
    env = make_vec_env(lambda: Recorder(walk(), log), n_envs=n_envs, seed=5)
    model = traced_eq(env, trace)
    model.learn(10**6, callback=StopAt(301 * n_envs))  # a stop, then continued: the traces go on
    model.learn(500 * n_envs, reset_num_timesteps=False)
    q = tabular_watkins(log, n_envs, LAMBDA, trace == "replacing")
    rewarded = sum(1 for t in log if t[2] != 0)
    assert rewarded >= 20 and np.count_nonzero(q) >= 30  # many rewards, most of the table moved
    np.testing.assert_array_equal(np.asarray(model.policy.weights), q)  # to the bit
    # and the traces did something: plain Q-learning ends elsewhere
    assert not np.allclose(q, tabular_watkins(log, n_envs, 0.0, trace == "replacing"))


def test_a_new_learn_or_a_loaded_model_restarts_the_traces(tmp_path: object) -> None:
    log: list[tuple] = []
    env = make_vec_env(lambda: Recorder(walk(), log), n_envs=2, seed=7)
    model = traced_eq(env, "replacing")
    model.learn(333 * 2)
    j = len(log)
    model.learn(150 * 2)  # reset_num_timesteps: SB3 resets the env, the traces restart
    model.save(tmp_path / "model.zip")  # type: ignore[operator]
    k = len(log)
    loaded = EQ.load(tmp_path / "model.zip", env=env)  # type: ignore[operator]
    assert loaded.trace_decay == LAMBDA and loaded.trace == "replacing"
    loaded.learn(400 * 2, reset_num_timesteps=False)  # from a reset env: new episodes
    assert np.asarray(log[k][0]).tolist() != np.asarray(log[k - 2][3]).tolist()
    q = tabular_watkins(log, 2, LAMBDA, True, restarts=(j, j + 1, k, k + 1))
    np.testing.assert_array_equal(np.asarray(loaded.policy.weights), q)


def test_two_gaussian_steps_by_hand() -> None:
    """1-D, centres 0 and 1, sigma 1, two actions, unnormalized output (eq. 3), accumulating."""
    alpha, gamma, lam = 0.5, 0.5, 0.5
    e1 = math.exp(-0.5)  # eq. 5 one sigma from a centre
    b0, b1 = [1.0, e1], [e1, 1.0]  # B(x=0), B(x=1)
    phi0, phi1 = [v / (1 + e1) for v in b0], [v / (1 + e1) for v in b1]  # eq. 10
    # step 1: x=0, a=0 (greedy: all values 0), r=1, x'=1; delta = 1 + gamma * 0 - 0
    w1 = [[alpha * 1.0 * p, 0.0] for p in phi0]
    # step 2: x=1, a=0 (greedy: U(1, 0) > U(1, 1) = 0), r=0, x' terminal
    u10 = b1[0] * w1[0][0] + b1[1] * w1[1][0]  # eq. 3
    trace = [gamma * lam * p0 + p1 for p0, p1 in zip(phi0, phi1, strict=True)]
    delta2 = 0.0 + 0.0 - u10
    w2 = [[w1[m][0] + alpha * delta2 * trace[m], 0.0] for m in range(2)]

    w, traces = np.zeros((2, 2)), np.zeros((1, 2, 2))
    args = (alpha, gamma * lam)
    td1 = bf.traced_td_update(
        w,
        traces,
        np.array([b0]),
        np.array([phi0]),
        np.array([b1]),
        [0],
        [1.0],
        [gamma],
        *args,
        [True],
        [False],
        False,
    )
    td2 = bf.traced_td_update(
        w,
        traces,
        np.array([b1]),
        np.array([phi1]),
        np.zeros((1, 2)),
        [0],
        [0.0],
        [0.0],
        *args,
        [True],
        [True],
        False,
    )
    assert td1 == [1.0] and td2 == pytest.approx([delta2], rel=1e-12)
    np.testing.assert_allclose(w, w2, rtol=1e-12)
    assert not traces.any()  # the episode ended: the trace restarts
    # a non-greedy action cuts the trace: only phi(x) of this step is left in it, and replacing
    # traces keep the larger of the decayed trace and phi
    traces[0, :, 0] = [1.0, 1.0]
    w = np.zeros((2, 2))
    bf.traced_td_update(
        w,
        traces,
        np.array([b0]),
        np.array([phi0]),
        np.array([b1]),
        [1],
        [1.0],
        [gamma],
        *args,
        [False],
        [False],
        True,
    )
    np.testing.assert_allclose(traces[0], [[0.0, phi0[0]], [0.0, phi0[1]]], rtol=1e-15)
    traces[0, :, 1] = [0.9, 0.1]
    bf.traced_td_update(
        w,
        traces,
        np.array([b0]),
        np.array([phi0]),
        np.array([b1]),
        [1],
        [0.0],
        [gamma],
        *args,
        [True],
        [False],
        True,
    )
    expected = [max(gamma * lam * 0.9, phi0[0]), max(gamma * lam * 0.1, phi0[1])]
    np.testing.assert_allclose(traces[0, :, 1], expected, rtol=1e-15)


def test_a_function_keeps_its_trace_while_it_exists_unchanged() -> None:
    env = make_vec_env(walk, n_envs=2, seed=0)
    model = EQ("RBFPolicy", env, trace_decay=0.5, policy_kwargs=dict(grid=(2, 2)), seed=0)
    policy = model.policy
    traces = model._traces_now(2)
    traces[...] = np.arange(traces.size).reshape(traces.shape) + 1.0
    before = traces.copy()
    mu, cov, w = policy.mu_np.copy(), policy.cov_np.copy(), policy.w_np.copy()
    # growth appends a function: the others keep their rows, the new one starts from 0
    policy.set_basis(np.vstack([mu, [[0.5, 0.5]]]), np.concatenate([cov, cov[:1]]), np.vstack([w, w[:1]]))
    grown = model._traces_now(2)
    np.testing.assert_array_equal(grown[:, :4], before)
    assert not grown[:, 4].any()
    # a merge of functions 0 and 2 (unification: the rest, then the merged one)
    rest = [1, 3, 4]
    policy.set_basis(
        np.vstack([policy.mu_np[rest], [[0.3, 0.3]]]),
        np.concatenate([policy.cov_np[rest], cov[:1] * 2]),
        np.vstack([policy.w_np[rest], w[:1]]),
    )
    merged = model._traces_now(2)
    np.testing.assert_array_equal(merged[:, :2], before[:, [1, 3]])
    assert not merged[:, 2:].any()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"trace_decay": 1.5}, "trace_decay must be in"),
        ({"trace_decay": 0.5, "trace": "dutch"}, "trace must be"),
    ],
)
def test_bad_trace_settings(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        EQ("RBFPolicy", make_vec_env(walk, n_envs=1), **kwargs)
