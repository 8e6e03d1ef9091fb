"""The controls of the page: play and pause, the switch of the beacons' weight, the time slider.

:func:`controls` returns them as layout entries (``updatemenus``,
``sliders``); :func:`panel_legends` places a legend along the top of each
time-series panel.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from eventswarm.config import palette
from eventswarm.view.frames import TRACE_INDEX

__all__ = ["controls", "panel_legends"]

_PLAY = {
    "frame": {"duration": 120, "redraw": False},
    "fromcurrent": True,
    "transition": {"duration": 0},
    "mode": "immediate",
}
_PAUSE = {"frame": {"duration": 0, "redraw": False}, "mode": "immediate"}
_STEP = {
    "frame": {"duration": 0, "redraw": False},
    "mode": "immediate",
    "transition": {"duration": 0},
}


def panel_legends(fig: Any, rows: int) -> dict[str, dict[str, Any]]:
    """Return the legends ``legend2`` … of the time-series panels, each along its panel's top."""
    return {
        f"legend{r + 1}": {
            "orientation": "h",
            "x": fig.layout[f"xaxis{r + 1}"].domain[0],
            "xanchor": "left",
            "y": fig.layout[f"yaxis{r + 1}"].domain[1],
            "yanchor": "top",
            "font": {"size": 10},
            "bgcolor": "rgba(255,255,255,0.7)",
        }
        for r in range(1, rows + 1)
    }


def controls(keep: np.ndarray, times: np.ndarray) -> dict[str, list[dict[str, Any]]]:
    """Return the page's buttons and slider, the slider at the last of the frames ``keep``.

    ``times`` are the times of every snapshot; the slider has one step per frame kept.
    """
    return {"updatemenus": [_play_pause(), _weight_switch()], "sliders": [_slider(keep, times)]}


def _play_pause() -> dict[str, Any]:
    return {
        "type": "buttons",
        "direction": "left",
        "x": 0.0,
        "y": -0.135,
        "xanchor": "left",
        "yanchor": "top",
        "pad": {"t": 0, "r": 10},
        "showactive": False,
        "buttons": [
            {"label": "▶ play", "method": "animate", "args": [None, _PLAY]},
            {"label": "❚❚ pause", "method": "animate", "args": [[None], _PAUSE]},
        ],
    }


def _weight_switch() -> dict[str, Any]:
    i_w1, i_w2 = TRACE_INDEX["beacons_w1"], TRACE_INDEX["beacons_w2"]
    return {
        # In the row of play and pause, right of the slider, far from the arena:
        # a robot's hover label, drawn over every button, reaches beyond the arena.
        "type": "buttons",
        "direction": "left",
        "x": 0.655,
        "y": -0.135,
        "xanchor": "left",
        "yanchor": "top",
        "pad": {"t": 0, "r": 10},
        "active": 0,
        "buttons": [
            {
                "label": "beacons by ω<sup>F₁</sup>",
                "method": "restyle",
                "args": [
                    {
                        "visible": [True, False],
                        "marker.opacity": [1.0, 1.0],
                        "marker.showscale": [True, True],
                        "showlegend": [True, False],
                    },
                    [i_w1, i_w2],
                ],
            },
            {
                "label": "beacons by ω<sup>F₂</sup>",
                "method": "restyle",
                "args": [
                    {
                        "visible": [True, True],
                        "marker.opacity": [0.0, 1.0],
                        "marker.showscale": [False, True],
                        # The legend shows the beacons seen, not the transparent ones.
                        "showlegend": [False, True],
                    },
                    [i_w1, i_w2],
                ],
            },
        ],
    }


def _slider(keep: np.ndarray, times: np.ndarray) -> dict[str, Any]:
    return {
        "active": len(keep) - 1,
        "x": 0.12,
        "len": 0.52,
        "y": -0.1,
        "yanchor": "top",
        "pad": {"t": 0},
        "currentvalue": {
            "prefix": "t = ",
            "suffix": " s",
            "font": {"size": 14, "color": palette.TEXT},
        },
        # One step per frame: their labels would overlap, so only the
        # current one is shown, above the slider.
        "font": {"color": "rgba(0,0,0,0)", "size": 1},
        "ticklen": 0,
        "minorticklen": 0,
        "steps": [
            {
                "label": f"{float(times[k]):g}",
                "method": "animate",
                "args": [[str(k)], _STEP],
            }
            for k in keep.tolist()
        ],
    }
