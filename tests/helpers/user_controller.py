"""A user's controller, as a module file of its own outside the package (for the plug-in tests)."""

from __future__ import annotations

import textwrap
from pathlib import Path

#: The module: one packet kind of three bytes, two parameters, its own metric and series.
SOURCE = textwrap.dedent(
    """
    from eventswarm.controllers import F1, F2, Action, Controller, PacketKind, Param

    HELLO = PacketKind("hello", ("heard",), size_bytes=3)

    class Hello(Controller):
        packets = (HELLO,)
        reads = {F1: "hello", F2: "hello"}
        params = (Param("gain", float, 1.0, low=0.0, high=2.0), Param("label", str, "a"))

        def __init__(self, policy_params, scenario):
            super().__init__(policy_params, scenario)
            self.heard = 0

        def cycle(self, inputs):
            self.heard += len(inputs.heard)
            turn = 0.1 * self.policy_params["gain"]
            return Action(turn=turn, send=HELLO(heard=len(inputs.heard)))

        def metrics(self):
            return {"gain": self.policy_params["gain"], "heard": self.heard}

        def series(self):
            return {"heard": self.heard}
    """
)


def write_user_controller(folder: Path, name: str) -> str:
    """Write the module as ``folder/<name>.py``; return the controller's import path."""
    (folder / f"{name}.py").write_text(SOURCE, encoding="utf-8")
    return f"{name}:Hello"
