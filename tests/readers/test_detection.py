"""Every real dataset file is recognised as its own format, and the readers agree with the CLI."""

from __future__ import annotations

import numpy as np
import pytest

import navinterp
from navinterp.cli import run

CASES = [
    ("rtklib-gnss-imu/walk_0827/imu_1730.csv", "rtklib-gnss-imu"),
    ("rtklib-gnss-imu/drive_0708/imu_1934.csv", "rtklib-gnss-imu"),
    ("broad/02_undisturbed_slow_rotation_B.hdf5", "broad"),
    ("ms-indoor-2.0/site1_F1_5dd9ef979191710006b57086.txt", "ms-indoor"),
    ("gaitmap-example/imu_sample.csv", "gaitmap-example"),
    ("gaitmap-example/imu_sample_not_rotated.csv", "gaitmap-example"),
    ("furseal-trackreconstruction/rawdata.csv", "furseal"),
]


@pytest.mark.parametrize(("rel", "fmt"), CASES)
def test_detect_format(datasets, rel, fmt):
    assert navinterp.detect_format(datasets / rel) == fmt


def test_fixes_files_are_not_taken_for_recordings(datasets):
    for rel in ("rtklib-gnss-imu/walk_0827/gnss_1730_sf.pos", "furseal-trackreconstruction/gpsdata02.csv",
                "gaitmap-example/mocap_sample.csv"):
        with pytest.raises(navinterp.FormatError, match="format not recognised"):
            navinterp.detect_format(datasets / rel)


def test_read_fixes_puts_rtklib_solutions_on_the_recording_time_base(datasets):
    walk = datasets / "rtklib-gnss-imu/walk_0827"
    ds = navinterp.read(walk / "imu_1730.csv")
    fx = navinterp.read_fixes(walk / "gnss_1730_sf.pos", recording=ds.recording)
    # same solutions and times as the reader's own fixes
    np.testing.assert_allclose(fx.t, ds.fixes.t, atol=1e-9)
    np.testing.assert_allclose(fx.position, ds.fixes.position, atol=1e-9)


def test_options_that_do_not_apply_are_refused(datasets, capsys):
    f = datasets / "broad/02_undisturbed_slow_rotation_B.hdf5"
    assert run(["info", str(f), "--rate", "100"]) == 2
    assert "--rate does not apply to that format" in capsys.readouterr().err
