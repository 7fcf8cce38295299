"""Simulated files: board-log round trip through the reader, IMU CSV, fixes, seeds, CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

import navinterp
from navinterp import BoardDescription
from navinterp.cli import main
from navinterp.sim import presets
from navinterp.sim.board_log_writer import IMU_CSV_HEADER, ad22103_counts


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    out = tmp_path_factory.mktemp("walk")
    res = presets.run(presets.scenario("thesis-walk"), seed=7)
    presets.write(res, out)
    return res, out


def test_board_log_reads_back_to_the_simulated_counts_exactly(walk):
    res, out = walk
    raw = (out / "board.log").read_bytes()
    assert raw.count(b"\r\n") == 2829 and b"\n" not in raw.replace(b"\r\n", b"")
    first = raw.split(b"\r\n")[0].decode()
    assert first == first.upper() and all(len(f) <= 3 and f[0] != "0" for f in first.split(","))
    ds = navinterp.read(out / "board.log", rate=res.scenario.rate_hz)
    rec = ds.recording
    board = BoardDescription.thesis()
    for name, s in board.sensors.items():
        np.testing.assert_array_equal(rec[name].raw, res.counts[:, [c - 1 for c in s.columns]])
    np.testing.assert_array_equal(rec["temperature"].raw, res.counts[:, 0])
    np.testing.assert_allclose(rec.t, res.t, rtol=0, atol=1e-12)
    assert rec.t[-1] == pytest.approx(38.0 * 2828 / 2829)


def test_converted_accelerometer_matches_simulated_specific_force_within_quantization(walk):
    res, out = walk
    rec = navinterp.read(out / "board.log", rate=res.scenario.rate_hz).recording
    scale = BoardDescription.thesis().sensors["accelerometer"].scale_si_per_count
    err = rec["accelerometer"].data - res.accel  # res.accel: the measured SI before the ADC
    # half a count of rounding, grown by the compensation gain (< 0.1 %), plus the temperature
    # count's own rounding and noise acting on ~2100 counts through a_T = 1.6e-5 (< 0.05 count)
    assert np.abs(err).max() < 0.56 * scale
    assert np.abs(err).max() > 0.3 * scale  # really quantized, not passed through
    # and the error-free truth is within the sensor errors: 1 g on z at rest, walking excursions
    assert rec["accelerometer"].data[:50, 2].mean() == pytest.approx(9.80665 * 1.005 + 0.35, abs=0.1)


def test_temperature_column_is_the_ad22103_transfer_inverted():
    board = BoardDescription.thesis()
    assert ad22103_counts(np.array([25.88]), board)[0] == pytest.approx(2261.0136, abs=1.5)
    assert ad22103_counts(np.array([26.48]), board)[0] == pytest.approx(2282.93, abs=1.5)


def test_drift_model_is_undone_by_the_reader_in_the_fridge(tmp_path):
    sc = presets.scenario("thesis-walk")
    from navinterp.sim.temperature import Step

    sc.temperature = Step(start_c=25.88, end_c=3.8, t_step=0.0, tau_s=1e-3)  # straight into the fridge
    res = presets.run(sc, seed=1)
    presets.write(res, tmp_path)
    rec = navinterp.read(tmp_path / "board.log", rate=sc.rate_hz).recording
    raw_z = rec["accelerometer"].raw[:100, 2].astype(float).mean()
    acc = BoardDescription.thesis().sensors["accelerometer"]
    undrifted = 2048.0 + res.accel[:100, 2].mean() / acc.scale_si_per_count
    # cold raises the raw z reading by a_T·(T_cal − T)·counts, 1.28 % ≈ 28 counts (Table 4.2: 2120 → 2148)
    assert raw_z - undrifted == pytest.approx(undrifted * 1.6042417e-5 * (2261.0136 - 1463.0), abs=1.0)
    comp = rec["accelerometer"].data[:100, 2].mean()
    assert comp == pytest.approx(res.accel[:100, 2].mean(), abs=0.01)


def test_mems_csv_and_fixes_and_truth_files(tmp_path):
    res = presets.run(presets.scenario("thesis-walk-mems"), seed=2)
    presets.write(res, tmp_path)
    lines = (tmp_path / "imu.csv").read_text().splitlines()
    assert lines[0] == IMU_CSV_HEADER
    data = np.loadtxt(tmp_path / "imu.csv", delimiter=",", skiprows=1)
    np.testing.assert_array_equal(data[:, 1:4], res.accel)  # %.17g round-trips float64 exactly
    fixes = navinterp.read_fixes(tmp_path / "fixes.csv")
    np.testing.assert_allclose(np.column_stack([fixes.t, fixes.position]),
                               [[0, 0, 0, 0], [16, 10, 0, 0], [37.99, 0, 0, 0]], atol=1e-9)
    np.testing.assert_allclose(fixes.sigma, 0.05)
    truth = np.loadtxt(tmp_path / "truth.csv", delimiter=",", skiprows=1)
    np.testing.assert_array_equal(truth[:, 7:11], res.truth.q)
    params = json.loads((tmp_path / "params.json").read_text())
    assert params["accelerometer"]["noise_density"] == pytest.approx(70e-6 * 9.80665)
    assert params["magnetometer"]["earth"]["inclination_deg"] == 63.5


def test_gnss_fixes_have_their_noise_and_outage():
    res = presets.run(presets.scenario("car"), seed=4)
    name, f, truth = res.fixes[1]
    assert name == "gnss"
    assert not np.any((f.t > 30.0) & (f.t < 60.0)) and np.any(f.t > 60.0)
    err = f.position - truth
    assert err.std() == pytest.approx(2.5, rel=0.15)


def test_same_seed_same_bytes_other_seed_other_bytes(tmp_path):
    r = CliRunner()
    for d, seed in (("a", 5), ("b", 5), ("c", 6)):
        res = r.invoke(main, ["simulate", "circle", "-o", str(tmp_path / d), "--seed", str(seed), "--duration", "20"])
        assert res.exit_code == 0, res.output
    for f in ("board.log", "truth.csv", "fixes.csv", "params.json"):
        assert (tmp_path / "a" / f).read_bytes() == (tmp_path / "b" / f).read_bytes()
    assert (tmp_path / "a" / "board.log").read_bytes() != (tmp_path / "c" / "board.log").read_bytes()
    n = len((tmp_path / "a" / "board.log").read_bytes().split(b"\r\n")) - 1
    assert n == round(20.0 * presets.THESIS_RATE_HZ)
    listing = r.invoke(main, ["simulate", "--list"]).output
    for name in ("thesis-walk", "thesis-walk-mems", "trolley", "circle", "rectangle", "figure-eight", "stairs",
                 "car", "foot"):
        assert f"\n{name} " in "\n" + listing
    assert r.invoke(main, ["simulate", "nope", "-o", str(tmp_path / "x")]).exit_code != 0


@pytest.mark.parametrize("name", sorted(presets.PRESETS))
def test_every_preset_runs_and_its_error_free_imu_integrates_close_to_truth(name):
    from navinterp import _core

    sc = presets.scenario(name, board="mems")
    res = presets.run(sc, seed=0)
    tr = res.truth
    _, _, p = _core.strapdown(res.t, tr.w_b, tr.f_b, tr.q[0], tr.v[0], tr.p[0])
    # walking and driving presets to millimetres; running and foot swings are impulsive at 100/200 Hz
    tol = {"rectangle": 5e-3, "foot": 0.1}.get(name, 1e-3)
    if name.startswith("walker-"):  # 5 minutes (8× the others), the swing's ±35° at 100 Hz: centimetres
        tol = 0.03
    assert np.abs(p - tr.p).max() < tol
    assert np.isfinite(res.accel).all() and np.abs(tr.v).max() > 0.5
