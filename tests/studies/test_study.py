"""Studies: grid and study-file expansion, run ids, and bad input (nothing is simulated here)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest
from helpers import SCENARIOS, cli

from eventswarm.cli import main
from eventswarm.config.scenario import load_scenario, scenario_to_dict
from eventswarm.studies.runs import expand, run_id
from eventswarm.studies.study import (
    StudyError,
    flatten,
    load_study,
    parse_grid,
    parse_seeds,
    study_from_args,
)

OPEN = SCENARIOS / "paper-open.toml"


def _cell(run, dotted):
    section, _, key = dotted.partition(".")
    return run.config[section][key] if key else run.config[section]


def test_grid_values_are_parsed_as_toml_or_bare_strings():
    assert parse_grid("swarm.n=10,20") == ("swarm.n", [10, 20])
    assert parse_grid("radio.loss=0, 0.5") == ("radio.loss", [0, 0.5])
    assert parse_grid("policy=self-guided,random-walk") == (
        "policy",
        ["self-guided", "random-walk"],
    )
    assert parse_grid("nest.center=[0.5, 1.0],[0.6, 1.2]") == (
        "nest.center",
        [[0.5, 1.0], [0.6, 1.2]],
    )
    assert parse_grid("radio.collisions=true,false") == ("radio.collisions", [True, False])


def test_seeds_are_a_count_or_a_list():
    assert parse_seeds("3") == (0, 1, 2)
    assert parse_seeds(2) == (0, 1)
    assert parse_seeds("3,7,11") == (3, 7, 11)
    assert parse_seeds("7,") == (7,)
    assert parse_seeds([4, 1]) == (4, 1)
    for bad in ("0", 0, [], "a", "1,1", [-1], True):
        with pytest.raises(StudyError, match="seeds"):
            parse_seeds(bad)


def test_command_line_grids_are_a_product_with_the_same_seeds_at_every_point():
    study = study_from_args(
        OPEN, ["swarm.n=10,20,30", "policy=self-guided,random-walk"], "3,5", ["radio.loss=0.2"]
    )
    runs, _ = expand(study)
    assert len(runs) == 3 * 2 * 2
    points = {(r.point["swarm.n"], r.point["policy"]) for r in runs}
    assert points == {(n, p) for n in (10, 20, 30) for p in ("self-guided", "random-walk")}
    for r in runs:
        # The resolved configuration carries the point's values and the --set of every run.
        assert _cell(r, "swarm.n") == r.point["swarm.n"]
        assert r.config["policy"] == r.point["policy"]
        assert _cell(r, "radio.loss") == 0.2
        assert r.config["name"] == "paper-open"
    for point in points:
        seeds = sorted(r.seed for r in runs if (r.point["swarm.n"], r.point["policy"]) == point)
        assert seeds == [3, 5]
    ids = [r.run_id for r in runs]
    assert len(set(ids)) == len(ids)
    assert "swarm.n=20_policy=random-walk_seed=5" in ids
    # Expansion is deterministic: the same ids in the same order.
    assert [r.run_id for r in expand(study)[0]] == ids


def test_a_grid_value_wins_over_set_like_a_later_override():
    runs, _ = expand(
        study_from_args(OPEN, ["radio.loss=0.1,0.3"], 1, ["radio.loss=0.9", "swarm.n=12"])
    )
    assert sorted(_cell(r, "radio.loss") for r in runs) == [0.1, 0.3]
    assert all(_cell(r, "swarm.n") == 12 for r in runs)


def test_no_grid_is_one_point_per_seed():
    runs, _ = expand(study_from_args(OPEN, [], 2))
    assert [r.run_id for r in runs] == ["seed=0", "seed=1"]
    assert all(r.point == {} for r in runs)


def test_run_ids_of_lists_are_short_labels_with_distinct_digests():
    runs, _ = expand(study_from_args(OPEN, ["nest.center=[0.45, 1.25],[0.5, 1.25]"], 1))
    ids = [r.run_id for r in runs]
    assert len(set(ids)) == 2
    assert ids[0].startswith("nest.center=0.45-1.25-h") and ids[1].startswith("nest.center=0.5-")
    assert run_id({"swarm.n": 49, "radio.loss": 0.1}, 3) == "swarm.n=49_radio.loss=0.1_seed=3"


def test_a_study_file_is_the_union_of_its_grids(tmp_path):
    (tmp_path / "sc").mkdir()
    (tmp_path / "sc" / "base.toml").write_text(OPEN.read_text())
    study_file = tmp_path / "study.toml"
    study_file.write_text(
        """
[study]
scenario = "sc/base.toml"
seeds = [1, 2]
set = { "swarm.n" = 14, run = { duration = 30.0 } }

[[study.grid]]
label = "loss"
"radio.loss" = [0.0, 0.1, 0.3]

[[study.grid]]
label = "airtime"
radio.airtime = [0.001, 0.01]
radio.collisions = [true]
"""
    )
    study = load_study(study_file)
    runs, _ = expand(study)
    assert len(runs) == (3 + 2 * 1) * 2
    assert [list(g) for g in study.grids] == [["radio.loss"], ["radio.airtime", "radio.collisions"]]
    loss = [r for r in runs if r.grid == "loss"]
    air = [r for r in runs if r.grid == "airtime"]
    assert sorted({_cell(r, "radio.loss") for r in loss}) == [0.0, 0.1, 0.3]
    assert all(_cell(r, "radio.collisions") is False for r in loss)
    assert {(_cell(r, "radio.airtime"), _cell(r, "radio.collisions")) for r in air} == {
        (0.001, True),
        (0.01, True),
    }
    assert all(_cell(r, "swarm.n") == 14 and _cell(r, "run.duration") == 30.0 for r in runs)


def test_several_scenarios_are_a_scenario_axis(tmp_path):
    study_file = tmp_path / "s.toml"
    study_file.write_text(
        f"""
[study]
scenario = ["{OPEN}", "{SCENARIOS / "paper-obstacle.toml"}"]
seeds = 1
[[study.grid]]
"swarm.n" = [10, 20]
"""
    )
    runs, _ = expand(load_study(study_file))
    assert [r.run_id for r in runs] == [
        "paper-open_swarm.n=10_seed=0",
        "paper-open_swarm.n=20_seed=0",
        "paper-obstacle_swarm.n=10_seed=0",
        "paper-obstacle_swarm.n=20_seed=0",
    ]
    assert [len(r.config["arena"]["obstacles"]) for r in runs] == [0, 0, 1, 1]


def test_the_shipped_studies_expand_to_their_documented_size():
    paper, _ = expand(load_study(SCENARIOS / "paper-study.toml"))
    assert len(paper) == 2 * 10 * 2 * 12
    ns = sorted({_cell(r, "swarm.n") for r in paper})
    assert ns == list(range(49, 158, 12))
    assert {r.config["policy"] for r in paper} == {"self-guided", "random-walk"}
    assert {_cell(r, "run.duration") for r in paper} == {400.0}
    robust, _ = expand(load_study(SCENARIOS / "robustness-study.toml"))
    assert {r.grid for r in robust} == {"loss", "airtime"}
    assert all(_cell(r, "radio.collisions") for r in robust if r.grid == "airtime")


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--grid", "radio.lose=0.1,0.2"], "radio.lose"),
        (["--grid", "swarm.n=10,abc"], "swarm.n"),
        (["--grid", "radio.collisions=1,0"], "radio.collisions"),
        (["--grid", "swarm.n="], "swarm.n"),
        (["--grid", "swarm.n"], "swarm.n"),
        (["--seeds", "0"], "seeds"),
        (["--seeds", "x"], "seeds"),
        (["--grid", "radio.loss=0.1,2.0"], "radio.loss"),
        (["--set", "radio.range=-1"], "radio.range"),
    ],
)
def test_bad_sweeps_get_a_one_line_error_and_status_2(capsys, tmp_path, args, needle):
    out_dir = tmp_path / "sweep"
    code, _, err = cli(capsys, "sweep", str(OPEN), "--out", str(out_dir), "--no-progress", *args)
    assert code == 2
    lines = [line for line in err.splitlines() if "warning" not in line]
    assert len(lines) == 1 and lines[0].startswith("eventswarm: error: "), err
    assert needle in lines[0]
    assert "Traceback" not in err
    assert not out_dir.exists()


def test_a_study_file_rejects_grids_on_the_command_line(capsys, tmp_path):
    code, _, err = cli(
        capsys,
        "sweep",
        str(SCENARIOS / "robustness-study.toml"),
        "--out",
        str(tmp_path / "d"),
        "--grid",
        "swarm.n=1,2",
    )
    assert code == 2 and "--grid" in err


@pytest.mark.parametrize(
    ("body", "needle"),
    [
        ('[study]\nscenario = "paper-open.toml"\n', "seeds"),
        ("[study]\nseeds = 2\n", "scenario"),
        (
            '[study]\nscenario = "paper-open.toml"\nseeds = 2\n[[study.grid]]\n"swarm.n" = []\n',
            "empty",
        ),
        (
            '[study]\nscenario = "paper-open.toml"\nseeds = 2\n[[study.grid]]\n"swarm.nn" = [1]\n',
            "swarm.nn",
        ),
        ('[study]\nscenario = "paper-open.toml"\nseeds = 2\nextra = 1\n', "study.extra"),
        ('[study]\nscenario = "nowhere.toml"\nseeds = 2\n', "nowhere.toml"),
    ],
)
def test_bad_study_files(tmp_path, body, needle):
    path = tmp_path / "s.toml"
    (tmp_path / "paper-open.toml").write_text(OPEN.read_text())
    path.write_text(body)
    with pytest.raises(StudyError, match=needle.replace(".", r"\.")):
        expand(load_study(path))


def test_validate_checks_every_run_of_a_study_file(capsys):
    code, out, _ = cli(capsys, "validate", str(SCENARIOS / "paper-study.toml"))
    assert code == 0 and "ok (study of 480 runs)" in out
    code, _, err = cli(
        capsys, "validate", str(SCENARIOS / "robustness-study.toml"), "--set", "swarm.n=-3"
    )
    assert code == 2 and "swarm.n" in err


def test_a_point_that_two_grids_share_is_run_once(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(
        f'[study]\nscenario = "{OPEN}"\nseeds = 2\n'
        '[[study.grid]]\nlabel = "a"\n"radio.loss" = [0.0, 0.1]\n'
        '[[study.grid]]\nlabel = "b"\n"radio.loss" = [0.1, 0.3]\n'
    )
    runs, _ = expand(load_study(path))
    assert [(r.grid, r.point["radio.loss"], r.seed) for r in runs] == [
        ("a", 0.0, 0),
        ("a", 0.0, 1),
        ("a", 0.1, 0),
        ("a", 0.1, 1),
        ("b", 0.3, 0),
        ("b", 0.3, 1),
    ]


def test_a_shipped_study_is_found_by_name_from_any_directory(tmp_path, monkeypatch):
    from eventswarm.config.catalog import builtin_scenarios, describe
    from eventswarm.studies.study import load_study

    monkeypatch.chdir(tmp_path)
    st = load_study("paper-study")
    assert [p.name for p in st.scenarios] == ["paper-open.toml", "paper-obstacle.toml"]
    assert len(st.seeds) == 12
    listed = builtin_scenarios()
    assert describe(listed["paper-study"]).startswith("study")
    assert not describe(listed["paper-obstacle"]).startswith("study")
    # A file in the working directory still wins over the built-in of that name.
    (tmp_path / "paper-study").write_text('[study]\nscenario = "x.toml"\nseeds = 1\n')
    assert [p.name for p in load_study("paper-study").scenarios] == ["x.toml"]


@pytest.mark.parametrize(
    "name", ["paper-study", "robustness-study", "extensions-study", "faults-study"]
)
def test_every_run_of_a_shipped_study_resolves_to_its_grid_values(name):
    from eventswarm.studies.runs import expand
    from eventswarm.studies.study import flatten, load_study

    runs, _ = expand(load_study(name))
    assert runs
    for run in runs:
        resolved = flatten(run.config)
        for key, value in run.point.items():
            if key == "faults":
                # Every key a fault table gives, and only those faults.
                assert len(resolved[key]) == len(value), run.run_id
                for got, want in zip(resolved[key], value, strict=True):
                    assert {k: got[k] for k in want} == want, run.run_id
            elif key != "scenario":
                assert resolved[key] == value, (run.run_id, key)


@pytest.mark.parametrize(
    "value",
    [
        [
            {
                "kind": "blackout",
                "at": 200.0,
                "until": 220.0,
                "polygon": [[1.0, 0.0], [2.0, 0.0], [2.0, 2.5]],
            }
        ],
        [],
        [0.5, 1.25],
        "two words",
        {"a.b": 1, "c": [True, False]},
        -3,
    ],
)
def test_a_grid_value_survives_its_override_text(value):
    # What `--set KEY=VALUE` reads a value with.
    from eventswarm.config.convert import parse_value as _parse_value
    from eventswarm.studies.study import toml_text

    assert _parse_value(toml_text(value)) == value


def test_a_built_in_scenario_is_swept_by_name_from_any_directory(tmp_path, monkeypatch):
    from eventswarm.studies.runs import expand
    from eventswarm.studies.study import study_from_args

    monkeypatch.chdir(tmp_path)
    st = study_from_args("paper-open", ["swarm.n=12,14"], "2", [])
    assert [p.name for p in st.scenarios] == ["paper-open.toml"]
    runs, _ = expand(st)
    assert sorted((r.point["swarm.n"], r.seed) for r in runs) == [
        (12, 0),
        (12, 1),
        (14, 0),
        (14, 1),
    ]


def _call(capsys, *argv: str) -> tuple[int, str, list[str]]:
    with pytest.raises(SystemExit) as exc:
        main(list(argv))
    out, err = capsys.readouterr()
    return (
        int(exc.value.code),
        out,
        [line for line in err.splitlines() if "warning: out" not in line],
    )


def _two_scenarios(tmp_path: Path, first: str, second: str) -> Path:
    text = OPEN.read_text()
    for file, name in (("a.toml", first), ("b.toml", second)):
        (tmp_path / file).write_text(text.replace('name = "paper-open"', f'name = "{name}"', 1))
    study = tmp_path / "study.toml"
    study.write_text(
        '[study]\nscenario = ["a.toml", "b.toml"]\nseeds = 1\n'
        'set = { "swarm.n" = 10, "run.duration" = 10 }\n'
    )
    return study


def test_two_scenarios_of_one_name_are_refused_in_one_line(capsys, tmp_path):
    study = _two_scenarios(tmp_path, "same", "same")
    for argv in (["validate", str(study)], ["sweep", str(study), "--out", str(tmp_path / "o")]):
        code, out, err = _call(capsys, *argv)
        assert code == 2 and out == "" and len(err) == 1, err
        assert "a.toml and" in err[0] and "b.toml are both named 'same'" in err[0]
    assert not (tmp_path / "o").exists()


TINY = ["--set", "swarm.n=10", "--set", "run.duration=10", "--no-progress"]


def _call_without_warnings(capsys, *argv: str) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exc:
        main(list(argv))
    out, err = capsys.readouterr()
    err = "".join(line for line in err.splitlines(True) if "warning:" not in line)
    return int(exc.value.code), out, err


def test_a_run_id_of_many_grid_keys_fits_a_file_name(capsys, tmp_path):
    sc, _ = load_scenario(str(OPEN))
    values = flatten(scenario_to_dict(sc))
    prefixes = ("radio.", "algorithm.", "clock.")
    keys = [k for k, v in values.items() if isinstance(v, float) and k.startswith(prefixes)][:14]
    grid = [f"--grid={k}={values[k]!r}" for k in keys]
    point = {k: values[k] for k in keys}
    assert len(keys) == 14 and len(run_id(point, 0)) <= 200
    assert len("_".join(f"{k}={v!r}" for k, v in point.items())) > 255, "the test needs a long id"
    out = tmp_path / "study"
    args = ["sweep", str(OPEN), *TINY, *grid, "--out", str(out), "--workers", "1"]
    code, text, err = _call_without_warnings(capsys, *args)
    assert code == 0, err
    (run_dir,) = (out / "runs").iterdir()
    assert run_dir.name.endswith("_seed=0") and len(run_dir.name.encode()) <= 200
    assert pd.read_parquet(out / "results.parquet")["status"].tolist() == ["ok"]
    code, text, err = _call_without_warnings(capsys, *args)
    assert code == 0 and "1 already done, 0 run now" in text


def test_fault_values_get_short_labels_in_run_ids(fault_sweep):
    runs = sorted(p.name for p in (fault_sweep / "runs").iterdir())
    assert len(runs) == 4
    assert [r for r in runs if r.startswith("faults=none-h")], runs
    killed = [r for r in runs if r.startswith("faults=kill-beacons-at15-share0.5-h")]
    assert len(killed) == 2, runs


def test_grid_suggests_the_key_as_set_does(capsys, tmp_path):
    code, _, set_err = cli(capsys, "validate", str(OPEN), "--set", "n_robots=10")
    assert code == 2 and "did you mean 'swarm.n'?" in set_err
    code, _, err = cli(
        capsys, "sweep", str(OPEN), "--grid", "n_robots=10,20", "--out", str(tmp_path / "s")
    )
    assert code == 2 and "unknown key 'n_robots' (did you mean 'swarm.n'?)" in err
    assert err.count("\n") == 1 and "Traceback" not in err
    code, _, err = cli(capsys, "sweep", str(OPEN), "--grid", "radio.los=0,0.1", "--out", "x")
    assert code == 2 and "did you mean 'radio.loss'?" in err
