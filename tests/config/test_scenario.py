"""Tests of scenario loading, dotted overrides, validation and round trips."""

from __future__ import annotations

import dataclasses
import math
import tomllib
from pathlib import Path
from typing import Any

import pytest
from helpers import ROOT

from eventswarm.config.params import (
    ArenaParams,
    MotionParams,
    Obstacle,
    RadioParams,
    RegionParams,
    Scenario,
)
from eventswarm.config.rules import _CHOICES, _RANGES
from eventswarm.config.scenario import (
    ScenarioError,
    apply_overrides,
    dump_scenario,
    flat_keys,
    load_scenario,
    scenario_from_dict,
    scenario_to_dict,
    validate_scenario,
)

VALID = """\
description = "a corridor with one wall"
policy = "self-guided"

[swarm]
n = 40

[radio]
range = 0.6
loss = 0.1

[clock]
tau = 1

[[arena.obstacles]]
polygon = [[1.4, 0.0], [1.6, 0.0], [1.6, 1.5], [1.4, 1.5]]
"""


def write(tmp_path: Path, text: str, name: str = "corridor.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def build(data: dict[str, Any]) -> Scenario:
    return scenario_from_dict(data)[0]


def assert_one_line_error(exc: pytest.ExceptionInfo[ScenarioError], *needles: str) -> str:
    message = str(exc.value)
    assert "\n" not in message
    for needle in needles:
        assert needle in message, (needle, message)
    return message


# --------------------------------------------------------------------------- #
# Loading
# --------------------------------------------------------------------------- #


def test_valid_file_loads_with_defaults_and_stem_name(tmp_path: Path) -> None:
    scenario, warnings = load_scenario(write(tmp_path, VALID))
    assert scenario.name == "corridor"
    assert scenario.description == "a corridor with one wall"
    assert scenario.swarm.n == 40
    assert scenario.radio.range == 0.6
    assert scenario.radio.loss == 0.1
    assert isinstance(scenario.clock.tau, float) and scenario.clock.tau == 1.0
    assert scenario.arena.obstacles == (Obstacle(((1.4, 0.0), (1.6, 0.0), (1.6, 1.5), (1.4, 1.5))),)
    # untouched keys take the defaults, section by section
    assert scenario.swarm.release_batch == Scenario().swarm.release_batch
    assert scenario.radio.loss_model == RadioParams().loss_model
    assert scenario.algorithm == Scenario().algorithm
    assert scenario.nest == Scenario().nest
    assert scenario.target == Scenario().target
    assert isinstance(warnings, list) and all(isinstance(w, str) for w in warnings)


def test_name_in_file_wins_over_stem(tmp_path: Path) -> None:
    scenario, _ = load_scenario(write(tmp_path, 'name = "wall"\n' + VALID))
    assert scenario.name == "wall"


def test_empty_dict_is_the_default_scenario() -> None:
    scenario, _ = scenario_from_dict({})
    assert scenario == Scenario()
    assert scenario_from_dict({}, name="x")[0] == Scenario(name="x")


def test_partial_target_keeps_target_default_center() -> None:
    scenario = build({"target": {"radius": 0.2}})
    assert scenario.target == RegionParams(center=(2.5, 1.25), radius=0.2)


def test_int_widened_to_float() -> None:
    scenario = build({"run": {"duration": 100}, "nest": {"center": [1, 1]}})
    assert isinstance(scenario.run.duration, float)
    assert all(isinstance(c, float) for c in scenario.nest.center)


# --------------------------------------------------------------------------- #
# Overrides
# --------------------------------------------------------------------------- #


def test_overrides_change_values(tmp_path: Path) -> None:
    path = write(tmp_path, VALID)
    scenario, _ = load_scenario(
        path,
        [
            "radio.loss=0.25",  # float
            "swarm.n=12",  # int
            "radio.collisions=true",  # bool
            "policy=random-walk",  # bare string
            "clock.mode='sync'",  # quoted TOML string
            "nest.center=[0.6, 1.0]",  # list
            "motion.v0 = 0.1",  # spaces around '='
            "name=my run",  # bare string with a space
        ],
    )
    assert scenario.radio.loss == 0.25
    assert scenario.swarm.n == 12
    assert scenario.radio.collisions is True
    assert scenario.policy == "random-walk"
    assert scenario.clock.mode == "sync"
    assert scenario.nest.center == (0.6, 1.0)
    assert scenario.motion.v0 == 0.1
    assert scenario.name == "my run"


def test_override_of_key_absent_from_file_and_inf() -> None:
    data = apply_overrides({}, ["radio.capture=inf", "arena.obstacles=[]", "radio.loss=0.5"])
    assert data == {"radio": {"capture": math.inf, "loss": 0.5}, "arena": {"obstacles": []}}
    scenario = build(data)
    assert scenario.radio.capture == math.inf and scenario.arena.obstacles == ()


def test_override_obstacles_inline_tables(tmp_path: Path) -> None:
    scenario, _ = load_scenario(
        write(tmp_path, VALID),
        ["arena.obstacles=[{polygon = [[1.0, 0.0], [1.2, 0.0], [1.1, 0.5]]}]"],
    )
    assert scenario.arena.obstacles == (Obstacle(((1.0, 0.0), (1.2, 0.0), (1.1, 0.5))),)


def test_apply_overrides_does_not_mutate_and_later_wins() -> None:
    data = {"radio": {"loss": 0.1}}
    out = apply_overrides(data, ["radio.loss=0.2", "radio.loss=0.3"])
    assert data == {"radio": {"loss": 0.1}}
    assert out == {"radio": {"loss": 0.3}}


@pytest.mark.parametrize("item", ["radio.loss", "", "swarm.n 5"])
def test_malformed_override(item: str) -> None:
    with pytest.raises(ScenarioError) as exc:
        apply_overrides({}, [item])
    assert_one_line_error(exc, "KEY=VALUE")


def test_override_empty_key() -> None:
    with pytest.raises(ScenarioError) as exc:
        apply_overrides({}, ["=3"])
    assert_one_line_error(exc, "empty key")


@pytest.mark.parametrize(
    ("item", "key", "suggestion"),
    [
        ("radio.lose=0.1", "radio.lose", "radio.loss"),
        ("radi.range=1", "radi.range", "radio.range"),
        ("clock.tua=1", "clock.tua", "clock.tau"),
        ("polcy=static", "polcy", "policy"),
        ("radio=1", "radio", None),
        ("arena.obstacles[0].polygon=[]", "arena.obstacles[0].polygon", None),
    ],
)
def test_unknown_override_key(item: str, key: str, suggestion: str | None) -> None:
    with pytest.raises(ScenarioError) as exc:
        apply_overrides({}, [item])
    message = assert_one_line_error(exc, f"unknown key '{key}'")
    if suggestion is not None:
        assert f"did you mean '{suggestion}'?" in message


def test_override_value_wrong_type_names_key(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError) as exc:
        load_scenario(write(tmp_path, VALID), ["radio.range=far"])
    assert_one_line_error(exc, "radio.range", "expected a number")


# --------------------------------------------------------------------------- #
# Unknown keys and syntax errors in files
# --------------------------------------------------------------------------- #


def test_unknown_key_in_file_with_suggestion(tmp_path: Path) -> None:
    path = write(tmp_path, "[radio]\nlose = 0.1\n")
    with pytest.raises(ScenarioError) as exc:
        load_scenario(path)
    assert str(exc.value) == "unknown key 'radio.lose' (did you mean 'radio.loss'?)"
    assert exc.value.key == "radio.lose"


@pytest.mark.parametrize(
    ("data", "key", "suggestion"),
    [
        ({"radoi": {"range": 1.0}}, "radoi", "radio"),
        ({"polcy": "static"}, "polcy", "policy"),
        ({"nest": {"centre": [1, 1]}}, "nest.centre", "nest.center"),
        ({"arena": {"obstacle": []}}, "arena.obstacle", "arena.obstacles"),
        (
            {"arena": {"obstacles": [{"polygn": [[1, 1], [2, 1], [2, 2]]}]}},
            "arena.obstacles[0].polygn",
            "arena.obstacles[0].polygon",
        ),
        ({"swarm": {"zzz": 1}}, "swarm.zzz", None),
    ],
)
def test_unknown_keys_at_any_level(data: dict[str, Any], key: str, suggestion: str | None) -> None:
    with pytest.raises(ScenarioError) as exc:
        scenario_from_dict(data)
    message = assert_one_line_error(exc, f"unknown key '{key}'")
    if suggestion is not None:
        assert f"did you mean '{suggestion}'?" in message
    else:
        assert "did you mean" not in message


def test_toml_syntax_error_one_line_names_file(tmp_path: Path) -> None:
    path = write(tmp_path, "[radio]\nrange = \nloss = 0.1\n", name="broken.toml")
    with pytest.raises(ScenarioError) as exc:
        load_scenario(path)
    message = assert_one_line_error(exc, "broken.toml", "TOML syntax error")
    assert message.startswith(str(path))


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError) as exc:
        load_scenario(tmp_path / "nope.toml")
    assert_one_line_error(exc, "nope.toml")


def test_directory_is_not_a_file(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError) as exc:
        load_scenario(tmp_path)
    assert_one_line_error(exc, str(tmp_path))


def test_error_is_value_error() -> None:
    assert issubclass(ScenarioError, ValueError)
    assert str(ScenarioError("a\nb")) == "a b"


# --------------------------------------------------------------------------- #
# Bad values: each gives a one-line ScenarioError naming the dotted key
# --------------------------------------------------------------------------- #

OBST = "arena.obstacles"

BAD: list[tuple[dict[str, Any], str]] = [
    # types
    ({"radio": {"range": "far"}}, "radio.range"),
    ({"radio": {"range": True}}, "radio.range"),
    ({"swarm": {"n": 10.0}}, "swarm.n"),
    ({"swarm": {"n": True}}, "swarm.n"),
    ({"swarm": {"n": "10"}}, "swarm.n"),
    ({"radio": {"collisions": 1}}, "radio.collisions"),
    ({"radio": {"csma": "yes"}}, "radio.csma"),
    ({"policy": 3}, "policy"),
    ({"name": ["a"]}, "name"),
    ({"clock": {"mode": 1}}, "clock.mode"),
    ({"radio": 0.4}, "radio"),
    ({"run": [1, 2]}, "run"),
    ({"nest": {"center": [1.0]}}, "nest.center"),
    ({"nest": {"center": [1.0, 1.0, 1.0]}}, "nest.center"),
    ({"nest": {"center": "0.5, 1.25"}}, "nest.center"),
    ({"nest": {"center": 0.5}}, "nest.center"),
    ({"target": {"center": ["a", 1.0]}}, "target.center"),
    ({"target": {"center": [True, 1.0]}}, "target.center"),
    ({"arena": {"obstacles": {"polygon": [[1, 1], [2, 1], [2, 2]]}}}, OBST),
    ({"arena": {"obstacles": [[[1, 1], [2, 1], [2, 2]]]}}, f"{OBST}[0]"),
    ({"arena": {"obstacles": [{}]}}, f"{OBST}[0].polygon"),
    ({"arena": {"obstacles": [{"polygon": [[1, 1], [2, 1]]}]}}, f"{OBST}[0]"),
    ({"arena": {"obstacles": [{"polygon": [[1, 1], [2, 1], [2]]}]}}, f"{OBST}[0]"),
    ({"arena": {"obstacles": [{"polygon": [[1, 1], [2, 1], ["x", 2]]}]}}, f"{OBST}[0]"),
    ({"arena": {"obstacles": [{"polygon": "square"}]}}, f"{OBST}[0]"),
    # positive
    ({"run": {"duration": 0}}, "run.duration"),
    ({"run": {"sample_every": -1}}, "run.sample_every"),
    ({"run": {"snapshot_every": 0.0}}, "run.snapshot_every"),
    ({"run": {"entropy_samples": 0}}, "run.entropy_samples"),
    ({"swarm": {"n": 1}}, "swarm.n"),
    ({"swarm": {"n": 0}}, "swarm.n"),
    ({"swarm": {"release_every": 0}}, "swarm.release_every"),
    ({"clock": {"tau": 0}}, "clock.tau"),
    ({"radio": {"range": -1}}, "radio.range"),
    ({"radio": {"path_loss_exponent": 0}}, "radio.path_loss_exponent"),
    ({"motion": {"v0": 0}}, "motion.v0"),
    ({"motion": {"dt": -0.01}}, "motion.dt"),
    ({"motion": {"diameter": 0}}, "motion.diameter"),
    ({"arena": {"width": 0}}, "arena.width"),
    ({"arena": {"height": -2.5}}, "arena.height"),
    ({"nest": {"radius": 0}}, "nest.radius"),
    ({"target": {"radius": -0.3}}, "target.radius"),
    # non-negative
    ({"radio": {"airtime": -0.001}}, "radio.airtime"),
    ({"radio": {"preamble": -1}}, "radio.preamble"),
    ({"radio": {"bitrate": -1}}, "radio.bitrate"),
    ({"radio": {"backoff": -1}}, "radio.backoff"),
    ({"radio": {"max_retries": -1}}, "radio.max_retries"),
    ({"radio": {"header_bits": -1}}, "radio.header_bits"),
    ({"clock": {"drift": -0.1}}, "clock.drift"),
    ({"clock": {"drift": 1.0}}, "clock.drift"),
    ({"clock": {"jitter": -0.1}}, "clock.jitter"),
    ({"swarm": {"release_batch": -1}}, "swarm.release_batch"),
    ({"algorithm": {"max_signals": -1}}, "algorithm.max_signals"),
    ({"algorithm": {"turn_std": -0.1}}, "algorithm.turn_std"),
    ({"algorithm": {"w_min": -1e-9}}, "algorithm.w_min"),
    ({"algorithm": {"r": -1}}, "algorithm.r"),
    ({"algorithm": {"sigma2": -0.01}}, "algorithm.sigma2"),
    ({"motion": {"sense": -0.01}}, "motion.sense"),
    ({"radio": {"capture": -3}}, "radio.capture"),
    ({"radio": {"capture": -math.inf}}, "radio.capture"),
    ({"radio": {"capture": math.nan}}, "radio.capture"),
    # probabilities and fractions
    ({"algorithm": {"rho": 1.5}}, "algorithm.rho"),
    ({"algorithm": {"lam": -0.1}}, "algorithm.lam"),
    ({"algorithm": {"eps": 2}}, "algorithm.eps"),
    ({"radio": {"loss": 1.01}}, "radio.loss"),
    ({"radio": {"loss": math.nan}}, "radio.loss"),
    ({"radio": {"distance_loss_onset": 1.5}}, "radio.distance_loss_onset"),
    ({"radio": {"ge_p_good_bad": -0.1}}, "radio.ge_p_good_bad"),
    ({"radio": {"ge_p_bad_good": 1.1}}, "radio.ge_p_bad_good"),
    ({"radio": {"ge_loss_good": 2}}, "radio.ge_loss_good"),
    ({"radio": {"ge_loss_bad": -1}}, "radio.ge_loss_bad"),
    ({"clock": {"listen": 0}}, "clock.listen"),
    ({"clock": {"listen": 1.5}}, "clock.listen"),
    # finiteness
    ({"run": {"duration": math.inf}}, "run.duration"),
    ({"radio": {"range": math.inf}}, "radio.range"),
    ({"motion": {"v0": math.nan}}, "motion.v0"),
    # enums
    ({"policy": "greedy"}, "policy"),
    ({"clock": {"mode": "asynch"}}, "clock.mode"),
    ({"motion": {"body": "sphere"}}, "motion.body"),
    ({"radio": {"loss_model": "rayleigh"}}, "radio.loss_model"),
    ({"algorithm": {"cap_policy": "last"}}, "algorithm.cap_policy"),
    ({"algorithm": {"velocity_signal": "speed"}}, "algorithm.velocity_signal"),
    ({"radio": {"csma_fallback": "retry"}}, "radio.csma_fallback"),
    ({"name": "  "}, "name"),
    # geometry: regions inside the arena
    ({"nest": {"center": [0.1, 1.25]}}, "nest.center"),
    ({"nest": {"center": [0.5, 2.4]}}, "nest.center"),
    ({"nest": {"center": [-1, -1]}}, "nest.center"),
    ({"target": {"center": [2.9, 1.25]}}, "target.center"),
    ({"arena": {"width": 2.0}}, "target.center"),
    ({"target": {"center": [math.nan, 1.0]}}, "target.center"),
    # geometry: nest and target overlap
    ({"target": {"center": [1.0, 1.25]}}, "target.center"),
    ({"nest": {"center": [2.0, 1.25]}}, "target.center"),
    # geometry: regions and obstacles
    (
        {"arena": {"obstacles": [{"polygon": [[0.7, 1.0], [1.0, 1.0], [1.0, 1.5], [0.7, 1.5]]}]}},
        "nest.center",
    ),
    (
        {"arena": {"obstacles": [{"polygon": [[0.1, 0.1], [2.9, 0.1], [1.5, 2.4]]}]}},
        "nest.center",
    ),
    (
        {"arena": {"obstacles": [{"polygon": [[2.5, 1.0], [2.9, 1.0], [2.9, 1.5]]}]}},
        "target.center",
    ),
    # geometry: invalid obstacles
    (
        {"arena": {"obstacles": [{"polygon": [[1.2, 0.2], [1.8, 0.8], [1.8, 0.2], [1.2, 0.8]]}]}},
        f"{OBST}[0]",
    ),
    ({"arena": {"obstacles": [{"polygon": [[1.2, 0.2], [1.5, 0.2], [1.8, 0.2]]}]}}, f"{OBST}[0]"),
    ({"arena": {"obstacles": [{"polygon": [[1.2, 0.2], [1.2, 0.2], [1.2, 0.2]]}]}}, f"{OBST}[0]"),
    ({"arena": {"obstacles": [{"polygon": [[1.2, 0.2], [3.5, 0.2], [1.5, 0.6]]}]}}, f"{OBST}[0]"),
    ({"arena": {"obstacles": [{"polygon": [[1.2, -0.1], [1.8, 0.2], [1.5, 0.6]]}]}}, f"{OBST}[0]"),
    ({"arena": {"obstacles": [{"polygon": [[1.2, 0.2], [math.inf, 0.2], [1.5, 0.6]]}]}}, OBST),
    (
        {
            "arena": {
                "obstacles": [
                    {"polygon": [[1.4, 0.0], [1.6, 0.0], [1.6, 0.5]]},
                    {"polygon": [[1.4, 2.0], [1.6, 2.0], [1.6, 2.6]]},
                ]
            }
        },
        f"{OBST}[1]",
    ),
]


@pytest.mark.parametrize(("data", "key"), BAD, ids=[f"{i}-{k}" for i, (_, k) in enumerate(BAD)])
def test_bad_values_name_the_key(data: dict[str, Any], key: str) -> None:
    with pytest.raises(ScenarioError) as exc:
        scenario_from_dict(data)
    assert_one_line_error(exc, key)


def test_range_message_format() -> None:
    with pytest.raises(ScenarioError) as exc:
        scenario_from_dict({"radio": {"range": -1}})
    assert str(exc.value) == "radio.range: must be > 0, got -1.0"
    assert exc.value.key == "radio.range"


def test_enum_message_suggests() -> None:
    with pytest.raises(ScenarioError) as exc:
        scenario_from_dict({"clock": {"mode": "asynch"}})
    assert_one_line_error(exc, "'sync', 'async'", "did you mean 'async'?")


def test_obstacle_index_in_nest_message() -> None:
    data = {"arena": {"obstacles": [{"polygon": [[0.6, 1.0], [1.0, 1.0], [1.0, 1.5]]}]}}
    with pytest.raises(ScenarioError) as exc:
        scenario_from_dict(data)
    assert_one_line_error(exc, "nest.center", "arena.obstacles[0]")


def test_zero_area_message() -> None:
    line = [[1.2, 0.2], [1.5, 0.2], [1.8, 0.2]]
    with pytest.raises(ScenarioError) as exc:
        scenario_from_dict({"arena": {"obstacles": [{"polygon": line}]}})
    assert_one_line_error(exc, "arena.obstacles[0]", "zero area")


def test_self_intersection_message() -> None:
    bowtie = [[1.2, 0.2], [1.8, 0.8], [1.8, 0.2], [1.2, 0.8]]
    with pytest.raises(ScenarioError) as exc:
        scenario_from_dict({"arena": {"obstacles": [{"polygon": bowtie}]}})
    assert_one_line_error(exc, "arena.obstacles[0]", "Self-intersection")


GOOD: list[dict[str, Any]] = [
    {"radio": {"capture": math.inf}},
    {"radio": {"capture": 0}},
    {"radio": {"loss": 0.0, "ge_loss_bad": 1.0}},
    {"clock": {"listen": 1.0, "drift": 0.0, "mode": "sync"}},
    {"swarm": {"n": 2, "release_batch": 0}},
    {"algorithm": {"r": 0, "sigma2": 0, "max_signals": 0}},
    {"policy": "static"},
    {"policy": "random-walk", "motion": {"body": "particle"}},
    # regions touching the arena wall and each other are allowed
    {"nest": {"center": [0.3, 0.3]}, "target": {"center": [0.9, 0.3]}},
    # an obstacle against the wall, touching nothing
    {"arena": {"obstacles": [{"polygon": [[1.4, 0.0], [1.6, 0.0], [1.6, 2.0], [1.4, 2.0]]}]}},
    # non-convex obstacle, closing point repeated
    {
        "arena": {
            "obstacles": [
                {"polygon": [[1, 0.2], [2, 0.2], [2, 1], [1.5, 0.5], [1, 1], [1, 0.2]]},
            ]
        }
    },
]


@pytest.mark.parametrize("data", GOOD)
def test_good_edge_values_accepted(data: dict[str, Any]) -> None:
    scenario_from_dict(data)


def test_rule_tables_use_real_keys() -> None:
    keys = flat_keys()
    assert set(_RANGES) <= set(keys)
    assert set(_CHOICES) <= set(keys)
    for key in _RANGES:
        assert keys[key] in (int, float)


def test_validate_scenario_on_programmatic_scenario() -> None:
    good = Scenario(arena=ArenaParams(width=4.0, height=3.0))
    assert isinstance(validate_scenario(good), list)
    bad = dataclasses.replace(good, radio=RadioParams(range=0.0))
    with pytest.raises(ScenarioError, match=r"^radio\.range"):
        validate_scenario(bad)


# --------------------------------------------------------------------------- #
# flat_keys
# --------------------------------------------------------------------------- #


def test_flat_keys_cover_all_fields() -> None:
    keys = flat_keys()
    assert keys["radio.range"] is float
    assert keys["swarm.n"] is int
    assert keys["radio.collisions"] is bool
    assert keys["policy"] is str
    assert keys["nest.center"] == tuple[float, float]
    assert keys["arena.obstacles"] == tuple[Obstacle, ...]
    expected = {"name", "description", "policy", "policy_params", "faults"}
    scenario = Scenario()
    for f in dataclasses.fields(Scenario):
        if dataclasses.is_dataclass(getattr(scenario, f.name)):
            expected |= {
                f"{f.name}.{g.name}" for g in dataclasses.fields(getattr(scenario, f.name))
            }
    assert set(keys) == expected
    keys.clear()  # a copy: clearing it does not affect later calls
    assert flat_keys()


# --------------------------------------------------------------------------- #
# Round trip
# --------------------------------------------------------------------------- #


def test_round_trip_default(tmp_path: Path) -> None:
    path = tmp_path / "default.toml"
    dump_scenario(Scenario(), path)
    assert load_scenario(path)[0] == Scenario()


def test_round_trip_with_obstacles_and_inf(tmp_path: Path) -> None:
    scenario = Scenario(
        name="walls",
        description='two walls, "quoted"\nand a newline',
        policy="random-walk",
        radio=RadioParams(capture=math.inf, loss=0.125, loss_model="gilbert-elliott"),
        motion=MotionParams(v0=0.1, body="particle"),
        arena=ArenaParams(
            width=4.0,
            height=3.0,
            obstacles=(
                Obstacle(((1.5, 0.0), (1.7, 0.0), (1.7, 2.0), (1.5, 2.0))),
                Obstacle(((2.5, 3.0), (2.7, 1.0), (2.9, 3.0))),
            ),
        ),
        nest=RegionParams(center=(0.5, 0.5), radius=0.25),
        target=RegionParams(center=(3.5, 2.5), radius=0.25),
    )
    validate_scenario(scenario)
    path = tmp_path / "out.toml"
    dump_scenario(scenario, path)
    text = path.read_text(encoding="utf-8")
    assert "[[arena.obstacles]]" in text
    assert "capture = inf" in text
    loaded, _ = load_scenario(path)
    assert loaded == scenario
    assert loaded.radio.capture == math.inf


def test_scenario_to_dict_is_plain() -> None:
    scenario = Scenario(arena=ArenaParams(obstacles=(Obstacle(((1, 1), (2, 1), (2, 2))),)))
    data = scenario_to_dict(scenario)
    assert data["nest"]["center"] == [0.5, 1.25]
    assert data["arena"]["obstacles"] == [{"polygon": [[1, 1], [2, 1], [2, 2]]}]
    assert data["radio"]["capture"] == math.inf
    # An empty [policy_params] is not written: a scenario without one reads as it did.
    assert set(data) == {f.name for f in dataclasses.fields(Scenario)} - {"policy_params"}
    given = scenario_to_dict(dataclasses.replace(scenario, policy_params={"hops": 3}))
    assert given["policy_params"] == {"hops": 3}

    def no_tuples(value: Any) -> bool:
        if isinstance(value, dict):
            return all(no_tuples(v) for v in value.values())
        if isinstance(value, list):
            return all(no_tuples(v) for v in value)
        return not isinstance(value, tuple)

    assert no_tuples(data)
    assert scenario_from_dict(data)[0] == scenario


def test_dump_is_valid_toml(tmp_path: Path) -> None:
    path = tmp_path / "s.toml"
    dump_scenario(Scenario(), path)
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    assert data["radio"]["range"] == 0.4


# --------------------------------------------------------------------------- #
# Warnings
# --------------------------------------------------------------------------- #


def test_table_i_step_length_warns() -> None:
    _, warnings = scenario_from_dict({})  # Table I: v0 = 0.25, tau = 1, delta = 0.4
    step = [w for w in warnings if "step length" in w]
    assert len(step) == 1
    assert "motion.v0*clock.tau" in step[0] and "radio.range" in step[0]
    assert all("\n" not in w for w in warnings)


def test_no_step_warning_inside_assumptions() -> None:
    _, warnings = scenario_from_dict({"motion": {"v0": 0.1}, "clock": {"tau": 1.0}})
    assert warnings == []


def test_region_radius_warning() -> None:
    _, warnings = scenario_from_dict({"motion": {"v0": 0.1}, "nest": {"radius": 0.15}})
    assert len(warnings) == 1 and warnings[0].startswith("nest.radius")


def test_avoidance_band_warning_only_for_discs() -> None:
    base = {"motion": {"v0": 0.1, "dt": 0.5, "sense": 0.02}}
    _, warnings = scenario_from_dict(base)
    assert any("motion.sense" in w for w in warnings)
    particle = {"motion": {**base["motion"], "body": "particle"}}
    assert scenario_from_dict(particle)[1] == []


def test_airtime_warning() -> None:
    common = {"motion": {"v0": 0.1}}
    _, warnings = scenario_from_dict({**common, "radio": {"airtime": 1.0}})
    assert any("radio.airtime" in w and "clock.tau" in w for w in warnings)
    _, warnings = scenario_from_dict({**common, "radio": {"bitrate": 32.0, "header_bits": 64}})
    assert any("radio.bitrate" in w for w in warnings)


def test_target_cut_off_from_the_nest() -> None:
    wall = [[1.4, 0.0], [1.6, 0.0], [1.6, 2.5], [1.4, 2.5]]
    with pytest.raises(ScenarioError) as exc:
        scenario_from_dict({"arena": {"obstacles": [{"polygon": wall}]}})
    assert_one_line_error(exc, "arena.obstacles", "cut the target off")


def test_body_larger_than_the_nest() -> None:
    with pytest.raises(ScenarioError) as exc:
        scenario_from_dict({"motion": {"diameter": 0.8}})
    assert_one_line_error(exc, "motion.diameter", "does not fit")


def test_swarm_size_upper_bound() -> None:
    with pytest.raises(ScenarioError) as exc:
        scenario_from_dict({"swarm": {"n": 10**20}})
    assert_one_line_error(exc, "swarm.n", "between 2")


def test_long_carrier_sense_backoff_warns() -> None:
    _, warnings = scenario_from_dict({"radio": {"csma": True, "backoff": 0.5, "max_retries": 3}})
    assert any("radio.max_retries*radio.backoff" in w for w in warnings)


def test_a_source_checkout_finds_its_built_in_scenarios():
    # A script run from the repository root imports the checkout's package
    # (the current directory comes first on sys.path), which has no
    # eventswarm.scenarios: the catalogue reads the top-level scenarios/.
    import subprocess
    import sys

    code = "from eventswarm.config.catalog import builtin_scenarios; print(sorted(builtin_scenarios()))"
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout
    assert "'paper-obstacle'" in out and "'faults-study'" in out
