"""``eventswarm graph`` and ``eventswarm animate``: outputs, files, and one-line errors."""

from __future__ import annotations

import json
import os
import shutil

import networkx as nx
import pytest
from helpers import ROOT, cli, scenario
from PIL import Image

from eventswarm.graph.build import GRAPH_KEYS
from eventswarm.run import simulate, write_run
from eventswarm.rundir import read_identity, write_manifest


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    sc = scenario("paper-obstacle", "swarm.n=30", "run.duration=24.0", "run.snapshot_every=2.0")
    out = tmp_path_factory.mktemp("cli") / "r"
    write_run(simulate(sc, 1), out, picture=False)
    return out


def test_graph_json_has_the_documented_keys(capsys, run_dir):
    code, out, err = cli(capsys, "graph", run_dir, "--json", "--at", "13")
    assert code == 0, err
    m = json.loads(out)
    assert tuple(m) == GRAPH_KEYS
    assert m["t"] == 13.0 and m["snapshot_t"] == 12.0
    code, out, _ = cli(capsys, "graph", run_dir)
    assert code == 0 and "beacons" in out and "encoded path" in out and "t = 24 s" in out


def test_every_graph_key_is_documented():
    text = (ROOT / "docs" / "outputs.md").read_text(encoding="utf-8")
    for key in GRAPH_KEYS:
        assert f"`{key}`" in text, key


def test_graph_export_and_picture(capsys, run_dir, tmp_path):
    gml, png = tmp_path / "g.graphml", tmp_path / "g.png"
    code, out, err = cli(
        capsys, "graph", run_dir, "--reach", "2", "--json", "--export", gml, "--picture", png
    )
    assert code == 0, err
    g = nx.read_graphml(gml, node_type=int)
    assert g.number_of_nodes() == json.loads(out)["beacons"]
    assert g.number_of_edges() == json.loads(out)["edges"]
    assert png.stat().st_size > 10_000


def test_animation_has_one_frame_per_snapshot(capsys, run_dir, tmp_path):
    gif = tmp_path / "a.gif"
    code, out, err = cli(capsys, "animate", run_dir, "--out", gif, "--edges", "--no-progress")
    assert code == 0, err
    with Image.open(gif) as im:
        assert im.n_frames == 13  # snapshots at 0, 2, …, 24 s
        assert im.size[0] > 300


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["graph", "{tmp}"], "not a run directory"),
        (["graph", "{tmp}/nowhere"], "not a run directory"),
        (["graph", "{run}", "--at", "25"], "outside the run"),
        (["graph", "{run}", "--at", "-1"], "outside the run"),
        (["graph", "{run}", "--export", "{tmp}/g.txt"], "suffix"),
        (["graph", "{nosnap}"], "no snapshots"),
        (["graph", "{norecord}"], "no beacon record"),
        (["animate", "{nosnap}", "--out", "{tmp}/a.gif"], "no snapshots"),
        (["animate", "{run}", "--out", "{tmp}/a.avi"], ".gif"),
        (["animate", "{tmp}", "--out", "{tmp}/a.gif"], "not a run directory"),
        (["animate", "{run}"], "--out"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, run_dir, tmp_path, args, needle):
    nosnap = tmp_path / "nosnap"
    shutil.copytree(run_dir, nosnap)
    (nosnap / "snapshots.npz").unlink()
    norecord = tmp_path / "norecord"
    shutil.copytree(run_dir, norecord)
    (norecord / "beacons.parquet").unlink()
    # As a sweep without --snapshots, and a run of an older version, write them: the
    # manifest lists the files there are (the manifest is checked first).
    write_manifest(nosnap, read_identity(run_dir))
    write_manifest(norecord, read_identity(run_dir))
    subs = {
        "{run}": str(run_dir),
        "{tmp}": str(tmp_path),
        "{nosnap}": str(nosnap),
        "{norecord}": str(norecord),
    }
    for k, v in subs.items():
        args = [a.replace(k, v) for a in args]
    code, _, err = cli(capsys, *args)
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith("eventswarm: error: "), err
    assert needle in err


def test_mp4_streams_every_frame_to_ffmpeg(capsys, run_dir, tmp_path, monkeypatch):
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
    code, _, err = cli(capsys, "animate", run_dir, "--out", mp4, "--no-progress")
    assert code == 0, err
    args = (tmp_path / "args").read_text().split()
    width, height = map(int, args[args.index("-s") + 1].split("x"))
    assert args[-1] == str(mp4) and mp4.exists()
    assert (tmp_path / "frames").stat().st_size == 13 * width * height * 3
    # The same frames as the GIF's, so the same size.
    gif = tmp_path / "a.gif"
    assert cli(capsys, "animate", run_dir, "--out", gif, "--no-progress")[0] == 0
    with Image.open(gif) as im:
        assert im.size == (width, height)
