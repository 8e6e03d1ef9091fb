"""The animation of a run (``eventswarm/figures/animation.py``): one frame per snapshot, mp4 through ffmpeg, a huge dpi refused."""

from __future__ import annotations

import os

from helpers import cli
from PIL import Image


def test_animation_has_one_frame_per_snapshot(capsys, obstacle_run, tmp_path):
    gif = tmp_path / "a.gif"
    code, out, err = cli(capsys, "animate", obstacle_run, "--out", gif, "--edges", "--no-progress")
    assert code == 0, err
    with Image.open(gif) as im:
        assert im.n_frames == 13  # snapshots at 0, 2, …, 24 s
        assert im.size[0] > 300


def test_mp4_streams_every_frame_to_ffmpeg(capsys, obstacle_run, tmp_path, monkeypatch):
    # A stand-in ffmpeg on PATH that keeps its arguments and the raw frames it is sent.
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    fake = bin_dir / "ffmpeg"
    fake.write_text(
        "#!/bin/sh\n"
        f'echo "$@" > {tmp_path}/args\n'
        f"cat > {tmp_path}/frames\n"
        'for last; do :; done; touch "$last"\n'
    )
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", f"{bin_dir}:{os.environ['PATH']}")
    mp4 = tmp_path / "a.mp4"
    code, _, err = cli(capsys, "animate", obstacle_run, "--out", mp4, "--no-progress")
    assert code == 0, err
    args = (tmp_path / "args").read_text().split()
    width, height = map(int, args[args.index("-s") + 1].split("x"))
    assert args[-1] == str(mp4) and mp4.exists()
    assert (tmp_path / "frames").stat().st_size == 13 * width * height * 3
    # The same frames as the GIF's, so the same size.
    gif = tmp_path / "a.gif"
    assert cli(capsys, "animate", obstacle_run, "--out", gif, "--no-progress")[0] == 0
    with Image.open(gif) as im:
        assert im.size == (width, height)


def _one_line_error(code: int, err: str) -> str:
    """Assert the CLI ended with exit 2 and one ``eventswarm: error:`` line; return it."""
    assert code == 2, err
    assert err.startswith("eventswarm: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    return err


def test_animate_with_a_huge_dpi_is_one_line(capsys, obstacle_run, tmp_path):
    gif = tmp_path / "a.gif"
    err = _one_line_error(*cli(capsys, "animate", obstacle_run, "--out", gif, "--dpi", 100000)[::2])
    assert "--dpi" in err and not gif.exists()
