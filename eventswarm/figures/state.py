"""Figures drawn from recorded results (never from a live simulation).

:func:`plot_state` draws a snapshot like the paper's "swarm state" figures:
obstacles, the nest 𝒮 (green) and target 𝒯 (red), beacons as black dots
sized by their weight with their guide vectors u^{F₁} (green, towards 𝒮) and
u^{F₂} (red, towards 𝒯), and foragers coloured by state.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon

from eventswarm.config.params import Scenario
from eventswarm.model.states import BEACON, F1, F2

__all__ = ["draw_arena", "plot_state", "save_with_legend"]


def draw_arena(ax: Axes, scenario: Scenario) -> None:
    """Draw the walls, the obstacles, 𝒮 (green) and 𝒯 (red) on ``ax``, with metre axes."""
    a = scenario.arena
    ax.add_patch(
        Polygon([(0, 0), (a.width, 0), (a.width, a.height), (0, a.height)], fill=False, lw=1.5)
    )
    for ob in a.obstacles:
        ax.add_patch(Polygon(ob.polygon, closed=True, color="0.55"))
    ax.add_patch(Circle(scenario.nest.center, scenario.nest.radius, color="tab:green", alpha=0.25))
    ax.add_patch(
        Circle(scenario.target.center, scenario.target.radius, color="tab:red", alpha=0.25)
    )
    ax.set_xlim(-0.05, a.width + 0.05)
    ax.set_ylim(-0.05, a.height + 0.05)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def save_with_legend(fig: Figure, ax: Axes, path: str | Path) -> Path:
    """Put the legend of ``ax`` under it, save ``fig`` as a PNG at ``path``."""
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3, fontsize=8, frameon=False)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    return path


def plot_state(
    scenario: Scenario, snapshots: dict[str, np.ndarray], index: int, path: str | Path
) -> Path:
    """Draw snapshot ``index`` of ``snapshots`` and save it as a PNG at ``path``.

    Parameters
    ----------
    scenario : Scenario
        The scenario of the run (arena, regions).
    snapshots : dict of ndarray
        Stacked snapshots as in ``snapshots.npz``.
    index : int
        Which snapshot (negative counts from the end).
    path : str or Path
        Where to write the PNG.

    Returns
    -------
    Path
    """
    a = scenario.arena
    t = float(snapshots["t"][index])
    pos, state = snapshots["pos"][index], snapshots["state"][index]
    weights, guides = snapshots["weights"][index], snapshots["guides"][index]
    fig = Figure(figsize=(7.0, 7.0 * a.height / a.width + 0.6))
    ax = fig.subplots()
    draw_arena(ax, scenario)

    b = state == BEACON
    if b.any():
        w = weights[b].sum(axis=1)
        size = 4.0 + 60.0 * w / w.max() if w.max() > 0 else np.full(w.shape, 4.0)
        ax.scatter(pos[b, 0], pos[b, 1], s=size, c="black", zorder=3, label="beacon (size ∝ ω)")
        scale = 0.15 / max(float(np.abs(guides[b]).max()), 1e-12)
        for s, colour in ((0, "tab:green"), (1, "tab:red")):
            ax.quiver(
                pos[b, 0],
                pos[b, 1],
                guides[b, s, 0] * scale,
                guides[b, s, 1] * scale,
                color=colour,
                angles="xy",
                scale_units="xy",
                scale=1.0,
                width=0.003,
                zorder=2,
            )
    for code, colour, label in (
        (F1, "tab:blue", "forager F1 (to T)"),
        (F2, "tab:orange", "forager F2 (to S)"),
    ):
        f = state == code
        if f.any():
            ax.scatter(pos[f, 0], pos[f, 1], s=14, c=colour, zorder=4, label=label)
    ax.set_title(f"{scenario.name}: t = {t:.0f} s")
    return save_with_legend(fig, ax, path)
