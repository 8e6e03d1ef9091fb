"""The beacon record, the beacon graph and its analyses on hand-built graphs with known answers, and
run directories that are damaged, foreign or truncated, read in one line (``eventswarm/graph/build.py``)."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import networkx as nx
import numpy as np
import pandas as pd
import pytest
from helpers import OPEN, cli, scenario

from eventswarm.api import simulate, write_run
from eventswarm.cli import main
from eventswarm.graph import measures as ga
from eventswarm.graph.build import (
    GRAPH_KEYS,
    beacon_graph,
    beacons_at,
    graph_history,
    summary,
)
from eventswarm.graph.export import write_graph
from eventswarm.model.states import BEACON
from eventswarm.rundir.files import load_run
from eventswarm.space.arena import Arena
from eventswarm.swarm.env import SwarmEnv

DELTA = 0.4


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    sc = scenario("paper-obstacle", "swarm.n=40", "run.duration=60.0")
    out = tmp_path_factory.mktemp("run") / "r"
    write_run(simulate(sc, 2), out, picture=False)
    return out


def _open_arena(obstacle: bool = False) -> Arena:
    return Arena.from_scenario(scenario("paper-obstacle" if obstacle else "paper-open"))


def _graph(beacons, edges=(), **attrs) -> nx.Graph:
    """Beacons as (id, x, y, w1, w2, u1, u2), with the regions of paper-open."""
    g = nx.Graph(range=DELTA, v0=0.25, tau=1.0, w_min=1e-6, **attrs)
    for i, x, y, w1, w2, u1, u2 in beacons:
        dn, dt = math.hypot(x - 0.45, y - 1.25), math.hypot(x - 2.55, y - 1.25)
        g.add_node(
            i,
            x=x,
            y=y,
            w1=w1,
            w2=w2,
            u1x=u1[0],
            u1y=u1[1],
            u2x=u2[0],
            u2y=u2[1],
            covers_nest=dn <= 0.3 + DELTA,
            covers_target=dt <= 0.3 + DELTA,
        )
    g.add_edges_from(edges)
    return g


# -- the record --------------------------------------------------------------------------


@pytest.mark.parametrize(("seed", "stops"), [(0, (7.3, 14.9)), (5, (3.05, 21.7))])
def test_beacon_set_rebuilt_between_snapshots_is_the_simulators(seed, stops):
    sc = scenario("paper-obstacle", "swarm.n=40", "run.duration=60.0")
    world = SwarmEnv(sc, seed)
    unseen = 0
    for t in stops:
        world.run(until=t)
        assert t % sc.run.snapshot_every != 0.0
        rebuilt = beacons_at(world.recorder.beacons(), t)
        truth = np.flatnonzero(world.states() == BEACON)
        assert rebuilt.index.tolist() == truth.tolist()
        np.testing.assert_array_equal(rebuilt[["x", "y"]].to_numpy(), world.motion.pos[truth])
        unseen += len(truth) - np.count_nonzero(world.recorder.snapshots[-1]["state"] == BEACON)
    # Some beacons were created between the last snapshot and a stop: the
    # snapshots alone would not know them.
    assert unseen > 0


def test_record_replays_moves_and_removals():
    import pandas as pd

    rec = pd.DataFrame(
        {
            "t": [0.0, 1.0, 2.0, 3.0, 4.0],
            "robot": [0, 3, 0, 3, 5],
            "kind": pd.Categorical(["created", "created", "moved", "retired", "created"]),
            "x": [0.1, 0.2, 0.5, 0.2, 0.9],
            "y": [0.1, 0.2, 0.6, 0.2, 0.9],
        }
    )
    at = beacons_at(rec, 2.5)
    assert at.index.tolist() == [0, 3]
    assert (at.loc[0, "x"], at.loc[0, "y"], at.loc[0, "created"]) == (0.5, 0.6, 0.0)
    assert beacons_at(rec, 4.0).index.tolist() == [0, 5]
    assert beacons_at(rec, 0.5).index.tolist() == [0]


def _crosses_obstacle(sc, p, q) -> bool:
    """Whether the segment p–q runs through the inside of an obstacle (shapely's overlay)."""
    from shapely.geometry import LineString, Polygon

    line = LineString([p, q])
    return any(line.intersection(Polygon(o.polygon)).length > 1e-12 for o in sc.arena.obstacles)


def test_graph_of_a_run_has_the_snapshot_beacons_and_edges_within_reach(run_dir):
    run = load_run(run_dir)
    snaps = run.snapshots
    blocked_seen = 0
    for reach in (1.0, 2.0):
        g = beacon_graph(run, 40.0, reach)
        marked = beacon_graph(run, 40.0, reach, blocked=True)
        k = int(np.flatnonzero(snaps["t"] == 40.0)[0])
        ids = np.flatnonzero(snaps["state"][k] == BEACON)
        assert sorted(g.nodes) == ids.tolist()
        pos = snaps["pos"][k]
        for a in ids:
            assert g.nodes[a]["w1"] == snaps["weights"][k, a, 0]
            assert g.nodes[a]["u2y"] == snaps["guides"][k, a, 1, 1]
            for b in ids:
                if a < b:
                    near = np.hypot(*(pos[a] - pos[b])) <= reach * DELTA
                    through = _crosses_obstacle(run.scenario, pos[a], pos[b])
                    blocked_seen += near and through
                    # Within range and clear of the obstacle: an edge robots can travel.
                    assert g.has_edge(a, b) == (near and not through)
                    assert marked.has_edge(a, b) == near
                    if near:
                        assert marked.edges[a, b]["kind"] == ("blocked" if through else "clear")
        assert g.graph["blocked_edges"] == marked.number_of_edges() - g.number_of_edges()
    # The run has pairs in range across the obstacle, so the test has something to leave out.
    assert blocked_seen > 0
    history = graph_history(run)
    assert [h.graph["t"] for h in history] == snaps["t"].tolist()
    assert [h.number_of_nodes() for h in history] == np.count_nonzero(
        snaps["state"] == BEACON, axis=1
    ).tolist()


# -- gradient ------------------------------------------------------------------------------


def test_hop_distances_from_every_source_at_once():
    g = _graph(
        [(i, x, 1.25, 0, 0, (0, 0), (0, 0)) for i, x in enumerate([0.45, 1.2, 1.5, 1.8, 2.55])]
        + [(9, 1.5, 2.4, 0, 0, (0, 0), (0, 0))],
        edges=[(0, 1), (1, 2), (2, 3), (3, 4)],
    )
    assert ga.hop_distances(g, "nest") == {0: 0, 1: 1, 2: 2, 3: 3, 4: 4}
    assert ga.hop_distances(g, "target") == {4: 0, 3: 1, 2: 2, 1: 3, 0: 4}
    g.add_edge(1, 9)
    g.nodes[9]["covers_nest"] = True
    assert ga.hop_distances(g, "nest") == {0: 0, 9: 0, 1: 1, 2: 2, 3: 3, 4: 4}


def test_measures_do_not_follow_edges_through_obstacles():
    # A chain 𝒮 – 1 – 2 – 3 – 𝒯, and a blocked shortcut 0 – 3 that would make 3 one hop from 𝒮.
    xs = [0.45, 1.2, 1.5, 1.8, 2.55]
    g = _graph(
        [(i, x, 1.25, [4.0, 3.0, 2.0, 1.5, 1.0][i], 0, (0, 0), (0, 0)) for i, x in enumerate(xs)],
        edges=[(0, 1), (1, 2), (2, 3), (3, 4)],
        t=0.0,
    )
    g.add_edge(0, 3, kind="blocked")
    assert ga.hop_distances(g, "nest") == {0: 0, 1: 1, 2: 2, 3: 3, 4: 4}
    # ω^{F₁} = 4, 3, 2, 4.5, 1: it falls along three of the four clear edges
    # (not 2 → 3); the blocked edge 0 – 3, where it rises, is not counted (3/5 if it were).
    g.nodes[3]["w1"] = 4.5
    assert ga.falling_share(g, "nest") == pytest.approx(3 / 4)
    assert ga.evolution([g], _open_arena())["edges"].tolist() == [4]


def test_spearman_and_falling_share_have_the_known_sign():
    xs = [0.45, 1.2, 1.5, 1.8, 2.55]
    falling = [4.0, 3.0, 2.0, 1.5, 1.0]
    g = _graph(
        [(i, x, 1.25, falling[i], falling[::-1][i], (0, 0), (0, 0)) for i, x in enumerate(xs)],
        edges=[(0, 1), (1, 2), (2, 3), (3, 4)],
    )
    grad = ga.gradient(g)
    assert grad["spearman_f1"] == pytest.approx(-1.0) and grad["spearman_f2"] == pytest.approx(-1.0)
    assert grad["falling_share_f1"] == 1.0 and grad["falling_share_f2"] == 1.0
    # ω^{F₁} rising away from 𝒮: a positive correlation; one edge of three falls.
    for i, w in enumerate([1.0, 3.0, 2.0, 5.0, 6.0]):
        g.nodes[i]["w1"] = w
    assert ga.spearman_gradient(g, "nest") == pytest.approx(0.9)
    assert ga.falling_share(g, "nest") == pytest.approx(1 / 4)
    # Undefined without enough connected beacons.
    assert math.isnan(ga.spearman_gradient(_graph([(0, 0.45, 1.25, 1, 1, (0, 0), (0, 0))]), "nest"))


# -- the encoded path -------------------------------------------------------------------


def _corridor(xs, u2=(1.0, 0.0), u1=(-1.0, 0.0), w=1.0):
    return _graph([(i, x, 1.25, w, w, u1, u2) for i, x in enumerate(xs)])


def test_straight_corridor_arrives_along_the_shortest_path():
    arena = _open_arena()
    g = _corridor(np.arange(0.45, 2.6, 0.35))
    path = ga.encoded_path(g, arena, "nest")
    assert path.reached and path.end == "reached"
    # From the nest boundary x = 0.75 to the target boundary x = 2.25.
    assert path.length == pytest.approx(1.5, abs=1e-9)
    assert path.length_ratio == pytest.approx(1.0, abs=1e-9)
    np.testing.assert_allclose(np.diff(path.points[:, 0]), 0.25)
    back = ga.encoded_path(g, arena, "target")
    assert back.reached and back.length == pytest.approx(1.5, abs=1e-9)


def test_path_that_turns_is_longer_than_the_shortest():
    arena = _open_arena()
    # Guide vectors pointing 45° up, then 45° down: a detour.
    xs = np.arange(0.45, 2.6, 0.3)
    beacons = [
        (
            i,
            x,
            1.25 + min(x - 0.45, 2.55 - x),
            1.0,
            1.0,
            (0, 0),
            (1.0, 1.0) if x < 1.5 else (1.0, -1.0),
        )
        for i, x in enumerate(xs)
    ]
    path = ga.encoded_path(_graph(beacons), arena, "nest")
    assert path.reached
    # A clear detour, and never longer than the whole walk.
    assert path.length_ratio > 1.2
    assert path.length < 0.25 * (len(path.points) - 1)


def test_dead_end_loop_undefined_step_limit_and_blocked():
    arena = _open_arena()
    dead = ga.encoded_path(_corridor(np.arange(0.45, 1.6, 0.35)), arena, "nest")
    assert not dead.reached and dead.end == "no_beacon" and math.isnan(dead.length)
    loop = _graph(
        [(0, 0.45, 1.25, 1.0, 1.0, (0, 0), (1, 0)), (1, 1.3, 1.25, 1.0, 1.0, (0, 0), (-1, 0))]
    )
    looped = ga.encoded_path(loop, arena, "nest")
    assert looped.end == "loop" and not looped.reached
    np.testing.assert_allclose(looped.points[:, 0], [0.45, 0.7, 0.95, 0.7])
    zero = ga.encoded_path(_corridor(np.arange(0.45, 2.6, 0.35), w=0.0), arena, "nest")
    assert zero.end == "undefined"
    short = ga.encoded_path(_corridor(np.arange(0.45, 2.6, 0.35)), arena, "nest", max_steps=3)
    assert short.end == "step_limit" and len(short.points) == 4
    # Head-on into the central obstacle (its face at x = 1.3): nothing to slide along.
    blocked = ga.encoded_path(
        _corridor(np.arange(0.45, 2.6, 0.35)), _open_arena(obstacle=True), "nest"
    )
    assert blocked.end == "blocked"
    assert blocked.points[-1, 0] <= 1.3


def test_path_slides_along_an_obstacle_and_never_crosses_it():
    arena = _open_arena(obstacle=True)
    # Aimed down-right at the obstacle's face x = 1.3 (y from 0.6 to 1.9), then up to 𝒯 below it.
    aim = [(0.45, 1.25), (0.8, 1.05), (1.1, 0.85), (1.15, 0.55)]
    beacons = [(i, x, y, 1.0, 1.0, (0, 0), (1.0, -0.6)) for i, (x, y) in enumerate(aim)]
    rise = [(1.6, 0.2), (1.95, 0.45), (2.25, 0.8), (2.45, 1.1)]
    beacons += [(10 + i, x, y, 1.0, 1.0, (0, 0), (1.0, 1.0)) for i, (x, y) in enumerate(rise)]
    path = ga.encoded_path(_graph(beacons), arena, "nest")
    assert path.reached, path.end
    steps = np.hypot(*np.diff(path.points, axis=0).T)
    # Steps that met the face kept only their downward part: shorter than v0·τ.
    assert np.any(steps < 0.25 - 1e-9)
    for a, b in zip(path.points[:-1], path.points[1:], strict=True):
        assert arena.segment_free(a, b)
    assert path.length_ratio >= 1.0


# -- convergence ---------------------------------------------------------------------------


def test_settle_time_of_synthetic_series():
    t = np.arange(0.0, 110.0, 10.0)
    settles = np.array([5, 4, 3, 2, 1, 0.5, 0.2, 0.1, 0.1, 0.1])
    assert ga.settle_time(t, settles, 0.6) == 50.0
    # A late spike moves the time after it.
    spiked = settles.copy()
    spiked[7] = 0.9
    assert ga.settle_time(t, spiked, 0.6) == 80.0
    assert ga.settle_time(t, np.array([0.1] * 9 + [0.7]), 0.6) is None
    assert ga.settle_time(t, np.full(10, 0.1), 0.6) == 0.0
    assert ga.settle_time(t[:1], np.empty(0), 0.6) is None


def test_trailing_mean_over_a_window_of_time():
    t = np.arange(10.0, 70.0, 10.0)  # interval ends; the first interval starts at 0
    x = np.array([6.0, 0.0, 3.0, 3.0, 9.0, np.nan])
    # Window 30 s: the intervals ending in (t − 30, t]; undefined before t = 30.
    got = ga.trailing_mean(t, x, 30.0)
    np.testing.assert_allclose(got[:5], [np.nan, np.nan, 3.0, 2.0, 5.0])
    assert np.isnan(got[5])
    np.testing.assert_array_equal(ga.trailing_mean(t, x, 10.0)[:5], x[:5])


def _settling(t, t_settle, wobble=0.0):
    """Three beacons: ω of robot 0 grows to 2 until t_settle, then wobbles by ±wobble."""
    s, n = len(t), 3
    present = np.ones((s, n), dtype=bool)
    weights = np.zeros((s, n, 2))
    weights[:, 0, 0] = 2.0 * np.minimum(t, t_settle) / t_settle
    weights[:, 0, 0] += wobble * (t > t_settle) * (-1.0) ** np.arange(s)
    weights[:, 1, 1] = 1.0
    guides = np.zeros((s, n, 2, 2))
    guides[:, 1, 1] = (0.3, 0.4)  # |u| = 0.5, constant
    return present, weights, guides


def test_convergence_of_weights_that_settle_at_a_known_time():
    t = np.arange(0.0, 410.0, 10.0)
    present, weights, guides = _settling(t, 40.0)
    # Robot 2 becomes a beacon at t = 70 with ω = 2: not a change.
    present[:7, 2] = False
    weights[7:, 2, 0] = 2.0
    conv = ga.convergence(
        t, present, weights, guides, tol_w=0.001, tol_u=0.01, smooth=30.0, hold=200.0
    )
    np.testing.assert_allclose(conv.delta_w[:4], [0.5 / 10 / w for w in (1.0, 1.0, 1.5, 2.0)])
    np.testing.assert_array_equal(conv.delta_w[4:], 0.0)
    np.testing.assert_array_equal(conv.delta_u, 0.0)
    # The 30-s mean of the rates is 0 once its window holds only intervals after
    # t = 40: the interval ending at 70 is the first whose window (40, 70] is all
    # zeros; the one ending at 60 still holds (30, 40], a mean of 0.025 / 3 > 0.001.
    # So the rates are below the tolerance in every interval after t = 60.
    assert conv.time == 60.0 and conv.settled
    # The same weights seen only up to t = 250: settled from 60 s for 190 s < 200 s, so not known.
    upto = t <= 250.0
    short = ga.convergence(
        t[upto], present[upto], weights[upto], guides[upto], 0.001, 0.01, smooth=30.0, hold=200.0
    )
    assert short.time is None and not short.settled
    # Without weights there is nothing to settle: undefined, not converged.
    still = ga.convergence(t, present, np.zeros_like(weights), guides, 0.01, 0.01, 30.0, 200.0)
    assert np.all(np.isnan(still.delta_w)) and still.time is None and not still.settled
    # A guide vector that keeps turning never settles.
    guides[:, 1, 1] = np.column_stack((0.5 * np.cos(t / 5), 0.5 * np.sin(t / 5)))
    assert not ga.convergence(t, present, weights, guides, 0.01, 0.01, 30.0, 200.0).settled


def test_fluctuations_below_the_tolerance_on_average_count_as_settled():
    # After t = 100, ω of robot 0 wobbles by ±0.02 around 2 every 10 s: a
    # relative rate of 0.04 / 10 / 2.02 ≈ 0.00198/s per interval, below 0.0025.
    # One spike of 3× that in a single interval is smoothed away by a 100-s mean.
    t = np.arange(0.0, 1010.0, 10.0)
    present, weights, guides = _settling(t, 100.0, wobble=0.02)
    weights[60, 0, 0] += 0.04
    conv = ga.convergence(t, present, weights, guides, 0.0025, 0.01, smooth=100.0, hold=200.0)
    assert conv.settled
    assert np.nanmax(conv.delta_w[t[1:] > 150]) > 0.0025  # the spike is above, alone
    assert 150.0 <= conv.time <= 220.0
    # Wobbles 50 % larger are above the tolerance on average: never settled.
    present, weights, guides = _settling(t, 100.0, wobble=0.03)
    assert not ga.convergence(t, present, weights, guides, 0.0025, 0.01, 100.0, 200.0).settled


# -- coverage, export, summary -----------------------------------------------------------


def test_coverage_of_discs():
    arena = _open_arena()
    one = _graph([(0, 1.5, 1.25, 0, 0, (0, 0), (0, 0))], t=0.0)
    assert ga.coverage(one, arena) == pytest.approx(math.pi * DELTA**2 / 7.5, rel=2e-3)
    # Two coincident discs cover as much as one; a disc at a corner covers a quarter.
    two = _graph(
        [(0, 1.5, 1.25, 0, 0, (0, 0), (0, 0)), (1, 1.5, 1.25, 0, 0, (0, 0), (0, 0))], t=1.0
    )
    assert ga.coverage(two, arena) == pytest.approx(ga.coverage(one, arena))
    corner = _graph([(0, 0.0, 0.0, 0, 0, (0, 0), (0, 0))])
    assert ga.coverage(corner, arena) == pytest.approx(math.pi * DELTA**2 / 4 / 7.5, rel=2e-3)
    evo = ga.evolution([one, two], arena)
    assert evo["beacons"].tolist() == [1, 2] and evo["components"].tolist() == [1, 2]


@pytest.mark.parametrize("suffix", [".graphml", ".json"])
def test_export_round_trip(run_dir, tmp_path, suffix):
    g = beacon_graph(run_dir, reach=2.0)
    assert g.number_of_edges() > 0
    path = write_graph(g, tmp_path / f"g{suffix}")
    if suffix == ".graphml":
        back = nx.read_graphml(path, node_type=int)
    else:
        import json

        back = nx.node_link_graph(json.loads(path.read_text()), edges="edges")
    assert sorted(back.nodes(data=True)) == sorted(g.nodes(data=True))
    assert sorted(
        (min(a, b), max(a, b), d["length"]) for a, b, d in back.edges(data=True)
    ) == sorted((min(a, b), max(a, b), d["length"]) for a, b, d in g.edges(data=True))
    # GraphML adds empty default-attribute maps.
    assert {k: v for k, v in back.graph.items() if not k.endswith("_default")} == g.graph
    with pytest.raises(ValueError, match="suffix"):
        write_graph(g, tmp_path / "g.txt")


def test_summary_keys_and_invariants(run_dir):
    out = summary(run_dir, reach=2.0)
    assert tuple(out) == GRAPH_KEYS
    assert out["t"] == 60.0 and out["beacons"] == beacon_graph(run_dir).number_of_nodes()
    assert 0.0 < out["coverage"] <= 1.0
    for key in ("path.length_ratio", "path.return_length_ratio"):
        assert out[key] is None or out[key] >= 1.0
    mid = summary(run_dir, 35.0)
    assert mid["t"] == 35.0 and mid["snapshot_t"] == 30.0


@pytest.mark.slow
def test_paper_obstacle_weights_form_a_gradient_out_of_both_regions():
    # The paper (Section V): "the weights converge on average to a fixed point
    # forming a gradient outwards from 𝒮 and 𝒯". Over 5 seeds at T = 400 s the
    # medians are near −0.9 (docs/beacon-graph.md); "clearly negative" is
    # taken as below −0.5, and the arriving paths within 30 % of L.
    rows = [summary(simulate(scenario("paper-obstacle"), seed), reach=2.0) for seed in range(5)]
    assert np.median([r["gradient.spearman_f1"] for r in rows]) < -0.5
    assert np.median([r["gradient.spearman_f2"] for r in rows]) < -0.5
    arrived = [r["path.length_ratio"] for r in rows if r["path.reaches_target"]]
    assert len(arrived) >= 3
    assert np.median(arrived) < 1.3


@pytest.mark.slow
def test_convergence_is_censored_at_the_papers_horizon_and_settles_on_long_runs():
    # docs/beacon-graph.md: in 16 runs of 2000 s the smoothed rates fall below the
    # tolerances at about 230–325 s, so no run is known to have settled by T = 400 s
    # (the 200-s hold does not fit), and every one has by T = 800 s. Seeds the
    # tolerances were not set on (5–7), paper-open with point bodies, T = 1000 s,
    # seen up to 400 s and to 1000 s.
    for seed in (5, 6, 7):
        sc = scenario("paper-open", 'motion.body="particle"', "run.duration=1000")
        snaps = simulate(sc, seed).snapshots
        t, present = snaps["t"], snaps["state"] == BEACON
        upto = t <= 400.0
        early = ga.convergence(
            t[upto], present[upto], snaps["weights"][upto], snaps["guides"][upto]
        )
        late = ga.convergence(t, present, snaps["weights"], snaps["guides"])
        assert not early.settled and early.time is None, seed
        assert late.settled and 150.0 <= late.time <= 600.0, (seed, late.time)


def _call(capsys, *argv: str) -> tuple[int, str, list[str]]:
    with pytest.raises(SystemExit) as exc:
        main(list(argv))
    out, err = capsys.readouterr()
    return int(exc.value.code), out, [line for line in err.splitlines() if "warning:" not in line]


@pytest.fixture(scope="module")
def open_run_without_picture(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "run"
    with pytest.raises(SystemExit) as exc:
        main(
            [
                "run",
                OPEN,
                "--set",
                "swarm.n=10",
                "--set",
                "run.duration=20",
                "--out",
                str(out),
                "--no-picture",
                "--no-progress",
            ]
        )
    assert exc.value.code == 0
    return out


@pytest.mark.parametrize("name", ["snapshots.npz", "beacons.parquet", "metrics.json"])
@pytest.mark.parametrize("manifest", [True, False])
def test_a_truncated_file_is_one_line(capsys, tmp_path, open_run_without_picture, name, manifest):
    damaged = tmp_path / "damaged"
    shutil.copytree(open_run_without_picture, damaged)
    data = (damaged / name).read_bytes()
    (damaged / name).write_bytes(data[: len(data) // 2])
    if not manifest:  # a run directory from before manifests: the readers' own errors
        (damaged / "manifest.json").unlink()
    for argv in (
        ["graph", str(damaged)],
        ["animate", str(damaged), "--out", str(tmp_path / "a.gif")],
    ):
        code, out, err = _call(capsys, *argv)
        assert code == 2 and out == "" and len(err) == 1, err
        assert err[0].startswith(f"eventswarm: error: {damaged}") and name in err[0] or not manifest
    assert not (tmp_path / "a.gif").exists()


def _one_line_error(code: int, err: str) -> str:
    """Assert the CLI ended with exit 2 and one ``eventswarm: error:`` line; return it."""
    assert code == 2, err
    assert err.startswith("eventswarm: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    return err


def _copy(src: Path, dst: Path, manifest: bool = True) -> Path:
    shutil.copytree(src, dst)
    if not manifest:
        (dst / "manifest.json").unlink()
    return dst


def _reseal(directory: Path) -> None:
    # As a foreign tool would that writes a manifest of eventswarm's form over what it changed:
    # the manifest vouches for the bytes, not for what they mean.
    from eventswarm.rundir.manifest import read_identity, write_manifest

    write_manifest(directory, read_identity(directory))


@pytest.mark.parametrize("command", ["view", "graph", "animate"])
def test_a_foreign_beacon_record_is_named(capsys, obstacle_run, tmp_path, command):
    bad = _copy(obstacle_run, tmp_path / "bad")
    pd.DataFrame({"a": [1, 2]}).to_parquet(bad / "beacons.parquet")
    _reseal(bad)
    extra = ["--out", tmp_path / "a.gif"] if command == "animate" else []
    err = _one_line_error(*cli(capsys, command, bad, *extra)[::2])
    assert "beacons.parquet is not a beacon record (no column t" in err


@pytest.mark.parametrize("command", ["view", "graph", "animate"])
@pytest.mark.parametrize("key", ["t", "pos"])
def test_nan_snapshots_are_named_not_an_at_option(capsys, obstacle_run, tmp_path, command, key):
    bad = _copy(obstacle_run, tmp_path / "bad")
    with np.load(bad / "snapshots.npz") as npz:
        snaps = {k: npz[k] for k in npz.files}
    snaps[key] = np.full_like(snaps[key], np.nan)
    np.savez_compressed(bad / "snapshots.npz", **snaps)
    _reseal(bad)
    extra = ["--out", tmp_path / "a.gif"] if command == "animate" else []
    err = _one_line_error(*cli(capsys, command, bad, *extra)[::2])
    assert "snapshots.npz is damaged" in err and "--at" not in err


def test_a_damaged_run_is_named_by_its_manifest_before_it_is_read(capsys, obstacle_run, tmp_path):
    bad = _copy(obstacle_run, tmp_path / "bad")
    pd.DataFrame({"a": [1, 2]}).to_parquet(bad / "beacons.parquet")
    for command in ("view", "graph"):
        err = _one_line_error(*cli(capsys, command, bad)[::2])
        assert "is damaged: beacons.parquet" in err
