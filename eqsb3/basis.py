"""Pure math of Extended Q-learning: basis functions, Boltzmann, similarity and the merge.

Nothing here knows SB3 or torch: every function takes and returns numpy arrays, so the
equations can be checked against hand computations. Equation numbers refer to
Enokida et al., "Extended Q-Learning: Reinforcement Learning Using Self-Organized State
Space" (RoboCup 2000), read as ``shared/paper/READING.md`` says.

Shapes: ``B`` observations of dimension ``d``, ``N`` basis functions, ``K`` actions.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

WeightRule = Literal["paper", "preserve"]
WEIGHT_RULES: tuple[str, ...] = ("paper", "preserve")


# ----------------------------------------------------------------------------- layout
def grid_edges(low: np.ndarray, high: np.ndarray, grid: tuple[int, ...]) -> list[np.ndarray]:
    """Cell edges of a regular grid over the box ``[low, high]``, one array per axis.

    :param low: lower bounds, shape (d,)
    :param high: upper bounds, shape (d,)
    :param grid: number of cells per axis, length d
    :return: ``d`` arrays of ``grid[i] + 1`` increasing edges; the first is ``low[i]`` and the
        last ``high[i]`` exactly
    """
    low = np.asarray(low, dtype=np.float64)
    high = np.asarray(high, dtype=np.float64)
    if len(grid) != low.shape[0]:
        raise ValueError(f"grid {tuple(grid)} has {len(grid)} axes, the observation space has {low.shape[0]}")
    if any(int(g) < 1 for g in grid):
        raise ValueError(f"grid {tuple(grid)} must have at least one cell per axis")
    if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
        raise ValueError("a grid needs finite observation bounds; pass explicit centers/covariances instead")
    edges = []
    for i, g in enumerate(grid):
        e = np.linspace(low[i], high[i], int(g) + 1)
        e[0], e[-1] = low[i], high[i]
        edges.append(e)
    return edges


def grid_cells(
    low: np.ndarray, high: np.ndarray, grid: tuple[int, ...]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The cells of a regular grid, in C order (the last axis varies fastest).

    :return: ``(cell_low, cell_high, centers)``, each of shape (N, d) with ``N = prod(grid)``;
        centres are the cell midpoints. Neighbouring cells share their edge to the last bit.
    """
    edges = grid_edges(low, high, grid)
    lows = np.stack(np.meshgrid(*[e[:-1] for e in edges], indexing="ij"), axis=-1).reshape(-1, len(grid))
    highs = np.stack(np.meshgrid(*[e[1:] for e in edges], indexing="ij"), axis=-1).reshape(-1, len(grid))
    return lows, highs, 0.5 * (lows + highs)


# ------------------------------------------------------------------------- activations
def rectangular_activations(
    x: np.ndarray, cell_low: np.ndarray, cell_high: np.ndarray, space_high: np.ndarray
) -> np.ndarray:
    """Rectangular basis functions (eq. 4) on half-open cells ``[low, high)``.

    A cell whose upper edge is the observation space's upper bound also holds that bound, so
    cells that tile the space put every point of it in exactly one cell: EQ-learning is then
    exactly tabular Q-learning.

    :param x: observations, shape (B, d)
    :param cell_low: lower cell edges, shape (N, d)
    :param cell_high: upper cell edges, shape (N, d)
    :param space_high: the observation space's upper bound, shape (d,)
    :return: activations in {0, 1}, shape (B, N)
    """
    x = x[:, None, :]
    inside = (x >= cell_low) & ((x < cell_high) | ((x == cell_high) & (cell_high >= space_high)))  # eq. 4
    return inside.all(axis=-1).astype(np.float64)


def mahalanobis_sq(x: np.ndarray, centers: np.ndarray, precisions: np.ndarray) -> np.ndarray:
    """Squared Mahalanobis distances ``d_n^2(x)`` (eq. 15) of every x to every centre.

    :param x: points, shape (B, d)
    :param centers: ``mu_n``, shape (N, d)
    :param precisions: ``Sigma_n^-1``, shape (N, d, d)
    :return: shape (B, N)
    """
    diff = x[:, None, :] - centers[None, :, :]
    return np.einsum("bni,nij,bnj->bn", diff, precisions, diff)  # eq. 15


def gaussian_activations(d2: np.ndarray) -> np.ndarray:
    """Gaussian basis functions (eq. 5) from squared Mahalanobis distances, shape (B, N)."""
    return np.exp(-0.5 * d2)  # eq. 5


def normalized_gaussian_activations(d2: np.ndarray) -> np.ndarray:
    """``B_m(x) / sum_j B_j(x)`` of eq. 10 for Gaussians, computed in the log domain.

    This is a softmax of ``-d2 / 2`` over the basis functions: equal to the ratio wherever
    that ratio is representable, and still defined far from every centre, where each
    ``B_j(x)`` underflows to 0. There the functions nearest to x (in their own Mahalanobis
    metric) share the whole step instead of a 0/0.

    :param d2: squared Mahalanobis distances, shape (B, N)
    :return: shape (B, N), each row sums to 1
    """
    z = -0.5 * d2
    z = np.exp(z - z.max(axis=1, keepdims=True))
    return z / z.sum(axis=1, keepdims=True)  # eq. 10


def normalize_activations(b: np.ndarray) -> np.ndarray:
    """``B_m(x) / sum_j B_j(x)`` (eq. 10) for activations that may all be 0.

    A row whose activations sum to 0 (a point outside every rectangular cell) stays 0:
    nothing is updated there and its utility is 0 for every action.

    :param b: activations, shape (B, N)
    :return: shape (B, N)
    """
    total = b.sum(axis=1, keepdims=True)
    return np.divide(b, total, out=np.zeros_like(b), where=total > 0)  # eq. 10


# ---------------------------------------------------------------------- learning stage
def sequential_td_update(
    w: np.ndarray,
    out: np.ndarray,
    phi: np.ndarray,
    out_next: np.ndarray,
    actions: list[int],
    rewards: list[float],
    discounts: list[float],
    alpha: float,
    q_cur: list[list[float]] | None = None,
) -> list[float]:
    """Apply eqs. 9-10 in place to ``w`` for a batch of transitions, one after another.

    Transition ``i`` is ``(x_i, a_i, r_i, x'_i)``; its update
    ``W_m(a_i) += alpha * phi_m(x_i) * (r_i + discount_i * max_k U(x'_i, k) - U(x_i, a_i))``
    sees the weights left by transitions ``0 .. i-1``, exactly as if they had been applied in
    separate calls, to the last bit. It is computed without a numpy call per transition:
    ``U`` is linear in ``w``, so the effect of update ``i`` on the utilities later transitions
    read is ``alpha td_i <out_j, phi_i>`` (for action ``a_i`` only), tracked in plain floats;
    the weights are then changed by one unbuffered ``np.add.at`` in transition order.

    :param w: weights ``W_m(a)``, shape (N, K), updated in place
    :param out: ``U(x_i, .) = out[i] @ w`` (eq. 3): the activations ``B(x_i)`` (or the
        normalized ones for a normalized-output network), shape (n, N)
    :param phi: normalized activations ``B_m(x_i) / sum_j B_j(x_i)`` (eq. 10), shape (n, N)
    :param out_next: the same as ``out`` at ``x'_i``, shape (n, N)
    :param actions: the actions ``a_i``
    :param rewards: the rewards ``r_i``
    :param discounts: ``gamma`` where ``x'_i`` bootstraps, 0 at a terminal transition
    :param alpha: the learning rate of eq. 10
    :param q_cur: ``(out @ w).tolist()`` when the caller has it already (else computed here)
    :return: the temporal-difference errors ``td_i`` (eq. 9)
    """
    n = len(actions)
    if q_cur is None:
        q_cur = (out @ w).tolist()  # eq. 3 at x_i
    elif n > 1:
        q_cur = [list(row) for row in q_cur]  # corrected below: not the caller's lists
    if n == 1:  # one env: no later transition to correct, one column of w to change
        a = actions[0]
        q_next1 = (out_next @ w).tolist()[0]  # eq. 3 at x'
        td = rewards[0] + discounts[0] * max(q_next1) - q_cur[0][a]  # eqs. 9, 11
        column = w[:, a]
        column += (alpha * td) * phi[0]  # eq. 10: N_m(x) = alpha * phi_m(x); eq. 9, in place
        return [td]
    q_next = (out_next @ w).tolist()  # eq. 3 at x'_i
    g_cur = (phi @ out.T).tolist()  # [i][j] = <phi_i, out_j>
    g_next = (phi @ out_next.T).tolist()
    steps, errors = [], []
    for i in range(n):
        a = actions[i]
        td = rewards[i] + discounts[i] * max(q_next[i]) - q_cur[i][a]  # eqs. 9, 11
        step = alpha * td  # eq. 10: N_m(x) = alpha * phi_m(x)
        if step != 0.0:
            gc, gn = g_cur[i], g_next[i]
            for j in range(i + 1, n):  # what later transitions read after this update
                q_next[j][a] += step * gn[j]  # M(x'_j) looks at every action
                if actions[j] == a:  # U(x_j, a_j) only changes for the same action
                    q_cur[j][a] += step * gc[j]
        steps.append(step)
        errors.append(td)
    # eq. 9 for every transition, applied in order: ufunc.at is unbuffered, so two updates
    # of one weight add up as (w + s_1) + s_2, to the bit as one call per transition would
    np.add.at(w.T, np.asarray(actions, dtype=np.intp), np.asarray(steps)[:, None] * phi)
    return errors


# ------------------------------------------------------------------- action selection
def log_boltzmann(u: np.ndarray, temperature: float) -> np.ndarray:
    """Log-probabilities of the Boltzmann distribution (eq. 27), computed stably.

    :param u: utilities ``U(x, a)``, shape (..., K)
    :param temperature: ``T > 0``
    :return: ``log p(x, a)``, shape (..., K); finite for any finite ``U / T``
    """
    z = np.asarray(u, dtype=np.float64) / temperature
    z = z - z.max(axis=-1, keepdims=True)
    return z - np.log(np.exp(z).sum(axis=-1, keepdims=True))  # eq. 27


def boltzmann(u: np.ndarray, temperature: float) -> np.ndarray:
    """Boltzmann action probabilities ``p(x, a)`` (eqs. 24-27), shape (..., K)."""
    z = np.asarray(u, dtype=np.float64) / temperature
    z = np.exp(z - z.max(axis=-1, keepdims=True))
    return z / z.sum(axis=-1, keepdims=True)  # eq. 27


def sample_boltzmann(
    u: np.ndarray, temperature: float, rng: np.random.Generator, gumbel: np.ndarray | None = None
) -> np.ndarray:
    """Draw one action per row from the Boltzmann distribution of eq. 27.

    Uses the Gumbel-max identity: ``argmax_a (U(x, a) / T + G_a)`` with i.i.d. standard Gumbel
    ``G_a`` is distributed as ``p(x, a)`` of eq. 27. It never exponentiates ``U / T``, so it
    cannot overflow, and costs three array operations.

    :param u: utilities, shape (B, K)
    :param temperature: ``T > 0``
    :param rng: the random generator to draw from
    :param gumbel: standard Gumbel noise of ``u``'s shape drawn beforehand (then ``rng`` is unused)
    :return: action indices, shape (B,)
    """
    noise = rng.gumbel(size=u.shape) if gumbel is None else gumbel
    return (u * (1.0 / temperature) + noise).argmax(axis=1)  # eq. 27


# ------------------------------------------------------------------------ unification
def kl_divergence(log_p: np.ndarray, log_q: np.ndarray) -> np.ndarray:
    """K-L information number ``I(P; Q) = sum_i p_i log(p_i / q_i)`` (eq. 14), from log-probs.

    :param log_p: shape (..., K)
    :param log_q: shape (..., K)
    :return: shape (...), >= 0
    """
    return np.maximum((np.exp(log_p) * (log_p - log_q)).sum(axis=-1), 0.0)  # eq. 14


def value_gap_temperature(u_at_centers: np.ndarray, factor: float) -> float:
    """A temperature tied to the value gaps: ``factor`` x the mean action-value range at the centres.

    ``g = mean_n (max_a U(mu_n, a) - min_a U(mu_n, a))``. The Boltzmann distributions of
    eqs. 12-13 at ``T = factor * g`` do not change when every reward (hence every ``U``) is
    multiplied by a positive constant or shifted by one: the K-L term of eq. 16 then means
    the same thing whatever the reward scale. Where every gap is 0 (e.g. all weights equal)
    any temperature gives the same uniform distributions; 1 is returned.

    :param u_at_centers: ``U(mu_n, a)``, shape (N, K)
    :param factor: the temperature in units of the mean gap, > 0
    :return: the temperature, > 0 and finite
    """
    u = np.asarray(u_at_centers, dtype=np.float64)
    if u.size == 0:
        return 1.0
    gap = float(np.mean(u.max(axis=1) - u.min(axis=1)))
    temperature = factor * gap
    return temperature if 0.0 < temperature < np.inf else 1.0


def center_distances(centers: np.ndarray, precisions: np.ndarray) -> np.ndarray:
    """Squared Mahalanobis distances between the centres (eq. 15), in the first one's metric.

    :param centers: shape (N, d)
    :param precisions: shape (N, d, d)
    :return: shape (N, N), entry [n, m] = d_n^2(mu_m)
    """
    diff = centers[None, :, :] - centers[:, None, :]  # [n, m] = mu_m - mu_n
    return np.einsum("nmi,nij,nmj->nm", diff, precisions, diff)  # eq. 15, [n, m] = d_n^2(mu_m)


def similarity_matrix(
    centers: np.ndarray,
    precisions: np.ndarray,
    u_at_centers: np.ndarray,
    temperature: float,
    a: float,
    b: float,
    distances: np.ndarray | None = None,
    value_weight: float = 0.0,
) -> np.ndarray:
    """The similarities ``s_n(m)`` (eq. 16) of every ordered pair of basis functions.

    ``s_n(m) = exp(-a I(P(mu_n); P(mu_m)) - b d_n^2(mu_m))``, with ``P(mu_n)`` the Boltzmann
    distribution at centre n (eqs. 12-13) and ``d_n`` the Mahalanobis distance in basis n's
    metric (eq. 15). The matrix is not symmetric. Its diagonal is 0: a function is always
    similar to itself and is never merged with itself.

    Beyond the paper, ``value_weight = c > 0`` adds ``- c ((V_n - V_m) / sd(V))^2`` to the
    exponent, with ``V_n = max_a U(mu_n, a)`` and ``sd(V)`` their standard deviation over the
    centres: two functions that prefer the same actions but sit at different heights of the
    value function (MountainCar's spiral) are no longer alike. Scale-free: it does not change
    when every ``U`` is multiplied by a positive constant or shifted; no term when all ``V``
    are equal.

    :param centers: shape (N, d)
    :param precisions: shape (N, d, d)
    :param u_at_centers: ``U(mu_n, a)``, shape (N, K)
    :param temperature: ``T`` of eq. 27
    :param a: weight of the K-L term
    :param b: weight of the distance term
    :param distances: :func:`center_distances` of ``centers`` and ``precisions`` when the
        caller keeps them (they change only with the basis, not with the weights)
    :param value_weight: ``c`` of the value term (0: eq. 16 as printed)
    :return: shape (N, N), entry [n, m] = s_n(m)
    """
    log_p = log_boltzmann(u_at_centers, temperature)  # eqs. 12-13
    kl = kl_divergence(log_p[:, None, :], log_p[None, :, :])  # eq. 14, [n, m] = I(P_n; P_m)
    d2 = center_distances(centers, precisions) if distances is None else distances  # eq. 15
    exponent = -a * kl - b * d2  # eq. 16
    if value_weight > 0 and len(u_at_centers):  # beyond eq. 16: the values' heights
        v = np.max(u_at_centers, axis=1)
        if (spread := float(np.std(v))) > 0:
            exponent -= value_weight * ((v[:, None] - v[None, :]) / spread) ** 2
    s = np.exp(exponent)  # eq. 16
    s.flat[:: s.shape[1] + 1] = 0.0  # the diagonal (np.fill_diagonal's own way)
    return s


def merge(
    mu_n: np.ndarray,
    sigma_n: np.ndarray,
    w_n: np.ndarray,
    mu_m: np.ndarray,
    sigma_m: np.ndarray,
    w_m: np.ndarray,
    weight_rule: WeightRule = "preserve",
    normalized_output: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unify Gaussian basis functions n and m into one (eqs. 19-23).

    :param mu_n: centre of n, shape (d,)
    :param sigma_n: covariance of n, shape (d, d)
    :param w_n: weights ``W_n(a)``, shape (K,)
    :param mu_m: centre of m, shape (d,)
    :param sigma_m: covariance of m, shape (d, d)
    :param w_m: weights of m, shape (K,)
    :param weight_rule: ``"paper"``: eq. 23 as printed, ``W_n B_n(mu_n) + W_m B_m(mu_m)``, which
        for Gaussians is ``W_n + W_m``. ``"preserve"``: ``W_n B_n(mu_new) + W_m B_m(mu_new)``,
        which keeps the pair's contribution to ``U(mu_new)`` (READING.md).
    :param normalized_output: with a policy whose output is normalized
        (``U = sum W B / sum B``), ``"preserve"`` divides the weights by
        ``B_n(mu_new) + B_m(mu_new)``: the pair's weighted average at ``mu_new``, which keeps the
        normalized value there exactly when the other functions are negligible at ``mu_new``
        (approximately otherwise). Ignored by ``"paper"``.
    :return: ``(mu_new, sigma_new, w_new)``
    """
    if weight_rule not in WEIGHT_RULES:
        raise ValueError(f"weight_rule must be one of {WEIGHT_RULES}, not {weight_rule!r}")
    prec_n, prec_m = np.linalg.inv(sigma_n), np.linalg.inv(sigma_m)
    dn_m = float((mu_m - mu_n) @ prec_n @ (mu_m - mu_n))  # d_n^2(mu_m), eq. 15
    dm_n = float((mu_n - mu_m) @ prec_m @ (mu_n - mu_m))  # d_m^2(mu_n), eq. 15
    big_d = dn_m + dm_n  # eq. 20
    # eq. 19 (at the same centre there is nothing to interpolate)
    mu_new = (dm_n / big_d) * mu_n + (dn_m / big_d) * mu_m if big_d > 0 else mu_n.copy()
    dx = mu_new - mu_n  # eq. 22
    sigma_new = sigma_n + np.diag(dx**2)  # eq. 21
    if weight_rule == "paper":
        w_new = w_n * 1.0 + w_m * 1.0  # eq. 23 as printed: B_n(mu_n) = B_m(mu_m) = 1
    else:
        bn = float(np.exp(-0.5 * (mu_new - mu_n) @ prec_n @ (mu_new - mu_n)))  # B_n(mu_new), eq. 5
        bm = float(np.exp(-0.5 * (mu_new - mu_m) @ prec_m @ (mu_new - mu_m)))  # B_m(mu_new), eq. 5
        w_new = w_n * bn + w_m * bm  # eq. 23, value-preserving reading
        if normalized_output:
            w_new = w_new / (bn + bm)
    return mu_new, sigma_new, w_new


# -------------------------------------------------------------------------- growth
def nearest_basis(
    x: np.ndarray,
    centers: np.ndarray,
    precisions: np.ndarray,
    diagonal: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[int, float]:
    """The basis function most active at ``x`` and its squared Mahalanobis distance (eq. 15).

    :param x: one point, shape (d,)
    :param centers: shape (N, d), N >= 1
    :param precisions: shape (N, d, d)
    :param diagonal: for diagonal covariances, ``(centers.T, -precisions[:, i, i].T / 2)``, both
        (d, N): the same distances to the bit as :func:`mahalanobis_sq` (its terms
        ``(dx_i P_ii) dx_i`` added in the order of ``i``, scaled by -1/2, which is exact unless
        a term is subnormal, i.e. x within ~1e-154 standard deviations of a centre, where
        both give an activation of 1), at a fraction of the cost of the (N, d, d) products
    :return: ``(index, d_n^2(x))``; the largest activation ``B_n(x)`` (eq. 5) is ``exp(-d2 / 2)``
    """
    x = np.asarray(x, dtype=np.float64)
    if diagonal is None:
        d2 = mahalanobis_sq(x[None], centers, precisions)[0]  # eq. 15
    else:
        centers_t, half_precision_t = diagonal
        diff = x.reshape(-1, 1) - centers_t
        terms = np.multiply(diff, half_precision_t)
        terms *= diff  # -(dx_i P_ii dx_i) / 2
        total = terms[0].copy()
        for row in terms[1:]:
            total += row
        d2 = -2.0 * total  # eq. 15
    n = int(np.argmin(d2))
    return n, float(d2[n])


def insertion_weights(u_at_x: np.ndarray, normalized_output: bool) -> np.ndarray:
    """Weights of a new Gaussian centred at ``x`` that leave ``U(x, .)`` unchanged.

    With the unnormalized output of eq. 3, ``U'(x) = U(x) + W_new B_new(x)``, so
    ``W_new = 0``. With a normalized output, ``U'(x) = (sum_m W_m B_m(x) + W_new) /
    (sum_m B_m(x) + 1)`` (``B_new(x) = 1``), which equals ``U(x) = sum_m W_m B_m(x) / sum_m
    B_m(x)`` exactly when ``W_new = U(x)``. Elsewhere ``U`` moves toward ``U(x)`` in the new
    function's neighbourhood, as a resource-allocating network's new unit does.

    :param u_at_x: ``U(x, .)`` before the insertion, shape (K,)
    :param normalized_output: whether ``U = sum W B / sum B``
    :return: ``W_new(.)``, shape (K,)
    """
    u = np.asarray(u_at_x, dtype=np.float64)
    return u.copy() if normalized_output else np.zeros_like(u)
