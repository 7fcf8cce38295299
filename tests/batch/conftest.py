"""Six short simulated recordings for the batch tests: four MEMS walks (one with six fixes, so auto
cross-validates), a thesis-board walk read with --rate, and a copy of a walk with one line broken."""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from navinterp.sim import presets

DURATION_S = 20.0
BROKEN_LINE = 41  # the malformed copy's line whose accelerometer x is not a number


@dataclass(frozen=True)
class Walks:
    root: Path
    manifest: Path
    board_rate_hz: float


def _simulate(preset: str, seed: int, out: Path) -> Path:
    res = presets.run(presets.scenario(preset, DURATION_S), seed)
    presets.write(res, out)
    return out


def _six_fixes(folder: Path) -> Path:
    """Fixes at 0, 4, 8, 12, 16 s and the end from the walk's truth (σ 5 cm)."""
    truth = np.loadtxt(folder / "truth.csv", delimiter=",", skiprows=1)
    rows = [truth[np.argmin(np.abs(truth[:, 0] - t))] for t in (0.0, 4.0, 8.0, 12.0, 16.0, DURATION_S)]
    path = folder / "fixes6.csv"
    path.write_text("t[s],x[m],y[m],z[m],sigma[m]\n" + "".join(
        ",".join(repr(float(v)) for v in r[:4]) + ",0.05\n" for r in rows), encoding="utf-8")
    return path


@pytest.fixture(scope="session")
def walks(tmp_path_factory) -> Walks:
    root = tmp_path_factory.mktemp("walks")
    for k in (1, 2, 3, 4):
        _simulate("thesis-walk-mems", k, root / f"walk{k}")
    _six_fixes(root / "walk4")
    _simulate("thesis-walk", 5, root / "board5")
    broken = root / "broken"
    shutil.copytree(root / "walk1", broken)
    lines = (broken / "imu.csv").read_text(encoding="utf-8").splitlines(keepends=True)
    fields = lines[BROKEN_LINE - 1].split(",")
    fields[1] = "0.1x"
    lines[BROKEN_LINE - 1] = ",".join(fields)
    (broken / "imu.csv").write_text("".join(lines), encoding="utf-8")
    rate = presets.scenario("thesis-walk", DURATION_S).rate_hz
    manifest = root / "walks.csv"
    manifest.write_text(
        "# six recordings; paths relative to this file\n"
        "recording,fixes,method,options\n"
        "walk1/imu.csv,walk1/fixes.csv,,\n"
        "walk2/imu.csv,walk2/fixes.csv,auto,--fix-sigma 0.05\n"
        "broken/imu.csv,broken/fixes.csv,,\n"
        "walk3/imu.csv,walk3/fixes.csv,free-strapdown,\n"
        "walk4/imu.csv,walk4/fixes6.csv,,\n"
        f"board5/board.log,board5/fixes.csv,,--rate {rate!r}\n", encoding="utf-8")
    return Walks(root, manifest, rate)
