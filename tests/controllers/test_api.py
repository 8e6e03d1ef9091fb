"""The public controller API: declarations, one cycle outside a run, a user's controller in a run."""

from __future__ import annotations

import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT, cli, scenario
from helpers.user_controller import write_user_controller

import eventswarm as es
from eventswarm.controllers import F1, Action, Controller, Heard, PacketKind
from eventswarm.controllers.examples.wall_walker import PING, WallWalker
from eventswarm.core.state import PF
from eventswarm.swarm.env import SwarmEnv


@pytest.fixture
def user_module(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> str:
    """A controller module in a folder on sys.path (as PYTHONPATH would put it); its import path."""
    name = f"user_ctl_{tmp_path.name.replace('-', '_')}"
    path = write_user_controller(tmp_path, name)
    monkeypatch.syspath_prepend(str(tmp_path))
    yield path
    sys.modules.pop(name, None)


def test_one_cycle_runs_the_example_on_given_inputs() -> None:
    heard = [Heard(PING(count=4), sender=3), Heard(PING(count=0), sender=7)]
    memory = {"heard": 1}
    action = es.one_cycle(WallWalker, heard=heard, memory=memory, bumped=True, seed=3)
    assert memory == {"heard": 3}  # it counted the two packets
    assert action.send == PING(count=3)
    # Against a wall it turns somewhere behind: by pi/2 + pi * U[0, 1).
    assert math.pi / 2 <= action.turn < 3 * math.pi / 2
    calm = es.one_cycle(WallWalker, memory={"heard": 0}, seed=3)
    # Away from walls: turn_std (0.5 by default) times the first normal draw of the seed.
    assert calm.turn == 0.5 * np.random.default_rng(3).standard_normal()
    assert calm.send == PING(count=0)


def test_packet_kinds_name_their_fields_and_refuse_too_many() -> None:
    kind = PacketKind("probe", ("a", "b"), size_bytes=5)
    packet = kind(1.0, b=2.0)
    assert (packet.a, packet.b) == (1.0, 2.0)
    assert Heard(packet).kind == "probe"
    assert kind.payload_bits(32) == 40 and PacketKind("p", ("a", "b")).payload_bits(32) == 64
    with pytest.raises(ValueError, match="from 1 to 6 fields"):
        PacketKind("wide", tuple("abcdefg"))
    with pytest.raises(ValueError, match="size_bytes"):
        PacketKind("empty", ("a",), size_bytes=0)


def test_a_controller_reading_an_undeclared_kind_is_refused_when_defined() -> None:
    with pytest.raises(TypeError, match="reads: 'pong' is not one of its packet kinds"):

        class Wrong(Controller):
            packets = (PING,)
            reads = {F1: "pong"}

            def cycle(self, inputs):  # pragma: no cover - never run
                return Action()


def test_a_user_controller_runs_by_import_path(user_module: str) -> None:
    sc = scenario("paper-open", f"policy={user_module}", "swarm.n=12", "run.duration=15")
    result = es.simulate(sc, seed=2)
    m = result.metrics
    assert m["policy"] == user_module
    # Every cycle of every robot sends one packet, and nothing else does.
    assert m["radio.sent"] == m["sim.cycles"] > 0
    assert m["radio.delivered"] > 0
    # No beacon ever: the controller keeps its foragers.
    assert m["beacons.final"] == 0 and m["foragers.final"] == 12
    # Its own measures: after the table's keys, named policy.<name>.
    assert list(m)[-2:] == ["policy.gain", "policy.heard"]
    assert m["policy.gain"] == 1.0
    assert 0 < m["policy.heard"] <= m["radio.delivered"]
    series = result.timeseries["policy.heard"]
    assert series.is_monotonic_increasing and series.iloc[-1] <= m["policy.heard"]
    # The weights of a controller whose beacons show none are null.
    assert m["weights.fixed_point"] is None


def test_user_packets_last_what_their_declared_size_takes_on_the_air(user_module: str) -> None:
    sc = scenario(
        "paper-open",
        f"policy={user_module}",
        "swarm.n=4",
        "radio.bitrate=250000",
        "radio.preamble=0.0005",
        "radio.header_bits=48",
    )
    env = SwarmEnv(sc, seed=0)
    # hello: 3 bytes = 24 bits after the 48-bit header; kind 1 is not declared (the paper's).
    assert env.state.pf[PF.AIRTIME] == pytest.approx(0.0005 + (48 + 24) / 250000, rel=1e-15)
    paper = scenario("paper-open", "swarm.n=4", "radio.bitrate=250000", "radio.header_bits=48")
    bits = 48 + 6 * paper.radio.scalar_bits
    base = SwarmEnv(paper, seed=0).state.pf[PF.AIRTIME]
    assert base == pytest.approx(paper.radio.preamble + bits / 250000, rel=1e-15)


def test_the_docs_minimal_controller_is_the_shipped_example_and_its_test_runs() -> None:
    doc = (ROOT / "docs" / "controllers.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", doc, flags=re.S)
    source = (ROOT / "eventswarm" / "controllers" / "examples" / "wall_walker.py").read_text(
        encoding="utf-8"
    )
    assert source in blocks and len(source.splitlines()) <= 40
    testing = next(b for b in blocks if "one_cycle(WallWalker" in b)
    exec(testing.replace("mypkg.walker", "eventswarm.controllers.examples.wall_walker"), {})


def test_a_user_controller_runs_on_the_command_line_and_in_the_view(
    user_module: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("plotly")
    out = tmp_path / "run"
    args = ["--set", f"policy={user_module}", "--set", "swarm.n=8", "--set", "run.duration=10"]
    code, text, err = cli(capsys, "run", "paper-open", *args, "--out", out, "--no-picture")
    assert code == 0, err
    assert es.read_run(out).metrics["policy"] == user_module
    code, text, err = cli(capsys, "view", out)
    assert code == 0, err
    page = (out / "view.html").read_text(encoding="utf-8")
    assert user_module in page  # the page's title names the run's policy
