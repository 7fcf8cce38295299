"""`navinterp orient RECORDING -o attitude.csv [--offline]` on a real BROAD trial: the CSV holds
what `orient` computes, its header names units and frames, and the attitudes score on the
optical reference."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

import navinterp
from navinterp.attitude import orient
from navinterp.cli import main

TRIAL = "16_undisturbed_fast_translation_B"


def _read_csv(path):
    lines = path.read_text().splitlines()
    head = [ln[2:] for ln in lines if ln.startswith("# ")]
    data = np.loadtxt(path, delimiter=",", comments="#")
    return head, data


def _total_rmse_deg(ds, q):
    ref = ds.reference.quaternion / np.linalg.norm(ds.reference.quaternion, axis=1)[:, None]
    angle = 2 * np.arccos(np.clip(np.abs(np.sum(q * ref, axis=1)), 0, 1))
    mv = ds.recording["movement"].data > 0.5
    return float(np.degrees(np.sqrt(np.nanmean(angle[mv] ** 2))))


@pytest.fixture(scope="module")
def trial(datasets):
    path = datasets / "broad" / f"{TRIAL}.hdf5"
    return path, navinterp.read(path)


def test_orient_writes_the_real_time_attitude(trial, tmp_path):
    path, ds = trial
    out = tmp_path / "attitude.csv"
    res = CliRunner().invoke(main, ["orient", str(path), "-o", str(out)])
    assert res.exit_code == 0, res.output
    head, d = _read_csv(out)
    assert head[-1].split(",") == ["t_s", "qw", "qx", "qy", "qz", "roll_deg", "pitch_deg", "yaw_deg",
                                   "bias_x_rad_s", "bias_y_rad_s", "bias_z_rad_s", "mag_weight"]
    text = "\n".join(head)
    assert "body -> ENU" in text and "rad/s" in text and "real time" in text
    assert d.shape == (len(ds.recording), 12)
    est = orient(ds.recording)
    np.testing.assert_allclose(d[:, 1:5], est.q, atol=2e-9)
    np.testing.assert_allclose(d[:, 8:11], est.bias, rtol=1e-6, atol=1e-12)
    assert set(np.unique(d[:, 11])) <= {0.0, 1.0}
    # the Euler angles rebuild the quaternion: R = Rz(yaw) Ry(pitch) Rx(roll)
    from scipy.spatial.transform import Rotation

    r = Rotation.from_euler("ZYX", d[:, [7, 6, 5]], degrees=True)
    back = r.as_quat()[:, [3, 0, 1, 2]]
    assert np.abs(np.abs(np.sum(back * d[:, 1:5], axis=1)) - 1).max() < 1e-6
    # BROAD's metric on the CSV's quaternions (0.80° measured; the complementary filter: 20°)
    assert _total_rmse_deg(ds, d[:, 1:5]) < 1.2


def test_orient_offline_and_bad_options(trial, tmp_path):
    path, ds = trial
    out = tmp_path / "offline.csv"
    res = CliRunner().invoke(main, ["orient", str(path), "-o", str(out), "--offline"])
    assert res.exit_code == 0, res.output
    head, d = _read_csv(out)
    assert "offline" in head[1]
    np.testing.assert_allclose(d[:, 1:5], orient(ds.recording, smooth=True).q, atol=2e-9)
    assert _total_rmse_deg(ds, d[:, 1:5]) < 1.2  # measured 0.89°
    bad = CliRunner().invoke(main, ["orient", str(path), "-o", str(out), "--declination", "400"])
    assert bad.exit_code != 0 and "declination" in bad.output
