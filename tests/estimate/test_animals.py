"""Animal tags (issue 15): a speed channel with gaps, the depth-rate speed, the horizontal speed,
z from depth, one speed per segment for parallel-heading, --speed and --declination on `run`. On
the simulated whale dive (navinterp.sim.presets.ANIMAL_PRESETS, truth known) and files the tests
write."""

from __future__ import annotations

import csv

import numpy as np
import pytest

import navinterp
from navinterp.cli import run
from navinterp.estimate.animal_speed import MAX_INTERPOLATED_GAP_S, depth_rate_speed, fill_gaps, pitch
from navinterp.estimate.methods import interpolate
from navinterp.export import write_fixes, write_recording
from navinterp.model import Channel, Recording
from navinterp.sim.presets import ANIMAL_PRESETS


@pytest.fixture(scope="module")
def dive():
    return ANIMAL_PRESETS["whale-dive"](0, duration_s=3600.0)


def _withheld(sim, rec, method, **opts):
    """Horizontal error (m) at each interior fix withheld in turn, against the truth."""
    fx = sim.fixes
    out = []
    for k in range(1, len(fx) - 1):
        keep = np.ones(len(fx), bool)
        keep[k] = False
        sol = interpolate(rec, fx.select(keep), method, **opts)
        assert np.isfinite(sol.position[:, :2]).all()
        truth = sim.truth_p[np.searchsorted(rec.t, fx.t[k]), :2]
        out.append(float(np.hypot(*(sol.position_at([fx.t[k]])[0, :2] - truth))))
    return np.array(out)


def test_pitch_and_depth_rate_speed_against_the_truth(dive):
    rec = dive.recording
    p = pitch(rec)
    assert np.degrees(np.percentile(np.abs(p - dive.pitch), 90)) < 1.0
    s = depth_rate_speed(rec)
    ok = np.isfinite(s)
    # defined on the steep descents and ascents only (|pitch| ≥ 20°, below 1 m), there within a few %
    assert 0.2 < ok.mean() < 0.7
    assert np.all(np.abs(dive.pitch[ok]) > np.radians(15.0))
    assert not ok[np.abs(dive.pitch) < np.radians(10.0)].any()
    rel = s[ok] / dive.speed[ok] - 1
    assert abs(np.median(rel)) < 0.01 and np.percentile(np.abs(rel), 90) < 0.05


def test_fill_gaps_interpolates_short_spans_and_bridges_long_ones():
    t = np.arange(0.0, 100.0, 0.5)
    u = np.full(len(t), 2.0)
    u[:20] = 1.0  # median 2
    u[40:44] = np.nan  # 2 s: interpolated
    u[100:160] = np.nan  # 30 s: bridged
    bridge = np.full(len(t), np.nan)
    bridge[120:130] = 5.0
    out, notes, bridged = fill_gaps(t, u, "speed channel 'speed'", bridge)
    assert np.isfinite(out).all()
    assert np.all(out[40:44] == 2.0)
    assert np.all(out[120:130] == 5.0) and np.all(out[100:120] == 2.0) and np.all(out[130:160] == 2.0)
    assert bridged[100:120].all() and not bridged[120:130].any() and not bridged[40:44].any()
    assert len(notes) == 2
    assert f"1 NaN span up to {MAX_INTERPOLATED_GAP_S:g} s interpolated linearly: 20–21.5 s" in notes[0]
    assert "bridged by the depth-rate speed where it is defined, else the median measured speed 2 m/s: 50–79.5 s" \
        in notes[1]
    with pytest.raises(navinterp.NavinterpError, match="no finite value"):
        fill_gaps(t, np.full(len(t), np.nan), "speed")


def test_a_speed_channel_with_gaps_gives_finite_positions_and_a_note(dive):
    """The issue's bug: NaN spans in `speed` made fit-tracks and gundog exit 0 with an empty path."""
    rec = dive.recording
    u = dive.speed.copy()
    u[1000:1010] = np.nan  # 2 s at 5 Hz
    u[5000:7000] = np.nan  # 400 s
    channels = dict(rec.channels, speed=Channel("speed", u, "m/s"))
    rec_gaps = Recording(rec.t, channels, dict(rec.metadata))
    for method in ("fit-tracks", "gundog"):
        sol = interpolate(rec_gaps, dive.fixes, method, declination_deg=dive.declination_deg)
        assert np.isfinite(sol.position[:, :2]).all(), method
        assert np.isfinite(sol.residuals[:, :2]).all()
        text = " ".join(sol.notes)
        assert "1 NaN span up to 5 s interpolated linearly: 200–201.8 s" in text, method
        assert "1 NaN span longer than 5 s bridged by the depth-rate speed where it is defined" in text
        assert "1000–1399.8 s" in text
    # the true speed (with its gaps filled) is far better than a constant one
    gaps = _withheld(dive, rec_gaps, "fit-tracks", declination_deg=dive.declination_deg)
    const = _withheld(dive, rec, "fit-tracks", speed_m_s=1.5, declination_deg=dive.declination_deg)
    assert np.percentile(gaps, 90) < 0.5 * np.percentile(const, 90)


def test_depth_rate_speed_and_horizontal_speed_beat_a_constant_speed(dive):
    rec, d = dive.recording, dive.declination_deg
    const = _withheld(dive, rec, "fit-tracks", speed_m_s=1.5, declination_deg=d)
    ocdr = _withheld(dive, rec, "fit-tracks", speed_channel="depth-rate", declination_deg=d)
    assert np.percentile(ocdr, 90) < 0.6 * np.percentile(const, 90)
    # the body-axis speed projected on the horizontal: without cos(pitch) the dives are too long
    truth = Recording(rec.t, dict(rec.channels, speed=Channel("speed", dive.speed, "m/s")), {})
    on = _withheld(dive, truth, "fit-tracks", declination_deg=d)
    off = _withheld(dive, truth, "fit-tracks", declination_deg=d, horizontal_speed="off")
    assert np.median(on) < 10.0 and np.percentile(on, 90) < 0.5 * np.percentile(off, 90)


def test_z_is_minus_depth_with_its_sigma(dive):
    rec = dive.recording
    for method, opts in (("fit-tracks", {"speed_m_s": 1.5}), ("gundog", {"speed_m_s": 1.5}),
                         ("parallel-heading", {})):
        sol = interpolate(rec, dive.fixes, method, **opts)
        assert np.all(np.isfinite(sol.position[:, 2])), method
        sampled = rec.t <= rec.t[np.isfinite(rec["depth"].data)][-1]  # held constant after the last depth sample
        assert np.max(np.abs(sol.position[sampled, 2] - dive.truth_p[sampled, 2])) < 0.5, method
        i = np.argmax(-dive.truth_p[:, 2])
        assert sol.position_sigma[i, 2] == pytest.approx(0.1 + 0.01 * -dive.truth_p[i, 2], rel=0.05)
        assert any("z = −depth from the depth channel" in n for n in sol.notes), method


def test_parallel_heading_one_speed_per_segment(dive):
    """Given the true heading: one constant speed for the hour misses the slow surface swimming and
    the faster dives; a speed per segment between the fixes (prior: the constant fit's) follows them."""
    rec = dive.recording
    v = np.gradient(dive.truth_p, rec.t, axis=0)
    psi = np.unwrap(np.arctan2(v[:, 1] - (-0.03), v[:, 0] - 0.05))
    fx = dive.fixes
    seg = interpolate(rec, fx, "parallel-heading", heading=psi, speed="segments")
    one = interpolate(rec, fx, "parallel-heading", heading=psi)
    speeds = [p for n, p in seg.parameters.items() if n.startswith("speed_")]
    assert len(speeds) == len(fx) - 1
    horizontal = dive.speed * np.cos(dive.pitch)
    long_ = [k for k in range(len(fx) - 1) if fx.t[k + 1] - fx.t[k] > 300]  # the dives
    for k in long_:
        inside = (rec.t >= fx.t[k]) & (rec.t < fx.t[k + 1])
        # the solved speed is along the body axis (× cos pitch inside the model)
        got = speeds[k].value * np.mean(np.cos(pitch(rec))[inside])
        assert got == pytest.approx(np.mean(horizontal[inside]), rel=0.15), k
    assert speeds[0].prior_mean == pytest.approx(one.parameters["speed"].value)
    assert any("per-segment speeds, prior" in n and "the constant-speed fit's" in n for n in seg.notes)
    e_seg = np.hypot(*(seg.residuals[:, :2]).T)
    e_one = np.hypot(*(one.residuals[:, :2]).T)
    assert np.median(e_seg) < 0.5 * np.median(e_one)


def _write_dive(sim, tmp_path, speed=None):
    rec = sim.recording
    channels = dict(rec.channels)
    if speed is not None:
        channels["speed"] = Channel("speed", speed, "m/s")
    rec = Recording(rec.t, channels, {})
    path = tmp_path / "dive.csv"
    write_recording(rec, path)
    fx = tmp_path / "fixes.csv"
    write_fixes(sim.fixes, fx)
    return path, fx


def _path_xy(out):
    with open(out / "path.csv") as f:
        rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
    head = rows[0]
    ix = [i for i, h in enumerate(head) if h.startswith(("x[", "y["))]
    return np.array([[float(r[i]) for i in ix] for r in rows[1:]])


def test_run_speed_and_declination_on_the_command_line(dive, tmp_path, capsys):
    path, fx = _write_dive(dive, tmp_path)
    # no speed channel, no --speed: the error names the option
    code = run(["run", str(path), "--fixes", str(fx), "--method", "fit-tracks", "-o", str(tmp_path / "a")])
    assert code == 2 and "--speed" in capsys.readouterr().err
    errs = {}
    for dec in (0.0, dive.declination_deg):
        out = tmp_path / f"dec{dec:g}"
        assert run(["run", str(path), "--fixes", str(fx), "--method", "fit-tracks", "--speed", "1.5",
                    "--declination", f"{dec:g}", "-o", str(out)]) == 0
        printed = capsys.readouterr().out
        assert "constant speed 1.5 m/s" in printed and "horizontal speed = speed × cos(pitch)" in printed
        xy = _path_xy(out)
        assert np.isfinite(xy).all()
        errs[dec] = float(np.median(np.hypot(*(xy - dive.truth_p[:, :2]).T)))
    assert errs[dive.declination_deg] < errs[0.0]
    # auto with --speed: its candidates take it; gundog (1 m/s) stays a candidate
    out = tmp_path / "auto"
    assert run(["run", str(path), "--fixes", str(fx), "--speed", "1.5", "--declination", "10.2", "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "gundog (1 m/s)" in printed and "fit-tracks" in printed
    assert np.isfinite(_path_xy(out)).all()
    # a method without the option: an error naming it
    code = run(["run", str(path), "--fixes", str(fx), "--method", "parallel-double", "--declination", "3",
                "-o", str(tmp_path / "b")])
    assert code == 2 and "declination_deg" in capsys.readouterr().err
    assert run(["run", "--help"]) == 0
    helptext = capsys.readouterr().out
    assert "--speed M_S" in helptext and "--declination DEG" in helptext


def test_run_on_a_csv_whose_speed_column_has_empty_fields(dive, tmp_path, capsys):
    """The issue's case end to end: `speed[m/s]` with empty fields, fit-tracks and gundog via `run`."""
    u = dive.speed.copy()
    u[3000:3015] = np.nan  # 3 s
    u[9000:12000] = np.nan  # 600 s
    path, fx = _write_dive(dive, tmp_path, speed=u)
    text = path.read_text().splitlines()
    head = text[0].split(",")
    col = head.index("speed[m/s]")
    assert text[3001].split(",")[col] in ("", "nan", "NaN")  # written as a gap
    for method in ("fit-tracks", "gundog"):
        out = tmp_path / method
        assert run(["run", str(path), "--fixes", str(fx), "--method", method, "--declination", "10.2",
                    "-o", str(out)]) == 0
        printed = capsys.readouterr().out
        assert "nan m" not in printed.lower()
        assert "NaN span up to 5 s interpolated linearly: 600–602.8 s" in printed
        assert "NaN span longer than 5 s bridged" in printed and "1800–2399.8 s" in printed
        xy = _path_xy(out)
        assert np.isfinite(xy).all() and len(xy) == len(dive.recording)
        err = np.hypot(*(xy - dive.truth_p[:, :2]).T)
        assert np.median(err) < 15.0, method


def test_simulate_whale_dive_from_the_command_line(tmp_path, capsys):
    out = tmp_path / "sim"
    assert run(["simulate", "whale-dive", "--duration", "900", "--seed", "3", "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "--speed-channel depth-rate" in printed
    ds = navinterp.read(out / "imu.csv")
    sim = ANIMAL_PRESETS["whale-dive"](3, duration_s=900.0)
    assert np.allclose(ds.recording["accelerometer"].data, sim.recording["accelerometer"].data)
    d = ds.recording["depth"].data
    assert np.array_equal(np.isfinite(d), np.isfinite(sim.recording["depth"].data))
    fx = navinterp.read_fixes(out / "fixes.csv")
    assert np.allclose(fx.t, sim.fixes.t) and np.allclose(fx.position[:, :2], sim.fixes.position[:, :2])
    assert (out / "truth.csv").is_file()
    assert run(["simulate", "whale-dive", "--imu", "mems", "-o", str(tmp_path / "x")]) == 2
    assert "--imu does not apply to whale-dive" in capsys.readouterr().err
    assert run(["simulate", "--list"]) == 0
    assert "whale-dive" in capsys.readouterr().out


def test_free_heading_one_speed_per_segment_with_an_attitude(dive):
    """free-heading's prior fit is its own (with the attitude), not the parallel board's."""
    from scipy.spatial.transform import Rotation

    from navinterp.estimate.heading_integration import FreeHeadingIntegration, HeadingOptions

    rec = dive.recording
    v = np.gradient(dive.truth_p, rec.t, axis=0)
    yaw = np.arctan2(v[:, 1] + 0.03, v[:, 0] - 0.05)
    q = Rotation.from_euler("ZYX", np.column_stack([yaw, -dive.pitch, np.zeros(len(yaw))])).as_quat()[:, [3, 0, 1, 2]]
    seg = FreeHeadingIntegration(HeadingOptions(speed="segments")).fit(rec, dive.fixes, attitude=q)
    one = FreeHeadingIntegration(HeadingOptions()).fit(rec, dive.fixes, attitude=q)
    assert any("per-segment speeds, prior" in n for n in seg.notes)
    assert np.median(np.hypot(*seg.residuals[:, :2].T)) < 0.5 * np.median(np.hypot(*one.residuals[:, :2].T))


def test_surface_runs_fitted_with_the_fixes_sigma(dive):
    """The depth-rate speed is undefined at the surface: on runs of segments with none measured its
    bridge is scaled per run by least squares with the fixes' σ (5 m here) and a shared current, not
    per segment to each noisy chord; the path averages the fixes there instead of passing through
    each, and the surface speed carries into the dive's first and last minutes."""
    rec, d = dive.recording, dive.declination_deg
    fit = _withheld(dive, rec, "fit-tracks", speed_channel="depth-rate", declination_deg=d)
    chord = _withheld(dive, rec, "fit-tracks", speed_channel="depth-rate", declination_deg=d, bridged_runs="chord")
    assert np.median(fit) < 0.75 * np.median(chord)
    assert np.percentile(fit, 90) < 0.6 * np.percentile(chord, 90)
    sol = interpolate(rec, dive.fixes, "fit-tracks", speed_channel="depth-rate", declination_deg=d)
    assert any("by least squares with the fixes' σ" in n for n in sol.notes)
    # σ honoured: the residuals at the fixes are of the fixes' noise (chord: 0 at every fix)
    r = np.hypot(*sol.residuals[:, :2].T)
    assert 2.0 < np.sqrt(np.mean(r**2)) / np.sqrt(2) < 7.0
    truth = dive.truth_p[np.searchsorted(rec.t, dive.fixes.t), :2]
    err_path = np.hypot(*(sol.position_at(dive.fixes.t)[:, :2] - truth).T)
    err_fix = np.hypot(*(dive.fixes.position[:, :2] - truth).T)
    assert np.median(err_path) < 0.8 * np.median(err_fix)
    with pytest.raises(navinterp.NavinterpError, match="bridged_runs must be one of"):
        interpolate(rec, dive.fixes, "fit-tracks", speed_channel="depth-rate", bridged_runs="exact")


def test_fit_bridged_runs_drops_a_run_its_dead_reckoning_does_not_explain():
    """A run whose fixes the dead reckoning (one speed scale, the compass, the current) cannot meet
    within their σ keeps the per-segment chord: the fixes stay where they are."""
    from navinterp.estimate.animal_speed import fit_bridged_runs

    t = np.arange(0.0, 400.0, 1.0)
    u = np.ones(len(t))
    bridged = np.ones(len(t), bool)
    psi = np.zeros(len(t))  # due east
    ft = np.array([0.0, 100.0, 200.0, 300.0])
    F = np.column_stack([ft * 0.5, np.zeros(4)])  # 0.5 m/s east: explained, scale 0.5
    ok = fit_bridged_runs(t, u, bridged, psi, ft, F, np.full((4, 2), 1.0))
    assert ok.note is not None and np.allclose(ok.F, F, atol=1e-6)
    assert np.allclose(ok.u, 0.5, atol=1e-6) and not ok.bridged.any()
    zigzag = F.copy()
    zigzag[:, 1] = [0.0, 40.0, -40.0, 40.0]  # 40 m off a heading due east, fixes of σ 1 m
    bad = fit_bridged_runs(t, u, bridged, psi, ft, zigzag, np.full((4, 2), 1.0))
    assert bad.note is not None and "none consistent" in bad.note
    assert np.array_equal(bad.F, zigzag) and bad.bridged.all()


def test_auto_tries_the_depth_rate_speed_only_where_it_is_measured_enough(dive):
    from navinterp.estimate.methods import MIN_DEPTH_RATE_COVERAGE, candidates

    assert "fit-tracks (depth-rate speed)" in candidates(dive.recording)
    shallow = ANIMAL_PRESETS["whale-dive"](0, duration_s=1800.0, pitch_deg=12.0)  # |pitch| < 20°: no ocdr speed
    assert np.isfinite(depth_rate_speed(shallow.recording)).mean() < MIN_DEPTH_RATE_COVERAGE
    c = candidates(shallow.recording)
    assert "fit-tracks (depth-rate speed)" not in c and "parallel-heading (speed per segment)" in c
