"""``eventswarm view`` (``eventswarm/view/command.py``): one self-contained page, handed to the browser, one-line errors."""

from __future__ import annotations

import re
import shutil

import pytest
from helpers import cli

from eventswarm.rundir.manifest import read_identity, write_manifest


def test_cli_writes_one_self_contained_page(capsys, dense_obstacle_run, tmp_path):
    out = tmp_path / "v.html"
    code, stdout, err = cli(capsys, "view", dense_obstacle_run, "--out", out)
    assert code == 0, err
    assert stdout.startswith(f"wrote {out} (81 frames of the run's 81 snapshots, one every 1 s;")
    html = out.read_text(encoding="utf-8")
    # Every script is inline: nothing is fetched when the page opens.
    assert re.search(r"<script[^>]*\bsrc=", html) is None
    assert re.search(r"<link[^>]*\bhref=", html) is None
    assert "Plotly.newPlot" in html and len(html) > 3_000_000  # plotly.js is embedded
    code, stdout, _ = cli(capsys, "view", dense_obstacle_run)
    assert code == 0 and (dense_obstacle_run / "view.html").is_file()


@pytest.mark.parametrize("found", [True, False])
def test_open_hands_the_page_to_the_web_browser(
    capsys, dense_obstacle_run, tmp_path, monkeypatch, found
):
    opened: list[str] = []
    monkeypatch.setattr(
        "eventswarm.view.command.webbrowser.open", lambda uri: opened.append(uri) or found
    )
    out = tmp_path / "v.html"
    code, _, err = cli(capsys, "view", dense_obstacle_run, "--out", out, "--open")
    assert code == 0 and opened == [out.resolve().as_uri()]
    assert ("no web browser found" in err) is not found


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["view", "{tmp}"], "not a run directory"),
        (["view", "{tmp}/nowhere"], "not a run directory"),
        (["view", "{nosnap}"], "sweep --snapshots"),
        (["view", "{nosnap}"], "run.snapshot_every"),
        (["view", "{norecord}"], "no beacon record"),
        (["view", "{run}", "--out", "{tmp}/v.png"], ".html"),
        (["view", "{run}", "--out", "{tmp}/no/such/dir/v.html"], "does not exist"),
        (["view", "{run}", "--max-frames", "1"], "--max-frames"),
        (["view", "{run}", "--reach", "0"], "--reach"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, dense_obstacle_run, tmp_path, args, needle):
    nosnap = tmp_path / "nosnap"
    shutil.copytree(dense_obstacle_run, nosnap)
    (nosnap / "snapshots.npz").unlink()
    norecord = tmp_path / "norecord"
    shutil.copytree(dense_obstacle_run, norecord)
    (norecord / "beacons.parquet").unlink()
    # As a sweep without --snapshots, and a run of an older version, write them: the
    # manifest lists the files there are (the manifest is checked first).
    write_manifest(nosnap, read_identity(dense_obstacle_run))
    write_manifest(norecord, read_identity(dense_obstacle_run))
    subs = {
        "{run}": dense_obstacle_run,
        "{tmp}": tmp_path,
        "{nosnap}": nosnap,
        "{norecord}": norecord,
    }
    for k, v in subs.items():
        args = [a.replace(k, str(v)) for a in args]
    code, _, err = cli(capsys, *args)
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith("eventswarm: error: "), err
    assert needle in err
