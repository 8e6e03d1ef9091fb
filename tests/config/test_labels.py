"""The label and unit of every metric (``eventswarm/config/labels.py``) agree with ``docs/outputs.md``."""

from __future__ import annotations

import re

from helpers import ROOT


def test_every_label_unit_agrees_with_docs_outputs():
    from eventswarm.config.labels import LABELS
    from eventswarm.config.metric_keys import METRIC_KEYS

    doc = (ROOT / "docs" / "outputs.md").read_text(encoding="utf-8")
    metrics_part = doc.split("## `metrics.json`")[1].split("\n## ")[0]
    series_part = doc.split("## `timeseries.parquet`")[1].split("\n## ")[0]
    rows: dict[str, str] = {}
    for part in (metrics_part, series_part):
        for line in part.splitlines():
            m = re.match(r"\| (`[^|]+`) \| (.*) \|$", line)
            if m:
                for key in re.findall(r"`([^`]+)`", m[1]):
                    rows[key] = m[2]
    for key in METRIC_KEYS:
        if key in ("seed", "seed_entropy", "scenario", "policy", "n", "duration"):
            continue
        assert key in LABELS, f"{key}: no label"
    for key, (_name, unit) in LABELS.items():
        if key not in rows:
            continue  # a scenario key (docs/scenarios.md)
        units = re.findall(r"\[([^\]\s,][^\],]*)\]", rows[key])
        if unit:
            assert unit in units, f"{key}: unit {unit!r}, docs/outputs.md says {units}"
        elif key != "entropy_normalised":  # its row also gives the raw entropy's unit
            assert not units, f"{key}: no unit, docs/outputs.md says {units}"
