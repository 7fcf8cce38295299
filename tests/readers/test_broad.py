"""BROAD trials (HDF5): counts, rate, gravity at rest, magnetic disturbance, occlusions, bad files."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

import navinterp
from navinterp import FormatError

SLOW = "broad/02_undisturbed_slow_rotation_B.hdf5"
MAGNET = "broad/32_disturbed_attached_magnet_1cm.hdf5"


def test_slow_rotation_trial(datasets):
    p = datasets / SLOW
    assert navinterp.detect_format(p) == "broad"
    d = navinterp.read(p)
    rec, ref = d.recording, d.reference
    assert len(rec) == 53240 and len(ref) == 53240
    assert rec.rate_stats().rate_hz == pytest.approx(285.7142857, rel=1e-9)
    assert rec.duration == pytest.approx(53239 / 285.7142857142857)
    assert rec.metadata["description"] == "undisturbed, slow rotation movements without translation, no breaks"
    assert "rotation" in rec.metadata["groups"]
    # occlusions: NaN in the optical reference, counted
    assert ref.metadata["n_nan_position"] == 5 and ref.metadata["n_nan_quaternion"] == 1706
    assert rec.metadata["reference_n_nan_quaternion"] == int(np.isnan(ref.quaternion).any(axis=1).sum())
    movement = rec["movement"].data.astype(bool)
    assert movement.sum() == 32280 == rec.metadata["n_movement_samples"]
    # at rest the accelerometer measures gravity only
    g = np.linalg.norm(rec["accelerometer"].data[~movement], axis=1).mean()
    assert g == pytest.approx(9.81, abs=0.02)
    q = ref.quaternion[np.isfinite(ref.quaternion).all(axis=1)]
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-6)
    assert rec["gyroscope"].unit == "rad/s" and rec["magnetometer"].unit == "uT"


@pytest.mark.parametrize("trial, n", [("05_undisturbed_slow_rotation_with_breaks_B", 59212),
                                      ("11_undisturbed_slow_translation_B", 54214),
                                      ("30_disturbed_stationary_magnet_C", 50059)])
def test_other_trials(datasets, trial, n):
    d = navinterp.read(datasets / "broad" / f"{trial}.hdf5")
    assert len(d.recording) == n
    rest = d.recording["movement"].data == 0
    assert np.linalg.norm(d.recording["accelerometer"].data[rest], axis=1).mean() == pytest.approx(9.82, abs=0.01)


def test_attached_magnet_disturbs_the_field_norm(datasets):
    def norm_std(name):
        return np.linalg.norm(navinterp.read(datasets / name).recording["magnetometer"].data, axis=1).std()

    # the earth field's norm is ~44 uT whatever the attitude: it scatters by < 1.1 uT when undisturbed,
    # by ~10 uT with a magnet on the board (field from 16 to 75 uT)
    assert norm_std(SLOW) < 1.0
    assert norm_std("broad/07_undisturbed_fast_rotation_B.hdf5") < 1.0
    assert norm_std(MAGNET) > 10.0
    mag = navinterp.read(datasets / MAGNET).recording["magnetometer"].data
    n = np.linalg.norm(mag, axis=1)
    assert n.min() < 20 and n.max() > 70


def _fake(path, **over):
    n = 10
    arrays = {"imu_acc": np.zeros((n, 3)), "imu_gyr": np.zeros((n, 3)), "imu_mag": np.ones((n, 3)),
              "opt_quat": np.tile([1.0, 0, 0, 0], (n, 1)), "opt_pos": np.zeros((n, 3)),
              "movement": np.zeros(n, bool)}
    arrays.update(over)
    with h5py.File(path, "w") as h:
        for k, v in arrays.items():
            if v is not None:
                h[k] = v
        h.attrs["sampling_rate"] = 100.0
    return path


def test_bad_files_name_file_and_dataset(tmp_path):
    p = _fake(tmp_path / "ok.hdf5")
    d = navinterp.read(p)
    assert len(d.recording) == 10 and d.recording.t[-1] == pytest.approx(0.09)
    assert "description" not in d.recording.metadata  # no trials.json beside it
    p = _fake(tmp_path / "nomag.hdf5", imu_mag=None)
    with pytest.raises(FormatError, match=r"nomag.hdf5.*HDF5 dataset 'imu_mag' is missing"):
        navinterp.read(p, format="broad")
    p = _fake(tmp_path / "short.hdf5", opt_pos=np.zeros((9, 3)))
    with pytest.raises(FormatError, match=r"short.hdf5, field opt_pos: HDF5 dataset 'opt_pos' has 9 samples, "
                       r"imu_acc has 10"):
        navinterp.read(p)
    p = _fake(tmp_path / "wide.hdf5", opt_quat=np.zeros((10, 3)))
    with pytest.raises(FormatError, match=r"'opt_quat' has shape \(10, 3\)"):
        navinterp.read(p)
