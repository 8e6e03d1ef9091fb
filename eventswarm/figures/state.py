"""Figures drawn from recorded results (never from a live simulation).

:func:`plot_state` draws a snapshot like the paper's "swarm state" figures:
obstacles, the nest 𝒮 (green) and target 𝒯 (red), beacons as black dots
sized by their weight with their guide vectors u^{F₁} (green, towards 𝒮) and
u^{F₂} (red, towards 𝒯), and foragers coloured by state, with a legend of
every mark and a title naming N, the seed and the keys that differ from the
built-in scenario of the same name.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon

from eventswarm.config import legend, palette
from eventswarm.config.params import Scenario
from eventswarm.model.states import BEACON, F1, F2
from eventswarm.rundir.files import RunResult

__all__ = [
    "BEACON_LABEL",
    "add_guide_key",
    "draw_arena",
    "draw_final",
    "overrides_of",
    "plot_state",
    "run_title",
    "save_with_legend",
]


def draw_arena(ax: Axes, scenario: Scenario) -> None:
    """Draw the walls, the obstacles, 𝒮 (green) and 𝒯 (red) on ``ax``, with metre axes."""
    a = scenario.arena
    ax.add_patch(
        Polygon([(0, 0), (a.width, 0), (a.width, a.height), (0, a.height)], fill=False, lw=1.5)
    )
    for k, ob in enumerate(a.obstacles):
        ax.add_patch(
            Polygon(
                ob.polygon,
                closed=True,
                color=palette.OBSTACLE,
                label=legend.OBSTACLE.tex if k == 0 else None,
            )
        )
    ax.add_patch(
        Circle(
            scenario.nest.center,
            scenario.nest.radius,
            color=palette.NEST,
            alpha=0.25,
            label=legend.NEST.tex,
        )
    )
    ax.add_patch(
        Circle(
            scenario.target.center,
            scenario.target.radius,
            color=palette.TARGET,
            alpha=0.25,
            label=legend.TARGET.tex,
        )
    )
    ax.set_xlim(-0.05, a.width + 0.05)
    ax.set_ylim(-0.05, a.height + 0.05)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


#: Legend text of the beacons: their name, and what the size of their dots says.
BEACON_LABEL = legend.BEACON.tex + r" (size $\propto \omega^{F_1} + \omega^{F_2}$)"


def add_guide_key(ax: Axes) -> None:
    """Add legend entries for the guide-vector arrows (green u^{F₁}, red u^{F₂}) to ``ax``."""
    for colour, name in ((palette.GUIDE_F1, legend.GUIDE_F1), (palette.GUIDE_F2, legend.GUIDE_F2)):
        ax.plot([], [], color=colour, marker=r"$\rightarrow$", ls="none", ms=11, label=name.tex)


def overrides_of(scenario: Scenario) -> list[str]:
    """Return ``KEY=VALUE`` for every key in which ``scenario`` differs from the built-in of its name.

    Empty when no built-in scenario has its name (a scenario of the user's own).
    """
    from eventswarm.config.catalog import find_builtin
    from eventswarm.config.labels import value_label
    from eventswarm.config.scenario import ScenarioError, load_scenario, scenario_to_dict
    from eventswarm.studies.study import flatten

    res = find_builtin(scenario.name)
    if res is None:
        return []
    try:
        base, _ = load_scenario(Path(str(res)))
    except ScenarioError:
        return []
    was, now = flatten(scenario_to_dict(base)), flatten(scenario_to_dict(scenario))
    return [
        f"{k}={value_label(v)}"
        for k, v in now.items()
        if k not in ("name", "description") and was.get(k) != v
    ]


def run_title(scenario: Scenario, seed: int | None, width: int = 90) -> str:
    """Return the title of a picture of a run: name, N, seed, and the overrides on a second line."""
    head = f"{scenario.name}: N = {scenario.swarm.n}" + ("" if seed is None else f", seed {seed}")
    changed = ", ".join(overrides_of(scenario))
    if len(changed) > width:
        changed = changed[: width - 1] + "…"
    return f"{head}\n{changed}" if changed else head


def save_with_legend(fig: Figure, ax: Axes, path: str | Path) -> Path:
    """Put the legend of ``ax`` under it, save ``fig`` as a PNG at ``path``."""
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3, fontsize=8, frameon=False)
    fig.tight_layout()
    path = Path(path)
    # "tight": the title's two lines and the legend's rows are inside the picture.
    fig.savefig(path, dpi=110, bbox_inches="tight")
    return path


def _beacon_sizes(w: np.ndarray) -> np.ndarray:
    """Marker areas of beacons of total weights ``w``: 4 to 64 points², in proportion to ``w``.

    A weight that overflowed (``inf``, or ``nan`` from ``inf - inf``) gets the largest
    marker: one nan size made matplotlib fail on the whole picture.
    """
    finite = np.isfinite(w)
    size = np.full(w.shape, 64.0)
    top = float(w[finite].max()) if finite.any() else 0.0
    size[finite] = 4.0 + 60.0 * w[finite] / top if top > 0 else 4.0
    return size


def plot_state(
    scenario: Scenario,
    snapshots: dict[str, np.ndarray],
    index: int,
    path: str | Path,
    seed: int | None = None,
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
    seed : int, optional
        The run's seed, for the title (which also names N and the keys that
        differ from the built-in scenario of the same name).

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

    # Robots whose position is not finite cannot be drawn (and would void the whole picture).
    b = (state == BEACON) & np.isfinite(pos).all(axis=1)
    if b.any():
        size = _beacon_sizes(weights[b].sum(axis=1))
        ax.scatter(pos[b, 0], pos[b, 1], s=size, c=palette.BEACON, zorder=3, label=BEACON_LABEL)
        # Arrows only where both guides are finite, scaled by the largest finite one.
        g = b & np.isfinite(guides).all(axis=(1, 2))
        top = float(np.abs(guides[g]).max()) if g.any() else 0.0
        scale = 0.15 / max(top, 1e-12)
        for s, colour in ((0, palette.GUIDE_F1), (1, palette.GUIDE_F2)):
            ax.quiver(
                pos[g, 0],
                pos[g, 1],
                guides[g, s, 0] * scale,
                guides[g, s, 1] * scale,
                color=colour,
                angles="xy",
                scale_units="xy",
                scale=1.0,
                width=0.003,
                zorder=2,
            )
        add_guide_key(ax)
    for code, colour, label in (
        (F1, palette.FORAGER_F1, legend.FORAGER_F1.tex),
        (F2, palette.FORAGER_F2, legend.FORAGER_F2.tex),
    ):
        f = (state == code) & np.isfinite(pos).all(axis=1)
        if f.any():
            ax.scatter(pos[f, 0], pos[f, 1], s=14, c=colour, zorder=4, label=label)
    title = run_title(scenario, seed).split("\n", 1)
    title[0] += f", t = {t:.0f} s"
    ax.set_title("\n".join(title), fontsize="medium")
    return save_with_legend(fig, ax, path)


def draw_final(result: RunResult, path: Path) -> None:
    """Draw ``final.png`` of a run at ``path``: its last snapshot (:func:`plot_state`).

    The picture a run directory holds, handed to
    :func:`eventswarm.rundir.files.write_run` by those that draw it (``eventswarm
    run``, :func:`eventswarm.write_run`, ``eventswarm sweep --picture``).
    """
    plot_state(result.scenario, result.snapshots, -1, path, seed=result.seed)
