"""Animations of a run from its snapshots (``eventswarm animate``).

One frame per snapshot: robots coloured by role as in ``final.png`` (beacons
black and sized by ω^{F₁} + ω^{F₂}, foragers F₁ blue and F₂ orange), the
guide vectors u^{F₁} (green) and u^{F₂} (red), optionally the edges of the
beacon graph, and a clock. The figure is drawn once; each frame only updates
the moving artists and redraws them over the saved background (blitting),
so a frame costs a few milliseconds.
"""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Callable
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from PIL import Image

from eventswarm.config import legend, palette
from eventswarm.figures.state import (
    BEACON_LABEL,
    add_guide_key,
    draw_arena,
    run_title,
)
from eventswarm.graph.build import range_pairs
from eventswarm.model.states import BEACON, F1, F2
from eventswarm.rundir.files import RunResult

__all__ = ["animate_run"]

_COLOURS: dict[int, tuple[float, float, float, float]] = {
    BEACON: to_rgba(palette.BEACON),
    F1: to_rgba(palette.FORAGER_F1),
    F2: to_rgba(palette.FORAGER_F2),
}
_HIDDEN = (0.0, 0.0, 0.0, 0.0)


class _Frames:
    """The artists of one animation, updated in place for each snapshot."""

    def __init__(self, run: RunResult, edges: bool, reach: float, dpi: float) -> None:
        sc = run.scenario
        snaps = run.snapshots
        self.snaps = snaps
        self.radius = reach * float(sc.radio.range)
        self.edges = edges
        a = sc.arena
        self.fig = Figure(figsize=(6.0, 6.0 * a.height / a.width + 0.4), dpi=dpi)
        self.canvas = FigureCanvasAgg(self.fig)
        ax = self.fig.add_subplot()
        self.ax = ax
        draw_arena(ax, sc)
        ax.set_title(run_title(sc, run.seed, width=48), loc="left", fontsize="medium")
        # The legend is drawn once, with the arena, into the background of every frame.
        ax.scatter([], [], s=30, c=palette.BEACON, label=BEACON_LABEL)
        add_guide_key(ax)
        for code, name in ((F1, legend.FORAGER_F1), (F2, legend.FORAGER_F2)):
            ax.scatter([], [], s=14, color=_COLOURS[code], label=name.tex)
        if edges:
            ax.plot([], [], color=palette.EDGE_FAINT, lw=0.7, label=legend.edges(reach).tex)
        ax.legend(
            loc="upper center",
            bbox_to_anchor=(0.5, -0.12),
            ncol=3,
            fontsize=7,
            frameon=False,
        )
        self.fig.tight_layout()
        n = snaps["state"].shape[1]
        zero = np.zeros(n)
        beacon = snaps["state"] == BEACON
        # Sizes and arrow lengths on one scale for the whole run, so that
        # growth shows as growth.
        w = snaps["weights"].sum(axis=-1)
        self.w_top = float(w[beacon].max()) if beacon.any() and w[beacon].max() > 0 else 1.0
        g = np.hypot(snaps["guides"][..., 0], snaps["guides"][..., 1])
        g_top = float(g[beacon].max()) if beacon.any() and g[beacon].max() > 0 else 1.0
        self.u_scale = 0.15 / g_top
        self.links = LineCollection(
            [], colors=palette.EDGE_FAINT, linewidths=0.7, zorder=1, animated=True
        )
        ax.add_collection(self.links)
        # Guide vectors as segments from each beacon: a quiver would build an
        # arrow for every robot in every frame, and costs several times more.
        self.guides = [
            LineCollection([], colors=c, linewidths=1.0, zorder=2, animated=True)
            for c in (palette.GUIDE_F1, palette.GUIDE_F2)
        ]
        for lines in self.guides:
            ax.add_collection(lines)
        self.dots = ax.scatter(zero, zero, s=zero, zorder=3, animated=True)
        self.clock = ax.text(
            1.0,
            1.01,
            "",
            transform=ax.transAxes,
            ha="right",
            va="bottom",
            fontsize=9,
            animated=True,
        )
        self.canvas.draw()
        self.background = self.canvas.copy_from_bbox(self.fig.bbox)

    def draw(self, k: int) -> np.ndarray:
        """Draw snapshot ``k`` and return the frame as an RGB array."""
        snaps = self.snaps
        pos, state = snaps["pos"][k], snaps["state"][k]
        beacon = state == BEACON
        colours = [_COLOURS.get(int(s), _HIDDEN) for s in state.tolist()]
        sizes = np.where(state >= 0, 14.0, 0.0)
        sizes[beacon] = 4.0 + 60.0 * snaps["weights"][k][beacon].sum(axis=1) / self.w_top
        self.dots.set_offsets(pos)
        self.dots.set_facecolor(colours)
        self.dots.set_edgecolor(colours)
        self.dots.set_sizes(sizes)
        at = pos[beacon]
        for s, lines in enumerate(self.guides):
            tip = at + snaps["guides"][k][beacon, s, :] * self.u_scale
            lines.set_segments(list(np.stack((at, tip), axis=1)))
        if self.edges:
            ids = np.flatnonzero(beacon)
            pairs = ids[range_pairs(pos[ids], self.radius)]
            self.links.set_segments(list(np.stack((pos[pairs[:, 0]], pos[pairs[:, 1]]), axis=1)))
        self.clock.set_text(f"t = {float(snaps['t'][k]):6.1f} s   beacons {int(beacon.sum())}")
        self.canvas.restore_region(self.background)
        for artist in (self.links, *self.guides, self.dots, self.clock):
            self.ax.draw_artist(artist)
        self.canvas.blit(self.fig.bbox)
        return np.asarray(self.canvas.buffer_rgba())[..., :3].copy()


def animate_run(
    run: RunResult,
    out: str | Path,
    edges: bool = False,
    fps: float = 8.0,
    reach: float = 1.0,
    dpi: float = 80.0,
    progress: Callable[[int], None] | None = None,
) -> Path:
    """Write an animation of a run, one frame per snapshot.

    Parameters
    ----------
    run : RunResult
        A run with snapshots.
    out : str or Path
        ``.gif`` (Pillow) or ``.mp4`` (needs ``ffmpeg`` on PATH).
    edges : bool
        Draw the beacon graph's edges (beacons within ``reach``·δ).
    fps : float
        Frames per second.
    reach : float
        Edge length in multiples of the range δ.
    dpi : float
        Resolution: the figure is 6 inches wide.
    progress : callable, optional
        Called with the number of frames done after each frame.

    Returns
    -------
    Path

    Raises
    ------
    ValueError
        For another suffix, or ``.mp4`` without ffmpeg.
    """
    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"{out}: animations are .gif or .mp4, not {suffix or '(no suffix)'!r}")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise ValueError(f"{out}: writing MP4 needs ffmpeg on PATH; write a .gif instead")
    frames = _Frames(run, edges, reach, dpi)
    count = len(run.snapshots["t"])
    if suffix == ".gif":
        _write_gif(frames, count, out, fps, progress)
    else:
        _write_mp4(frames, count, out, fps, progress)
    return out


def _palette(frames: _Frames, count: int) -> Image.Image:
    # One palette for every frame, from the last and a middle frame (by then
    # every role and arrow colour is on screen): quantising to a given
    # palette is much faster than finding one per frame.
    sample = np.vstack([frames.draw(k) for k in sorted({count // 2, count - 1})])
    return Image.fromarray(sample).quantize(colors=128, method=Image.Quantize.MEDIANCUT)


def _write_gif(
    frames: _Frames, count: int, out: Path, fps: float, progress: Callable[[int], None] | None
) -> None:
    palette = _palette(frames, count)
    images: list[Image.Image] = []
    for k in range(count):
        images.append(
            Image.fromarray(frames.draw(k)).quantize(palette=palette, dither=Image.Dither.NONE)
        )
        if progress is not None:
            progress(k + 1)
    images[0].save(
        out, save_all=True, append_images=images[1:], duration=round(1000.0 / fps), loop=0
    )


def _write_mp4(
    frames: _Frames, count: int, out: Path, fps: float, progress: Callable[[int], None] | None
) -> None:
    first = frames.draw(0)
    height, width = first.shape[:2]
    # Raw RGB frames on ffmpeg's standard input; H.264 wants even sizes.
    cmd = [
        "ffmpeg",
        "-loglevel",
        "error",
        "-y",
        "-f",
        "rawvideo",
        "-pix_fmt",
        "rgb24",
        "-s",
        f"{width}x{height}",
        "-r",
        f"{fps:g}",
        "-i",
        "-",
        "-vf",
        "pad=ceil(iw/2)*2:ceil(ih/2)*2",
        "-pix_fmt",
        "yuv420p",
        str(out),
    ]
    with subprocess.Popen(cmd, stdin=subprocess.PIPE) as proc:
        assert proc.stdin is not None
        for k in range(count):
            proc.stdin.write((first if k == 0 else frames.draw(k)).tobytes())
            if progress is not None:
                progress(k + 1)
        proc.stdin.close()
        if proc.wait() != 0:
            raise ValueError(f"{out}: ffmpeg failed with status {proc.returncode}")
