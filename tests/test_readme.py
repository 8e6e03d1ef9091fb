"""The README's example: its command, run as written, prints the summary the README shows."""

from __future__ import annotations

import re
import shlex

import pytest
from helpers import ROOT

from eventswarm.cli import main

README = (ROOT / "README.md").read_text(encoding="utf-8")
#: The wall time is the one figure of the summary that depends on the machine.
WALL = re.compile(r"simulated in \d+(\.\d+)? s")


def _blocks() -> list[str]:
    return re.findall(r"```[a-z]*\n(.*?)```", README, flags=re.S)


def _example_command() -> list[str]:
    (line,) = [b for b in _blocks() if "pip install . && eventswarm run" in b]
    return shlex.split(line.strip().rsplit("&& eventswarm ", 1)[1])


def _printed_summary() -> list[str]:
    text = README.split("prints a summary:", 1)[1]
    return re.search(r"```\n(.*?)```", text, flags=re.S).group(1).splitlines()


def test_the_readme_example_prints_the_readme_summary(capsys, monkeypatch, tmp_path):
    argv = _example_command()
    assert argv[:2] == ["run", "scenarios/paper-obstacle.toml"]
    # The README's path is relative to the checkout; the run directory goes to tmp_path.
    argv[1] = str(ROOT / argv[1])
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exc:
        main([*argv, "--no-progress"])
    out, err = capsys.readouterr()
    assert exc.value.code == 0, err
    got = [WALL.sub("simulated in ‹wall› s", line) for line in out.splitlines()]
    want = [WALL.sub("simulated in ‹wall› s", line) for line in _printed_summary()]
    assert got == want, "README.md summary is stale; the code prints:\n" + out
