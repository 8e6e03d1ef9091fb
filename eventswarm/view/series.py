"""The time-series panels of the page, right of the arena, and the line at the time shown.

:func:`add_series` draws the run's time series, one panel per entry of
:data:`eventswarm.view.frames.PANELS`; :func:`add_time_lines` adds the line
of each panel that marks the time of the frame shown (they move with it).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from eventswarm.config import palette
from eventswarm.view.frames import PANELS, TIME

__all__ = ["add_series", "add_time_lines"]


def add_series(fig: Any, timeseries: pd.DataFrame, duration: float) -> list[tuple[float, float]]:
    """Add the time series of a run to the panels of ``fig``; return each panel's y range."""
    import plotly.graph_objects as go

    ts = timeseries
    ranges: list[tuple[float, float]] = []
    for r, (_, ylabel, lines) in enumerate(PANELS, start=1):
        lo, hi = math.inf, -math.inf
        for col, label, colour, fmt in lines:
            if col not in ts:
                continue
            y = pd.to_numeric(ts[col], errors="coerce").to_numpy(dtype=float)
            if np.isfinite(y).any():
                lo, hi = min(lo, float(np.nanmin(y))), max(hi, float(np.nanmax(y)))
            fig.add_trace(
                go.Scatter(
                    x=ts["t"].to_numpy(dtype=float),
                    y=y,
                    mode="lines",
                    name=label,
                    line={"color": colour, "width": 1.5},
                    legend=f"legend{r + 1}",
                    showlegend=len(lines) > 1,
                    hovertemplate=f"{label} %{{y:{fmt}}} at t = %{{x:{TIME}}} s<extra></extra>",
                ),
                row=r,
                col=2,
            )
        if not math.isfinite(lo):
            lo, hi = 0.0, 1.0
        if hi <= lo:
            hi = lo + 1.0
        ranges.append((lo, hi))
        # Room above the lines for a panel's legend, which runs along its top.
        top = hi + (0.35 if len(lines) > 1 else 0.05) * (hi - lo)
        fig.update_xaxes(range=[0.0, duration], row=r, col=2)
        fig.update_yaxes(
            range=[lo - 0.05 * (hi - lo), top],
            title={"text": ylabel, "font": {"size": 11}, "standoff": 2},
            row=r,
            col=2,
        )
    return ranges


def add_time_lines(fig: Any, ranges: list[tuple[float, float]], t0: float) -> list[int]:
    """Add a dotted line at time ``t0`` across each panel's y range; return their trace indices."""
    import plotly.graph_objects as go

    n_static = len(fig.data)
    for r, (lo, hi) in enumerate(ranges, start=1):
        fig.add_trace(
            go.Scatter(
                x=[t0, t0],
                y=[lo, hi],
                mode="lines",
                line={"color": palette.TARGET, "width": 1.5, "dash": "dot"},
                hoverinfo="skip",
                showlegend=False,
            ),
            row=r,
            col=2,
        )
    return list(range(n_static, n_static + len(ranges)))
