"""Where an analysis script writes, and generated text between ``<!-- NAME:start -->`` and ``<!-- NAME:end -->``.

Every script that updates the repository's documentation (figures in
``docs/img``, tables in ``docs/data``, blocks of ``docs/*.md`` and
``README.md``) writes there only with ``--docs``. Without it, it writes the same
files into an output directory (``--out-dir``, default
``analysis-out/<script>``) laid out like the repository (``docs/img``,
``docs/data``, ``docs/<page>.md``, ``README.md``; a page is copied there from
the repository before its blocks are replaced), and prints where:
:func:`add_output_options` and :func:`output_root`.
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

__all__ = ["ROOT", "add_output_options", "doc", "output_root", "replace_block"]


def add_output_options(parser: argparse.ArgumentParser, name: str) -> None:
    """Add ``--docs`` and ``--out-dir`` to the parser of the script ``name``."""
    parser.add_argument(
        "--docs",
        action="store_true",
        help="write into the repository's docs/ (and README.md): the published figures, "
        "tables and blocks [off: into --out-dir]",
    )
    parser.add_argument(
        "--out-dir",
        type=Path,
        default=Path("analysis-out") / name,
        help=f"where the files go without --docs, laid out like the repository "
        f"[analysis-out/{name}]",
    )


def output_root(args: argparse.Namespace) -> Path:
    """Return the root the script writes under (the repository with ``--docs``), and say which.

    The directories ``docs/img`` and ``docs/data`` exist under it on return.
    """
    root = ROOT if args.docs else Path(args.out_dir).resolve()
    for sub in ("img", "data"):
        (root / "docs" / sub).mkdir(parents=True, exist_ok=True)
    where = "the repository's docs/" if args.docs else f"{root}/ (--docs writes into docs/)"
    print(f"writing into {where}", flush=True)
    return root


def doc(root: Path, relative: str) -> Path:
    """Return ``root/relative``, a page to update; outside the repository, copied from it first."""
    path = root / relative
    if not path.exists() and root != ROOT:
        path.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(ROOT / relative, path)
    return path


def replace_block(path: Path, name: str, text: str) -> None:
    """Replace the block ``name`` of ``path`` by ``text`` (the markers stay)."""
    start, end = f"<!-- {name}:start -->", f"<!-- {name}:end -->"
    doc = path.read_text(encoding="utf-8")
    if start not in doc or end not in doc:
        raise SystemExit(f"{path}: no block {start} … {end}")
    head, rest = doc.split(start, 1)
    _, tail = rest.split(end, 1)
    path.write_text(f"{head}{start}\n{text.rstrip()}\n{end}{tail}", encoding="utf-8")
