"""Regenerate the key table of ``metrics.json`` in docs/outputs.md from the metric table.

Usage::

    python analysis/metric_keys.py --docs   # into the repository's docs/outputs.md
    python analysis/metric_keys.py          # into analysis-out/metric-keys/docs/outputs.md

Every key of ``metrics.json`` is a row of ``eventswarm.config.metric_keys.METRICS``
(its unit, label and meaning); this script writes them, in the order of a run's
result, between the ``<!-- metric-keys:start -->`` markers of ``docs/outputs.md``.
"""

from __future__ import annotations

import argparse

from docblock import add_output_options, doc, output_root, replace_block

from eventswarm.config.metric_keys import METRICS


def table() -> str:
    """Return the Markdown table of every key of ``metrics.json``, one row per key."""
    rows = ["| key | meaning |", "| --- | --- |"]
    rows += [f"| `{m.key}` | {m.doc} |" for m in METRICS]
    return "\n".join(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    add_output_options(ap, "metric-keys")
    path = doc(output_root(ap.parse_args()), "docs/outputs.md")
    replace_block(path, "metric-keys", table())
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
