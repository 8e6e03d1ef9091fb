"""The documented contract: every scenario key and every metrics key is documented, the generated
blocks are closed, and docs/studies.md counts the runs of every shipped study."""

from __future__ import annotations

import re

from helpers import ROOT, SCENARIOS, cli

from eventswarm.config.metric_keys import METRIC_KEYS
from eventswarm.config.params import FaultParams
from eventswarm.config.scenario import flat_keys


def test_every_scenario_key_is_documented():
    text = (ROOT / "docs" / "scenarios.md").read_text(encoding="utf-8")
    for key in flat_keys():
        if key == "arena.obstacles":
            assert "[[arena.obstacles]] polygon" in text
            continue
        if key == "faults":
            for name in FaultParams.__dataclass_fields__:
                assert f"`[[faults]] {name}`" in text, name
            continue
        assert f"`{key}`" in text, key


def test_every_metric_key_is_documented():
    text = (ROOT / "docs" / "outputs.md").read_text(encoding="utf-8")
    for key in METRIC_KEYS:
        assert f"`{key}`" in text, key


def test_every_generated_block_is_closed_once_and_named_by_a_script():
    import re

    scripts = "".join(p.read_text(encoding="utf-8") for p in (ROOT / "analysis").glob("*.py"))
    docs = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    seen = 0
    for doc in docs:
        text = doc.read_text(encoding="utf-8")
        starts = re.findall(r"<!-- ([\w-]+):start -->", text)
        ends = re.findall(r"<!-- ([\w-]+):end -->", text)
        assert starts == ends, doc.name
        assert len(set(starts)) == len(starts), doc.name
        for name in starts:
            # The analysis script that writes the block names it.
            assert f'"{name}"' in scripts, (doc.name, name)
            seen += 1
    assert seen >= 10


def test_studies_md_counts_the_runs_of_every_shipped_study(capsys):
    doc = (ROOT / "docs" / "studies.md").read_text(encoding="utf-8")
    rows = dict(re.findall(r"^\| `scenarios/([^`]+)` \| (\d+) \|", doc, flags=re.M))
    from eventswarm.studies.study import is_study_file

    shipped = sorted(p.name for p in SCENARIOS.glob("*.toml") if is_study_file(p))
    assert sorted(rows) == shipped
    for name, runs in rows.items():
        code, out, err = cli(capsys, "validate", SCENARIOS / name)
        assert code == 0, err
        assert f"(study of {runs} runs)" in out, (name, out)
