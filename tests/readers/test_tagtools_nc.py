"""tagtools NetCDF tag files (written here with h5netcdf in tagtools' layout), axes declared by
name (FRU, NED, …) and the plausibility check of units."""

from __future__ import annotations

import h5netcdf
import numpy as np
import pytest

import navinterp
from navinterp.cli import run
from navinterp.errors import FormatError, NavinterpError
from navinterp.model import LocalFrame
from navinterp.readers.axes import axes_matrix, is_left_handed, to_body
from navinterp.sim.presets import ANIMAL_PRESETS

G = 9.80665
ORIGIN = LocalFrame(57.1, -170.3, 0.0)


@pytest.fixture(scope="module")
def dive():
    return ANIMAL_PRESETS["whale-dive"](1, duration_s=1800.0)


def write_nc(path, sim, *, acc_units="g", acc_scale=1.0 / G, axes="FRU", with_pos=True, mag_rate=None):
    """The simulated tag as tagtools saves it: A in g on forward-right-up (left-handed: y negated from
    the simulator's forward-left-up), M in µT, P (depth, m) at 1 Hz, POS (time, lat, lon)."""
    rec = sim.recording
    fs = 1.0 / float(np.median(np.diff(rec.t)))
    flip = np.array([1.0, -1.0, 1.0]) if axes == "FRU" else np.ones(3)
    depth = rec["depth"].data[np.isfinite(rec["depth"].data)]
    with h5netcdf.File(path, "w") as nc:
        nc.attrs["depid"] = "sim01"
        nc.attrs["creator"] = "navinterp tests"
        nc.dimensions = {"a_samples": len(rec), "a_axis": 3, "p_samples": len(depth), "pos_rows": len(sim.fixes),
                         "pos_cols": 3}
        a = nc.create_variable("A", ("a_samples", "a_axis"), float)
        a[...] = rec["accelerometer"].data * flip * acc_scale
        a.attrs.update({"sampling_rate": fs, "sampling_rate_units": "Hz", "units": acc_units, "axes": axes,
                        "frame": "animal"})
        mdata = rec["magnetometer"].data * flip
        mfs = fs
        if mag_rate is not None:  # a slower magnetometer: every k-th sample
            mdata = mdata[::round(fs / mag_rate)]
            mfs = mag_rate
        nc.dimensions["m_samples"] = len(mdata)
        m = nc.create_variable("M", ("m_samples", "a_axis"), float)
        m[...] = mdata
        m.attrs.update({"sampling_rate": mfs, "units": "microTesla", "axes": axes, "frame": "animal"})
        p = nc.create_variable("P", ("p_samples",), float)
        p[...] = depth
        p.attrs.update({"sampling_rate": 1.0, "units": "m H2O", "frame": "animal"})
        x = nc.create_variable("X", ("p_samples",), float)  # a sensor navinterp has no channel for
        x[...] = np.zeros(len(depth))
        x.attrs.update({"sampling_rate": 1.0, "units": "1"})
        if with_pos:
            lla = ORIGIN.to_geodetic(np.nan_to_num(sim.fixes.position))
            pos = nc.create_variable("POS", ("pos_rows", "pos_cols"), float)
            pos[...] = np.column_stack([sim.fixes.t, lla[:, 0], lla[:, 1]])
    return path


def test_axes_by_name():
    assert np.allclose(axes_matrix("FLU"), np.eye(3))
    assert is_left_handed("FRU") and is_left_handed("NEU") and not is_left_handed("NED")
    assert not is_left_handed("ENU") and not is_left_handed("RFU")
    # NED (x forward, y right, z down): an accelerometer at rest reads −g on z; on FLU +g
    assert np.allclose(to_body(np.array([[0.0, 0.0, -G]]), "NED"), [[0.0, 0.0, G]])
    assert np.allclose(to_body(np.array([[1.0, 2.0, 3.0]]), "FRU"), [[1.0, -2.0, 3.0]])
    assert np.allclose(to_body(np.array([[1.0, 2.0, 3.0]]), "ENU"), [[2.0, -1.0, 3.0]])  # x right, y forward
    for bad in ("FL", "FFU", "XYZ", "FLUD"):
        with pytest.raises(NavinterpError, match="axes"):
            axes_matrix(bad)


def test_reads_the_tagtools_layout(dive, tmp_path):
    path = write_nc(tmp_path / "tag.nc", dive)
    assert navinterp.readers.detect_format(path) == "tagtools-nc"
    ds = navinterp.read(path)
    rec = ds.recording
    assert len(rec) == len(dive.recording)
    assert np.allclose(rec.t, dive.recording.t)
    # g → m/s², FRU (left-handed) → FLU: the simulator's own readings back
    assert rec["accelerometer"].unit == "m/s^2"
    assert np.allclose(rec["accelerometer"].data, dive.recording["accelerometer"].data, atol=1e-9)
    assert np.allclose(rec["magnetometer"].data, dive.recording["magnetometer"].data, atol=1e-9)
    d, d0 = rec["depth"].data, dive.recording["depth"].data
    assert np.array_equal(np.isfinite(d), np.isfinite(d0)) and np.allclose(d[np.isfinite(d)], d0[np.isfinite(d0)])
    assert any("axes FRU (left-handed) converted to forward-left-up" in n for n in ds.notes)
    assert any("variables not read" in n and "X" in n for n in ds.notes)
    assert not any(n.startswith("warning:") for n in ds.notes)
    assert rec.metadata["depid"] == "sim01"
    # POS → fixes, ENU about the first
    fx = ds.fixes
    assert np.allclose(fx.t, dive.fixes.t)
    ref = ORIGIN.to_enu(*ORIGIN.to_geodetic(np.nan_to_num(dive.fixes.position)).T)
    assert np.allclose(fx.position[:, :2] - fx.position[0, :2], ref[:, :2] - ref[0, :2], atol=0.01)
    assert np.isnan(fx.position[:, 2]).all()


def test_info_and_run_read_it(dive, tmp_path, capsys):
    path = write_nc(tmp_path / "tag.nc", dive)
    assert run(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "format:      tagtools-nc" in out and "depth" in out and f"fixes:       {len(dive.fixes)}" in out
    assert run(["run", str(path), "--method", "fit-tracks", "--speed", "1.5", "--declination", "10.2",
                "-o", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "z = −depth from the depth channel" in out
    assert run(["convert", str(path), "-o", str(tmp_path / "tag.csv")]) == 0


def test_heading_right_only_after_the_left_handed_frame_is_converted(dive, tmp_path):
    """Read as if right-handed (the issue: accepted silently), the FRU data mirror every heading."""
    ds = navinterp.read(write_nc(tmp_path / "tag.nc", dive))
    good = navinterp.interpolate(ds.recording, ds.fixes, "fit-tracks", speed_m_s=1.5, declination_deg=10.2)
    raw = navinterp.read(write_nc(tmp_path / "flu.nc", dive, axes="FLU"))  # same data, no conversion needed
    assert np.allclose(raw.recording["accelerometer"].data, ds.recording["accelerometer"].data)
    mirrored = ds.recording.select(slice(None))
    for c in ("accelerometer", "magnetometer"):
        mirrored.channels[c].data[:, 1] *= -1  # what reading FRU as FLU gives
    bad = navinterp.interpolate(mirrored, ds.fixes, "fit-tracks", speed_m_s=1.5, declination_deg=10.2)
    err = [float(np.median(np.hypot(*(s.position[:, :2] - dive.truth_p[:, :2] + ds.fixes.position[0, :2]
                                      - dive.fixes.position[0, :2]).T))) for s in (good, bad)]
    assert err[0] < 0.5 * err[1]


def test_a_slower_magnetometer_is_interpolated(dive, tmp_path):
    ds = navinterp.read(write_nc(tmp_path / "tag.nc", dive, mag_rate=1.0))
    assert any("M (1 Hz) interpolated linearly onto the A sensor's 5 Hz" in n for n in ds.notes)
    m = ds.recording["magnetometer"].data
    assert np.isfinite(m).all()
    assert np.allclose(m[::5], dive.recording["magnetometer"].data[::5], atol=1e-9)


def test_unit_plausibility_names_the_channel(dive, tmp_path):
    # an accelerometer in g labelled m/s²
    ds = navinterp.read(write_nc(tmp_path / "tag.nc", dive, acc_units="m/s2", acc_scale=1.0 / G))
    warn = [n for n in ds.notes if n.startswith("warning: accelerometer")]
    assert len(warn) == 1 and "about 1: an accelerometer in g labelled m/s²?" in warn[0]
    ok = navinterp.read(write_nc(tmp_path / "ok.nc", dive, acc_units="m/s2", acc_scale=1.0))
    assert not any(n.startswith("warning") for n in ok.notes)


def test_errors_name_the_variable(dive, tmp_path):
    path = tmp_path / "bad.nc"
    with h5netcdf.File(path, "w") as nc:
        nc.dimensions = {"n": 10, "k": 3}
        a = nc.create_variable("A", ("n", "k"), float)
        a[...] = np.zeros((10, 3))
        a.attrs.update({"sampling_rate": 5.0, "units": "furlong/fortnight²"})
    with pytest.raises(FormatError, match=r"variable A: unit 'furlong/fortnight²'"):
        navinterp.read(path, format="tagtools-nc")
    with h5netcdf.File(path, "w") as nc:
        nc.dimensions = {"n": 10, "k": 3}
        a = nc.create_variable("A", ("n", "k"), float)
        a[...] = np.zeros((10, 3))
        a.attrs.update({"units": "g"})
    with pytest.raises(FormatError, match="variable A has no numeric `sampling_rate`"):
        navinterp.read(path, format="tagtools-nc")


def test_generic_csv_axes_by_name(tmp_path):
    t = np.arange(0.0, 10.0, 0.1)
    lines = ["# body_axes: FRU", "t[s],acc_x[m/s^2],acc_y[m/s^2],acc_z[m/s^2],mag_x[uT],mag_y[uT],mag_z[uT]"]
    lines += [f"{v:.1f},0.5,1.5,9.7,20,-5,-40" for v in t]
    p = tmp_path / "rec.csv"
    p.write_text("\n".join(lines) + "\n")
    ds = navinterp.read(p)
    assert np.allclose(ds.recording["accelerometer"].data[0], [0.5, -1.5, 9.7])
    assert np.allclose(ds.recording["magnetometer"].data[0], [20.0, 5.0, -40.0])
    assert any("axes FRU (left-handed) converted to forward-left-up" in n and "accelerometer, magnetometer" in n
               for n in ds.notes)
    # written back and read again: not converted a second time
    back = tmp_path / "back.csv"
    navinterp.export.write_recording(ds.recording, back)
    again = navinterp.read(back)
    assert np.allclose(again.recording["accelerometer"].data, ds.recording["accelerometer"].data)
    assert again.recording.metadata["body_axes"] == "FLU"
    # the reader option wins over the preamble
    ds = navinterp.read(p, axes="NED")
    assert np.allclose(ds.recording["accelerometer"].data[0], [0.5, -1.5, -9.7])
    # a magnetometer in gauss labelled µT
    lines[1:] = [lines[1]] + [f"{v:.1f},0,0,9.8,0.2,0.05,-0.4" for v in t]
    p.write_text("\n".join(lines) + "\n")
    ds = navinterp.read(p)
    assert any(n.startswith("warning: magnetometer: median |m| = 0.45") and "in gauss?" in n for n in ds.notes)
    # on the command line
    assert run(["info", str(p), "--axes", "FLU"]) == 0
