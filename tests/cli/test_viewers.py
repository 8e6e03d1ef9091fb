"""``eventswarm graph`` and ``eventswarm animate`` (``eventswarm/cli/viewers.py``): outputs, files, and one-line errors."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import networkx as nx
import pytest
from helpers import OPEN, ROOT, cli

from eventswarm.cli import main
from eventswarm.graph.build import GRAPH_KEYS
from eventswarm.rundir.manifest import read_identity, write_manifest


def test_graph_json_has_the_documented_keys(capsys, obstacle_run):
    code, out, err = cli(capsys, "graph", obstacle_run, "--json", "--at", "13")
    assert code == 0, err
    m = json.loads(out)
    assert tuple(m) == GRAPH_KEYS
    assert m["t"] == 13.0 and m["snapshot_t"] == 12.0
    code, out, _ = cli(capsys, "graph", obstacle_run)
    assert code == 0 and "beacons" in out and "encoded path" in out and "t = 24 s" in out


def test_every_graph_key_is_documented():
    text = (ROOT / "docs" / "outputs.md").read_text(encoding="utf-8")
    for key in GRAPH_KEYS:
        assert f"`{key}`" in text, key


def test_graph_export_and_picture(capsys, obstacle_run, tmp_path):
    gml, png = tmp_path / "g.graphml", tmp_path / "g.png"
    code, out, err = cli(
        capsys, "graph", obstacle_run, "--reach", "2", "--json", "--export", gml, "--picture", png
    )
    assert code == 0, err
    g = nx.read_graphml(gml, node_type=int)
    assert g.number_of_nodes() == json.loads(out)["beacons"]
    assert g.number_of_edges() == json.loads(out)["edges"]
    assert png.stat().st_size > 10_000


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
def test_bad_input_is_one_line_and_exit_2(capsys, obstacle_run, tmp_path, args, needle):
    nosnap = tmp_path / "nosnap"
    shutil.copytree(obstacle_run, nosnap)
    (nosnap / "snapshots.npz").unlink()
    norecord = tmp_path / "norecord"
    shutil.copytree(obstacle_run, norecord)
    (norecord / "beacons.parquet").unlink()
    # As a sweep without --snapshots, and a run of an older version, write them: the
    # manifest lists the files there are (the manifest is checked first).
    write_manifest(nosnap, read_identity(obstacle_run))
    write_manifest(norecord, read_identity(obstacle_run))
    subs = {
        "{run}": str(obstacle_run),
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


def _one_line_error(code: int, err: str) -> str:
    """Assert the CLI ended with exit 2 and one ``eventswarm: error:`` line; return it."""
    assert code == 2, err
    assert err.startswith("eventswarm: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    return err


@pytest.fixture(scope="module")
def sweep_dir(tmp_path_factory) -> Path:
    """A sweep of 4 short random-walk runs of paper-open: N = 8 and 12, seeds 0 and 2.

    In 30 s, seed 0 of N = 8 makes no round trip: its navigation delay is null,
    so the point N = 8 is the mean of 1 run and N = 12 of 2 (checked where used).
    """
    out = tmp_path_factory.mktemp("viewers") / "sweep"
    argv = ["sweep", OPEN, "--set", "run.duration=30", "--grid", "swarm.n=8,12"]
    argv += ["--grid", "policy=random-walk", "--seeds", "0,2", "--out", str(out)]
    with pytest.raises(SystemExit) as exc:
        main([*argv, "--workers", "1", "--no-progress"])
    assert exc.value.code == 0
    return out


def test_graph_of_a_sweep_run_without_snapshots_points_to_the_option(capsys, sweep_dir):
    run = next(p for p in (sweep_dir / "runs").iterdir() if not p.name.startswith("."))
    assert not (run / "snapshots.npz").exists()
    for command in ("graph", "view"):
        err = _one_line_error(*cli(capsys, command, run)[::2])
        assert "eventswarm sweep --snapshots" in err
