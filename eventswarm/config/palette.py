"""The colours of every picture: one palette for ``final.png``, ``graph``, ``animate`` and ``view``.

The figures (matplotlib) and the view (Plotly) both read these hex colours,
so a forager F₁, a guide vector or an encoded path has the same colour in
every picture of a run. It lives beside :mod:`eventswarm.config.labels`,
which both may import (``view`` does not import ``figures``).
"""

from __future__ import annotations

__all__ = [
    "BEACON",
    "BLOCKED_EDGE",
    "EDGE",
    "EDGE_FAINT",
    "ENTROPY",
    "FAULT",
    "FORAGER_F1",
    "FORAGER_F2",
    "GUIDE_F1",
    "GUIDE_F2",
    "NEST",
    "OBSTACLE",
    "PATH_ST",
    "PATH_TS",
    "RADIO_CAPPED",
    "RADIO_COLLIDED",
    "RADIO_DELIVERED",
    "RADIO_LOST",
    "SERIES",
    "TARGET",
    "TEXT",
    "TEXT_NOTE",
]

#: Beacons (their size or colour scale carries the weights).
BEACON = "#000000"
#: Foragers F₁ (looking for 𝒯) and F₂ (looking for 𝒮).
FORAGER_F1 = "#1f77b4"
FORAGER_F2 = "#ff7f0e"
#: The nest 𝒮 and the target 𝒯, and the guide vectors that point back to them.
NEST = "#2ca02c"
TARGET = "#d62728"
GUIDE_F1 = NEST
GUIDE_F2 = TARGET
#: The encoded paths 𝒮 → 𝒯 and 𝒯 → 𝒮: neither forager colour, so a path over foragers shows.
PATH_ST = "#1f4e9c"
PATH_TS = "#e377c2"
#: Edges of the beacon graph, and pairs in range whose segment crosses an obstacle.
EDGE = "#595959"
BLOCKED_EDGE = TARGET
#: Edges drawn under moving robots (the view, the animation): lighter, so the robots show.
EDGE_FAINT = "#b0b0b0"
#: Obstacles, and the regions of the faults (kill-beacons, blackout).
OBSTACLE = "#8c8c8c"
FAULT = "#9467bd"
#: Lines of the view's time series: a count of one kind (round trips, packets sent), the
#: social entropy, and what became of the packets.
SERIES = "#444444"
ENTROPY = "#7f3f98"
RADIO_DELIVERED = "#2ca02c"
RADIO_CAPPED = "#9467bd"
RADIO_COLLIDED = "#d62728"
RADIO_LOST = "#8c564b"
#: Text of the view (Plotly's own dark blue), and its notes under the title.
TEXT = "#2a3f5f"
TEXT_NOTE = "#555555"
