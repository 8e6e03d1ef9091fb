"""A controller of the public API run as a robot's cycle: what it is handed, what it may do."""

from __future__ import annotations

import re
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from helpers import cli, scenario

import eventswarm as es
from eventswarm.controllers import F1, ControllerError
from eventswarm.swarm.controlled import ControllerLaw
from eventswarm.swarm.env import SwarmEnv

#: Controllers that do what a robot cannot, each in one class of one module.
SOURCE = textwrap.dedent(
    '''
    from eventswarm.controllers import F1, Action, Controller, PacketKind

    A = PacketKind("a", ("x",))
    B = PacketKind("b", ("x",))

    class Raises(Controller):
        def cycle(self, inputs):
            return 1 / 0

    class BadRole(Controller):
        def cycle(self, inputs):
            return Action(role=7)

    class Undeclared(Controller):
        packets = (A,)
        def cycle(self, inputs):
            return Action(send=B(x=1.0))

    class TooFast(Controller):
        def cycle(self, inputs):
            return Action(speed=1e3)

    class Records(Controller):
        """Keeps what every robot was handed, to check it against the run."""
        packets = (A,)
        reads = {F1: "a"}
        def __init__(self, policy_params, scenario):
            super().__init__(policy_params, scenario)
            self.seen = []
        def cycle(self, inputs):
            self.seen.append(inputs)
            return Action(send=A(x=float(inputs.robot)), speed=0.0 if inputs.t > 5 else None)
    '''
)


@pytest.fixture
def module(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> str:
    name = f"odd_ctl_{tmp_path.name.replace('-', '_')}"
    (tmp_path / f"{name}.py").write_text(SOURCE, encoding="utf-8")
    monkeypatch.syspath_prepend(str(tmp_path))
    yield name
    sys.modules.pop(name, None)


def _run(module: str, cls: str, *overrides: str) -> es.RunResult:
    sc = scenario(
        "paper-open", f"policy={module}:{cls}", "swarm.n=6", "run.duration=10", *overrides
    )
    return es.simulate(sc, seed=0)


@pytest.mark.parametrize(
    ("cls", "text"),
    [
        ("Raises", "Raises.cycle raised ZeroDivisionError: division by zero (robot "),
        ("BadRole", "role 7 is not BEACON, F1 or F2"),
        ("Undeclared", "a packet to send must be made by one of its PacketKind"),
        ("TooFast", "speed 1000.0 is not in [0, motion.v0]"),
    ],
)
def test_what_a_robot_cannot_do_ends_the_run_in_one_line(module: str, cls: str, text: str) -> None:
    with pytest.raises(ControllerError) as exc:
        _run(module, cls)
    assert text in str(exc.value) and "\n" not in str(exc.value)


def test_the_command_line_says_it_in_one_line_and_exits_2(
    module: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "raises.toml"
    path.write_text(f'policy = "{module}:Raises"\n[run]\nduration = 5\n', encoding="utf-8")
    code, _, err = cli(capsys, "run", path, "--out", tmp_path / "out", "--no-picture")
    assert code == 2
    errors = [line for line in err.splitlines() if line.startswith("eventswarm: error:")]
    assert len(errors) == 1 and "Traceback" not in err
    assert re.fullmatch(
        r"eventswarm: error: Raises\.cycle raised ZeroDivisionError: division by zero "
        r"\(robot \d+, t = [\d.]+ s\)",
        errors[0],
    )


def test_a_robot_is_handed_its_own_state_and_what_it_heard(module: str) -> None:
    sc = scenario("paper-open", f"policy={module}:Records", "swarm.n=6", "swarm.release_batch=0")
    env = SwarmEnv(sc, seed=0)
    env.run(until=10.0)
    seen = env.controller.seen
    assert len(seen) == env.cycles > 0
    heard = [(x.robot, h) for x in seen for h in x.heard]
    assert heard
    for robot, h in heard:
        # Every robot sends its own id: what is heard is another's packet, as it sent it.
        assert h.sender != robot and h.payload.x == float(h.sender) and h.kind == "a"
        assert h.sent_at < 10.0 and h.noise > 0.0
    for i in range(6):
        mine = [x for x in seen if x.robot == i]
        assert [x.t for x in mine] == sorted(x.t for x in mine)
        assert {x.role for x in mine} == {F1}
        # Stopped at its first cycle after t = 5: from its next cycle on, still and at rest.
        stopped = [x for x in mine if x.t > 5.0][1:]
        assert stopped and all(x.speed == 0.0 and x.velocity == (0.0, 0.0) for x in stopped)
        moving = [x for x in mine if 1.5 < x.t <= 5.0]
        assert all(x.speed == sc.motion.v0 and x.velocity != (0.0, 0.0) for x in moving)


def test_bumped_is_within_motion_sense_of_a_wall_or_an_obstacle(module: str) -> None:
    # paper-obstacle: walls at x = 0 and the obstacle's edges; disc bodies of radius d/2.
    sc = scenario("paper-obstacle", f"policy={module}:Records", "swarm.n=4")
    env = SwarmEnv(sc, seed=0)
    law = ControllerLaw(env.controller, env.context)
    robot = env.robots[0]
    gap = sc.motion.sense
    radius = sc.motion.diameter / 2
    for x, expect in ((radius + 0.9 * gap, True), (radius + 1.1 * gap, False)):
        env.motion.place(0, np.array([x, 1.0]), 0.0, 0.0)
        env.state.role[0] = F1
        law(env.context, robot, 1.0)
        assert env.controller.seen[-1].bumped is expect, x
