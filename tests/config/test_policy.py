"""The scenario's policy: a controller by name or import path, and its [policy_params] checked."""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

import pytest
from helpers import cli

from eventswarm.config.convert import ScenarioError
from eventswarm.config.policy import resolve_policy
from eventswarm.config.scenario import load_scenario, scenario_from_dict
from eventswarm.controllers.builtin import RandomWalk, SelfGuided, Static

MODULE = textwrap.dedent(
    """
    from eventswarm.controllers import Action, Controller, Param

    class Tuned(Controller):
        params = (
            Param("hops", int, 3, low=1, high=10, doc="relay depth"),
            Param("gain", float, 0.5, low=0.0),
            Param("mode", str, "near", choices=("near", "far")),
        )

        def cycle(self, inputs):
            return Action()

    NOT_A_CONTROLLER = 42
    """
)


@pytest.fixture
def module(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> str:
    name = f"tuned_{tmp_path.name.replace('-', '_')}"
    (tmp_path / f"{name}.py").write_text(MODULE, encoding="utf-8")
    monkeypatch.syspath_prepend(str(tmp_path))
    yield name
    sys.modules.pop(name, None)


def test_builtin_names_stand_for_their_controllers() -> None:
    assert resolve_policy("self-guided") is SelfGuided
    assert resolve_policy("random-walk") is RandomWalk
    assert resolve_policy("static") is Static
    assert resolve_policy("eventswarm.controllers.builtin:Static") is Static


def test_policy_params_are_checked_against_the_declared_ones(module: str) -> None:
    ok, _ = scenario_from_dict({"policy": f"{module}:Tuned", "policy_params": {"hops": 4}})
    assert ok.policy_params == {"hops": 4}


@pytest.mark.parametrize(
    ("params", "key", "text"),
    [
        ({"hop": 2}, "policy_params.hop", "unknown key 'policy_params.hop'"),
        ({"hop": 2}, "policy_params.hop", "(did you mean 'hops'?)"),
        ({"hops": "2"}, "policy_params.hops", "expected an integer, got str '2'"),
        ({"hops": 2.0}, "policy_params.hops", "expected an integer"),
        ({"hops": 11}, "policy_params.hops", "must be in [1, 10], got 11"),
        ({"hops": 0}, "policy_params.hops", "must be in [1, 10], got 0"),
        ({"gain": -0.1}, "policy_params.gain", "must be in [0, inf], got -0.1"),
        ({"mode": "fra"}, "policy_params.mode", "must be one of 'near', 'far', got 'fra'"),
        ({"hops": [1]}, "policy_params.hops", "expected a boolean, a number or a string"),
    ],
)
def test_bad_policy_params_are_one_line_naming_the_key(
    module: str, params: dict[str, object], key: str, text: str
) -> None:
    with pytest.raises(ScenarioError) as exc:
        scenario_from_dict({"policy": f"{module}:Tuned", "policy_params": params})
    assert exc.value.key == key
    assert text in str(exc.value)
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize(
    ("policy", "text"),
    [
        ("self-guidd", "(did you mean 'self-guided'?)"),
        ("no_such_module_xyz:C", "cannot import 'no_such_module_xyz' (ModuleNotFoundError"),
        ("{module}:Missing", "has no 'Missing'"),
        ("{module}:NOT_A_CONTROLLER", "is not a controller"),
    ],
)
def test_a_policy_that_names_no_controller_is_one_line(module: str, policy: str, text: str) -> None:
    with pytest.raises(ScenarioError) as exc:
        scenario_from_dict({"policy": policy.format(module=module)})
    assert exc.value.key == "policy"
    assert text in str(exc.value)


def test_builtin_policies_take_no_params() -> None:
    with pytest.raises(ScenarioError, match="'static' declares no parameters"):
        scenario_from_dict({"policy": "static", "policy_params": {"x": 1}})


def test_overrides_reach_policy_params_and_validate_reports_them(
    module: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "tuned.toml"
    path.write_text(f'policy = "{module}:Tuned"\n[policy_params]\nhops = 2\n', encoding="utf-8")
    sc, _ = load_scenario(path, ["policy_params.gain=1.5"])
    assert sc.policy_params == {"hops": 2, "gain": 1.5}
    code, out, err = cli(capsys, "validate", path, "--set", "policy_params.hops=99")
    assert code == 2
    assert len(err.strip().splitlines()) == 1
    assert "policy_params.hops: must be in [1, 10], got 99" in err
    assert cli(capsys, "validate", path)[0] == 0
