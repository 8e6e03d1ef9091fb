"""`graph` and `animate` on a damaged run directory: one line and exit 2, never a traceback."""

from __future__ import annotations

import shutil

import pytest
from helpers import SCENARIOS

from eventswarm.cli import main

OPEN = str(SCENARIOS / "paper-open.toml")


def _call(capsys, *argv: str) -> tuple[int, str, list[str]]:
    with pytest.raises(SystemExit) as exc:
        main(list(argv))
    out, err = capsys.readouterr()
    return int(exc.value.code), out, [line for line in err.splitlines() if "warning:" not in line]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "run"
    with pytest.raises(SystemExit) as exc:
        main(
            [
                "run",
                OPEN,
                "--set",
                "swarm.n=10",
                "--set",
                "run.duration=20",
                "--out",
                str(out),
                "--no-picture",
                "--no-progress",
            ]
        )
    assert exc.value.code == 0
    return out


@pytest.mark.parametrize("name", ["snapshots.npz", "beacons.parquet", "metrics.json"])
@pytest.mark.parametrize("manifest", [True, False])
def test_a_truncated_file_is_one_line(capsys, tmp_path, run_dir, name, manifest):
    damaged = tmp_path / "damaged"
    shutil.copytree(run_dir, damaged)
    data = (damaged / name).read_bytes()
    (damaged / name).write_bytes(data[: len(data) // 2])
    if not manifest:  # a run directory from before manifests: the readers' own errors
        (damaged / "manifest.json").unlink()
    for argv in (
        ["graph", str(damaged)],
        ["animate", str(damaged), "--out", str(tmp_path / "a.gif")],
    ):
        code, out, err = _call(capsys, *argv)
        assert code == 2 and out == "" and len(err) == 1, err
        assert err[0].startswith(f"eventswarm: error: {damaged}") and name in err[0] or not manifest
    assert not (tmp_path / "a.gif").exists()
