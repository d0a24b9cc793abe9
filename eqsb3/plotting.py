"""Drawings of an RBF policy's basis allocation (the paper's Figs. 2 and 5-7)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Ellipse

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from eqsb3.policies import RBFPolicy


def plot_basis_allocation(
    policy: RBFPolicy,
    ax: plt.Axes | None = None,
    title: str | None = None,
    action_names: Sequence[str] | None = None,
    axis_labels: Sequence[str] | None = None,
) -> Figure:
    """Draw centres and 1-sigma extents of the basis functions, coloured by greedy action.

    A 2-D observation space gets ellipses (rectangles' half-widths for a rectangular basis);
    a 1-D space gets each function's curve ``B_m(x)`` over the axis.

    :param policy: the policy to draw
    :param ax: axes to draw into (a new figure when None)
    :param title: the axes title
    :param action_names: a legend label per action (default ``a0, a1, ...``)
    :param axis_labels: labels of the observation axes
    :return: the figure
    """
    if ax is None:
        fig, ax = plt.subplots(figsize=(5, 4) if policy.observation_space.shape[0] > 1 else (6, 3))
    else:
        fig = ax.figure
    low = policy.observation_space.low.astype(np.float64)
    high = policy.observation_space.high.astype(np.float64)
    centers = policy.mu_np
    greedy = policy.q_values(centers).argmax(axis=1)
    names = list(action_names) if action_names is not None else [f"a{k}" for k in range(policy.n_actions)]
    colors = plt.get_cmap("tab10")
    d = centers.shape[1]
    if d == 1:
        xs = np.linspace(low[0], high[0], 400)[:, None]
        b, _ = policy.features(xs)
        for m in range(policy.n_basis):
            ax.plot(xs[:, 0], b[:, m], color=colors(int(greedy[m]) % 10), lw=2)
            ax.axvline(centers[m, 0], color=colors(int(greedy[m]) % 10), ls=":", lw=1)
        ax.set_xlim(low[0], high[0])
        ax.set_ylim(0, 1.05)
        ax.set_ylabel("B_m(x)")
    else:
        for m in range(policy.n_basis):
            cov = policy.cov_np[m][:2, :2]
            vals, vecs = np.linalg.eigh(cov)
            angle = float(np.degrees(np.arctan2(vecs[1, -1], vecs[0, -1])))
            ax.add_patch(
                Ellipse(
                    tuple(centers[m, :2]),
                    2 * np.sqrt(vals[-1]),
                    2 * np.sqrt(vals[0]),
                    angle=angle,
                    facecolor=colors(int(greedy[m]) % 10),
                    alpha=0.25,
                    edgecolor=colors(int(greedy[m]) % 10),
                    lw=1.5,
                )
            )
            ax.plot(*centers[m, :2], "o", color=colors(int(greedy[m]) % 10), ms=6)
        ax.set_xlim(low[0], high[0])
        ax.set_ylim(low[1], high[1])
        ax.set_aspect("equal", adjustable="box")
    labels = list(axis_labels) if axis_labels is not None else [f"x{i}" for i in range(d)]
    ax.set_xlabel(labels[0])
    if d > 1:
        ax.set_ylabel(labels[1])
    for k in sorted(set(int(g) for g in greedy)):
        ax.plot([], [], "s", color=colors(k % 10), label=names[k])
    ax.legend(loc="upper right", fontsize=7, title="greedy action", title_fontsize=7)
    ax.set_title(title or f"{policy.n_basis} basis functions")
    fig.tight_layout()
    return fig
