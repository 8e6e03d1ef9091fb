"""The documented contract: every scenario key and every metrics key is documented."""

from __future__ import annotations

from conftest import ROOT

from eventswarm.params import FaultParams
from eventswarm.run import METRIC_KEYS
from eventswarm.scenario import flat_keys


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
