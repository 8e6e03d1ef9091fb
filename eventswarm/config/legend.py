"""The names of what the pictures draw: one legend language for ``final.png``, ``graph``, ``animate`` and ``view``.

Each thing drawn has one name, written twice: in matplotlib's mathtext for
the figures (:mod:`eventswarm.figures`) and in the HTML subset of Plotly for
the view (:mod:`eventswarm.view`), so that a legend entry of one picture reads
as the entry of the same thing in another. Its colour is in
:mod:`eventswarm.config.palette`, under the same name.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "BEACON",
    "BLOCKED_EDGE",
    "FORAGER_F1",
    "FORAGER_F2",
    "GUIDE_F1",
    "GUIDE_F2",
    "NEST",
    "OBSTACLE",
    "PATH_ST",
    "PATH_TS",
    "SHORTEST_PATH",
    "TARGET",
    "Name",
    "edges",
]


@dataclass(frozen=True)
class Name:
    """The legend name of one thing drawn.

    Attributes
    ----------
    tex : str
        In matplotlib mathtext (the figures).
    html : str
        In Plotly's HTML subset (the view).
    """

    tex: str
    html: str


NEST = Name(r"nest $\mathcal{S}$", "nest 𝒮")
TARGET = Name(r"target $\mathcal{T}$", "target 𝒯")
OBSTACLE = Name("obstacle", "obstacle")
#: A beacon B; the figures add what the size of its dot says.
BEACON = Name("beacon", "beacon")
FORAGER_F1 = Name(r"forager $F_1$ (to $\mathcal{T}$)", "forager F₁ (to 𝒯)")
FORAGER_F2 = Name(r"forager $F_2$ (to $\mathcal{S}$)", "forager F₂ (to 𝒮)")
GUIDE_F1 = Name(r"guide $u^{F_1}$ (to $\mathcal{S}$)", "guide u<sup>F₁</sup> (to 𝒮)")
GUIDE_F2 = Name(r"guide $u^{F_2}$ (to $\mathcal{T}$)", "guide u<sup>F₂</sup> (to 𝒯)")
PATH_ST = Name("encoded path S→T", "encoded path S→T")
PATH_TS = Name("encoded path T→S", "encoded path T→S")
SHORTEST_PATH = Name("shortest path", "shortest path")
BLOCKED_EDGE = Name(
    "in range, through an obstacle (no edge)", "in range, through an obstacle (no edge)"
)


def edges(reach: float | None) -> Name:
    """Return the name of the beacon graph's edges, which join beacons within ``reach``·δ."""
    if reach is None:
        return Name("edges", "edges")
    return Name(rf"edges $\leq {reach:g}\delta$", f"edges ≤ {reach:g}δ")
