"""Recordings with gaps are solved piece by piece (`navinterp.estimate.gaps`, issue 14): two
simulated thesis walks (MEMS IMU, fixes at 0 s, 16 s and the end of each) logged into one recording
with hours between them. Integrated across the gap the path is wrong by metres (free-strapdown) or
by thousands of kilometres (the smoother); split there, each piece is as good as a walk on its own."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from simulated import max_horizontal_error, read_back

import navinterp
from navinterp.estimate import gaps
from navinterp.model import Channel, Fixes, Recording


def _walk(seed: int):
    res, rec, fixes = read_back("thesis-walk-mems", seed)
    return rec, fixes, res.truth.p


def _logged_together(gap_s=10800.0, walks=2, fixes_in=None):
    """`walks` simulated walks in one recording, `gap_s` apart, each 30 m east of the one before;
    `fixes_in`: the walks whose fixes are given (default all)."""
    recs, fts, fps, fss, truths = [], [], [], [], []
    offset = 0.0
    for k in range(walks):
        rec, fx, truth = _walk(k + 1)
        shift = np.array([30.0 * k, 0.0, 0.0])
        recs.append((rec.t + offset, rec))
        if fixes_in is None or k in fixes_in:
            fts.append(fx.t + offset)
            fps.append(fx.position + shift)
            fss.append(fx.sigma)
        truths.append(truth + shift)
        offset += rec.t[-1] + gap_s
    first = recs[0][1]
    channels = {name: Channel(name, np.concatenate([r[name].data for _, r in recs]), c.unit, c.axes)
                for name, c in first.channels.items()}
    rec = Recording(np.concatenate([t for t, _ in recs]), channels, {"source": "two walks logged together"})
    return rec, Fixes(np.concatenate(fts), np.concatenate(fps), np.concatenate(fss)), np.concatenate(truths)


@pytest.mark.parametrize("method", ["free-strapdown", "smoother", "auto"])
def test_a_three_hour_gap_splits_the_recording(method):
    rec, fixes, truth = _logged_together()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sol = navinterp.interpolate(rec, fixes, method)
    assert [p["samples"] for p in sol.metadata["pieces"]] == [3800, 3800]
    assert any("solved in 2 pieces" in n for n in sol.notes), sol.notes
    assert not any(n.startswith("warning: 1 gap") for n in sol.notes)  # not integrated across
    assert max_horizontal_error(sol, truth, skip_nan=False) < 0.3, sol.summary()
    assert np.isfinite(sol.residuals).all()


def test_integrated_across_the_gap_the_smoother_is_lost(monkeypatch):
    """What the split prevents (the check above would fail without it)."""
    rec, fixes, truth = _logged_together()
    monkeypatch.setattr(gaps, "SPLIT_GAP_S", np.inf)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sol = navinterp.interpolate(rec, fixes, "smoother")
    assert "pieces" not in sol.metadata
    assert any(n.startswith("warning: 1 gap") for n in sol.notes)
    assert max_horizontal_error(sol, truth, skip_nan=False) > 100.0


def test_a_piece_without_a_fix_is_unknown_not_invented(tmp_path):
    rec, fixes, truth = _logged_together(gap_s=600.0, walks=3, fixes_in=(0, 2))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sol = navinterp.interpolate(rec, fixes, "free-strapdown")
    middle = slice(3800, 7600)
    assert np.isnan(sol.position[middle]).all() and np.isnan(sol.position_sigma[middle]).all()
    assert any("piece 2" in n and "no fix" in n for n in sol.notes), sol.notes
    assert [p["method"] for p in sol.metadata["pieces"]] == ["free-strapdown", None, "free-strapdown"]
    known = np.isfinite(sol.position[:, 0])
    assert known.sum() == 7600 and max_horizontal_error(sol, truth, known, skip_nan=False) < 0.3
    # the parameters of both solved pieces are kept, told apart by their piece
    assert {"@piece1", "@piece3"} <= {name[name.index("@"):] for name in sol.parameters}
    out = tmp_path / "out"
    written = sol.write(out)  # NaN rows are written as such, not dropped
    assert any(p.name == "path.csv" for p in written)
    rows = [r for r in (out / "path.csv").read_text().splitlines() if not r.startswith("#")]
    assert len(rows) == 1 + len(rec.t)  # the header and every sample


def test_a_named_method_that_cannot_run_on_a_piece_gives_it_to_auto():
    rec, fixes, truth = _logged_together()
    keep = np.ones(len(fixes), dtype=bool)
    keep[4:] = False  # the second walk keeps its first fix only: free-strapdown needs 3 times
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sol = navinterp.interpolate(rec, fixes.select(keep), "free-strapdown")
    assert sol.metadata["pieces"][0]["method"] == "free-strapdown"
    assert sol.metadata["pieces"][1]["method"] != "free-strapdown"
    assert any("piece 2" in n and "free-strapdown cannot run" in n and "auto solved this piece" in n
               for n in sol.notes), sol.notes
    assert max_horizontal_error(sol, truth, slice(0, 3800), skip_nan=False) < 0.3


def test_a_short_gap_stays_inside_its_piece():
    rec, fixes, _ = _walk(1)
    keep = np.ones(len(rec.t), dtype=bool)
    keep[1000:1050] = False  # 0.5 s of samples lost: integrated across, with the warning
    short = rec.select(np.flatnonzero(keep))
    assert gaps.split_points(short.t).size == 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sol = navinterp.interpolate(short, fixes, "free-strapdown")
    assert "pieces" not in sol.metadata
    assert any(n.startswith("warning: 1 gap") for n in sol.notes)
