"""Drawings of an RBF policy's basis allocation (the paper's Figs. 2 and 5-7)."""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import PatchCollection
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Ellipse, Patch

from eqsb3.policies import RBFPolicy

_GRID = 121  # resolution of the greedy-action map (points per axis) ...
_MAP_EVALUATIONS = 1_000_000  # ... fewer when points x functions exceed this (over 68 functions)


def plot_basis_allocation(
    policy: RBFPolicy,
    ax: plt.Axes | None = None,
    title: str | None = None,
    action_names: Sequence[str] | None = None,
    axis_labels: Sequence[str] | None = None,
) -> Figure:
    """Draw the basis functions over the observation space and the greedy policy they encode.

    The background is the greedy action ``argmax_a U(x, a)`` at every point (light colours);
    each basis function is drawn at its centre, coloured by the greedy action there, with its
    1-sigma extent: an ellipse in 2-D (the first two axes), its curve ``B_m(x)`` in 1-D. ``ax``
    None: a new figure; ``action_names``: legend labels (default ``a0, a1, ...``).
    """
    space, d = policy.observation_space, policy.observation_space.shape[0]
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 4.5) if d > 1 else (7, 3.2))
    low, high = (np.asarray(b, float) for b in policy.grid_bounds or (space.low, space.high))
    if not np.all(np.isfinite(low) & np.isfinite(high)):  # infinite bounds: where the functions are
        sd = np.sqrt(np.einsum("nii->ni", policy.cov_np)) if policy.n_basis else np.ones((1, len(low)))
        mu = policy.mu_np if policy.n_basis else np.zeros((1, len(low)))
        low = np.where(np.isfinite(low), low, (mu - 2 * sd).min(axis=0))
        high = np.where(np.isfinite(high), high, (mu + 2 * sd).max(axis=0))
    k = policy.n_actions
    names = list(action_names) if action_names is not None else [f"a{i}" for i in range(k)]
    palette = [plt.get_cmap("tab10")(i % 10) for i in range(k)]
    centers = policy.mu_np
    greedy = policy.q_values(centers).argmax(axis=1)
    labels = list(axis_labels) if axis_labels is not None else [f"x{i}" for i in range(d)]

    background = dict(
        cmap=ListedColormap(palette), vmin=-0.5, vmax=k - 0.5, alpha=0.25, origin="lower", aspect="auto"
    )
    if d == 1:
        xs = np.linspace(low[0], high[0], 600)[:, None]
        actions = policy.q_values(xs).argmax(axis=1)[None, :]
        ax.imshow(actions, extent=(low[0], high[0], 0.0, 1.05), **background)
        b, _ = policy.features(xs)
        for m in range(policy.n_basis):
            color = palette[int(greedy[m])]
            ax.plot(xs[:, 0], b[:, m], color=color, lw=2)
            ax.axvline(centers[m, 0], color=color, ls=":", lw=1)
        ax.set(xlim=(low[0], high[0]), ylim=(0, 1.05), ylabel="B_m(x)")
    else:
        n = int(np.clip(np.sqrt(_MAP_EVALUATIONS / max(policy.n_basis, 1)), 41, _GRID))
        g0, g1 = np.linspace(low[0], high[0], n), np.linspace(low[1], high[1], n)
        mesh = np.zeros((n * n, d))
        mesh[:, :2] = np.stack(np.meshgrid(g0, g1, indexing="xy"), axis=-1).reshape(-1, 2)
        if d > 2:  # other axes at the middle of their range
            mesh[:, 2:] = 0.5 * (low[2:] + high[2:])
        actions = policy.q_values(mesh).argmax(axis=1).reshape(n, n)
        ax.imshow(actions, extent=(low[0], high[0], low[1], high[1]), interpolation="nearest", **background)
        vals, vecs = np.linalg.eigh(policy.cov_np[:, :2, :2])  # 1-sigma ellipses of the first two axes
        angles = np.degrees(np.arctan2(vecs[:, 1, -1], vecs[:, 0, -1]))
        sizes = 2 * np.sqrt(vals)
        shapes = zip(centers[:, :2], sizes[:, -1], sizes[:, 0], angles, strict=True)
        ellipses = [Ellipse(c, w, h, angle=a) for c, w, h, a in shapes]
        colors = [palette[int(a)] for a in greedy]
        # one collection each (not an artist per function: hundreds of functions draw in a blink)
        ax.add_collection(PatchCollection(ellipses, facecolors="none", edgecolors=colors, linewidths=2))
        ax.scatter(centers[:, 0], centers[:, 1], s=49, c=colors, edgecolors="black", linewidths=0.8, zorder=3)
        ax.set(xlim=(low[0], high[0]), ylim=(low[1], high[1]), ylabel=labels[1])
    ax.set_xlabel(labels[0])
    handles = [Patch(facecolor=palette[i], label=names[i]) for i in range(k)]
    legend = {"loc": "center left", "bbox_to_anchor": (1.01, 0.5), "title": "greedy action"}
    ax.legend(handles=handles, fontsize=8, title_fontsize=8, **legend)
    ax.set_title(title or f"{policy.n_basis} basis functions", fontsize=10)
    ax.figure.tight_layout()
    return ax.figure
