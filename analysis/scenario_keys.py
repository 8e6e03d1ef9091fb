"""Regenerate the key table of docs/scenarios.md from eventswarm/params.py.

Usage::

    python analysis/scenario_keys.py --docs   # into the repository's docs/scenarios.md
    python analysis/scenario_keys.py          # into analysis-out/scenario-keys/docs/scenarios.md

Every scenario key is a field of a dataclass in ``params.py`` whose trailing
comment gives its meaning, paper symbol and unit; this script writes them
between the ``<!-- keys -->`` markers of ``docs/scenarios.md``.
"""

from __future__ import annotations

import argparse
import dataclasses
import re
from pathlib import Path

from docblock import add_output_options, doc, output_root

from eventswarm.config import params

ROOT = Path(__file__).resolve().parent.parent
FIELD = re.compile(r"^    (\w+): [^=#]+?(?:= (.+?))?\s+# (.+)$")


def _logical_lines(text: str) -> list[str]:
    """The lines of a source file, with a field that the formatter wrapped joined back into one."""
    out: list[str] = []
    lines = text.splitlines()
    k = 0
    while k < len(lines):
        line = lines[k]
        code = line.split("#", 1)[0]
        depth = sum(code.count(c) for c in "([{") - sum(code.count(c) for c in ")]}")
        while depth > 0 and k + 1 < len(lines):
            k += 1
            more = lines[k].strip()
            line = (
                f"{line.rstrip()} {more}"
                if not line.rstrip().endswith(("[", "("))
                else line.rstrip() + more
            )
            part = more.split("#", 1)[0]
            depth += sum(part.count(c) for c in "([{") - sum(part.count(c) for c in ")]}")
        out.append(line)
        k += 1
    return out


def comments() -> dict[str, dict[str, tuple[str, str]]]:
    """Map class name → field → (default as written, comment)."""
    out: dict[str, dict[str, tuple[str, str]]] = {}
    current = None
    for line in _logical_lines(Path(params.__file__).read_text(encoding="utf-8")):
        if line.startswith("class "):
            current = line.split()[1].split("(")[0].rstrip(":")
            out[current] = {}
        elif current and (m := FIELD.match(line)):
            out[current][m.group(1)] = (m.group(2), m.group(3))
    return out


def table() -> str:
    notes = comments()
    rows = ["| key | default | meaning |", "| --- | --- | --- |"]
    for f in dataclasses.fields(params.Scenario):
        if f.name in ("name", "description", "policy", "policy_params"):
            default = "{}" if f.name == "policy_params" else repr(f.default).replace("'", '"')
            meaning = {
                "name": "name of the scenario (default: the file name)",
                "description": "free text",
                "policy": '"self-guided" (the paper) \\| "random-walk" (baseline) \\| "static" (channel studies) '
                '\\| a controller\'s import path `"module:Class"` \\| the name of an installed '
                "package's entry point (group `eventswarm.controllers`); see "
                "[controllers.md](controllers.md)",
                "policy_params": "the controller's own parameters, a table `[policy_params]` of "
                "the names it declares (`policy_params.<name>` in `--set` and `--grid`), each "
                "checked against its declared type and bounds ([controllers.md](controllers.md)); "
                "the built-in policies declare none",
            }[f.name]
            rows.append(f"| `{f.name}` | `{default}` | {meaning} |")
    for f in dataclasses.fields(params.Scenario):
        cls = getattr(params, str(f.type), None)
        if cls is None or not dataclasses.is_dataclass(cls):
            continue
        section = notes[cls.__name__]
        instance = getattr(params.Scenario(), f.name)
        for g in dataclasses.fields(cls):
            value = getattr(instance, g.name)
            if g.name == "obstacles":
                rows.append(
                    f"| `[[{f.name}.obstacles]] polygon` | none | list of `[x, y]` vertices of a simple polygon [m], one table per obstacle |"
                )
                continue
            default = _toml(value)
            meaning = section.get(g.name, ("", ""))[1].replace("|", "\\|")
            rows.append(f"| `{f.name}.{g.name}` | `{default}` | {meaning} |")
    faults = notes["FaultParams"]
    for g in dataclasses.fields(params.FaultParams):
        default = "required" if g.default is dataclasses.MISSING else f"`{_toml(g.default)}`"
        meaning = faults.get(g.name, ("", ""))[1].replace("|", "\\|")
        rows.append(f"| `[[faults]] {g.name}` | {default} | {meaning} |")
    return "\n".join(rows)


def _toml(value: object) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, tuple):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, float) and value == float("inf"):
        return "inf"
    return str(value)


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    add_output_options(ap, "scenario-keys")
    path = doc(output_root(ap.parse_args()), "docs/scenarios.md")
    text = path.read_text(encoding="utf-8")
    start, end = "<!-- keys -->", "<!-- /keys -->"
    head, rest = text.split(start)
    _, tail = rest.split(end)
    path.write_text(f"{head}{start}\n{table()}\n{end}{tail}", encoding="utf-8")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
