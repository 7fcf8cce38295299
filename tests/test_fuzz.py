"""Fuzzing the Python side with hypothesis (issue 14): every reader on generated and mutated text,
and `navinterp.interpolate` on random small recordings and fixes with every method. The only
exception allowed out is NavinterpError (with a one-line message); anything else is a bug.

The suite runs a short, derandomized seed run (NAVINTERP_FUZZ_EXAMPLES, default 20 examples per
target). The long run draws new examples each time:

    NAVINTERP_FUZZ_EXAMPLES=5000 NAVINTERP_FUZZ_RANDOM=1 python -m pytest -q tests/test_fuzz.py -p no:cacheprovider

(figures in benchmarks/README.md, "Fuzzing")."""

from __future__ import annotations

import os
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import navinterp  # noqa: E402
from navinterp import NavinterpError  # noqa: E402
from navinterp.model import Channel, Fixes, Recording  # noqa: E402

EXAMPLES = int(os.environ.get("NAVINTERP_FUZZ_EXAMPLES", "20"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None, derandomize=not os.environ.get("NAVINTERP_FUZZ_RANDOM"),
                suppress_health_check=list(HealthCheck), database=None)
EXAMPLE = Path(__file__).resolve().parents[1] / "examples/ms-indoor-walk/site1_F1_5dd9efa7c5b77e0006b17367.txt"

# ------------------------------------------------------------------ seed files, one per reader

IMU = ("t[s],acc_x[m/s^2],acc_y[m/s^2],acc_z[m/s^2],gyr_x[rad/s],gyr_y[rad/s],gyr_z[rad/s],mag_x[uT],mag_y[uT],"
       "mag_z[uT],temp[degC]\n" + "".join(f"{i / 100:.2f},0.01,-0.03,9.81,0.001,0,0.0002,21.3,1.2,-43.1,24.5\n"
                                          for i in range(12)))
FIXES = "# source: fuzz\nt[s],x[m],y[m],z[m],sigma[m]\n0.0,0,0,0,0.05\n0.05,1,0,,0.1\n0.11,2,1,0,0.1\n"
GEO_FIXES = "# origin: 47, 8, 400\nt[s],lat[deg],lon[deg],h[m],sigma[m]\n0,47,8,400,0.1\n0.1,47.0001,8.0001,401,0.1\n"
POS = ("% program   : RTKLIB\n"
       "%  GPST            latitude(deg) longitude(deg) height(m) Q  ns  sdn(m)  sde(m)  sdu(m) sdne(m) sdeu(m) "
       "sdun(m) age(s) ratio\n"
       + "".join(f"2025/07/08 19:34:{18 + i:02d}.499 40.09662{i} -105.1474483 1601.474 1 21 0.0099 0.0099 0.0100 "
                 "0.0000 0.0000 0.0000 0.00 0.0\n" for i in range(5)))
GAITMAP = ("sensor,left_sensor,right_sensor,left_sensor,right_sensor,left_sensor,right_sensor,left_sensor,right_sensor,"
           "left_sensor,right_sensor,left_sensor,right_sensor\n"
           "axis,acc_x,acc_x,acc_y,acc_y,acc_z,acc_z,gyr_x,gyr_x,gyr_y,gyr_y,gyr_z,gyr_z\n"
           + "".join(f"{i},0.88,0.31,2.76,-2.39,9.40,9.51,-0.11,-0.32,-0.03,0.08,-0.06,-0.02\n" for i in range(10)))
MS_INDOOR = ("#\tstartTime:1574563469442\n#\tSiteID:x\tFloorId:y\tFloorName:F1\n"
             "1574563469452\tTYPE_WAYPOINT\t123.58883\t108.19836\n"
             + "".join(f"{1574563469465 + 20 * i}\tTYPE_ACCELEROMETER\t-1.48\t-1.82\t9.13\t2\n"
                       f"{1574563469466 + 20 * i}\tTYPE_GYROSCOPE\t0.01\t-0.02\t0.003\t3\n"
                       f"{1574563469467 + 20 * i}\tTYPE_MAGNETIC_FIELD\t20.1\t-3.2\t-40.5\t3\n" for i in range(10))
             + "1574563469700\tTYPE_WAYPOINT\t124.1\t109.0\n#\tendTime:1574563469800\n")
BOARD = "".join("933,7F5,7F9,840,886,7FD,7FB,224,269,58E,7CC,5D9\r\n" for _ in range(10))

READERS = {
    # name: (seed text, file name, the call)
    "generic-csv": (IMU, "imu.csv", lambda p: navinterp.read(p, format="generic-csv")),
    "generic-csv detected": (IMU, "imu.csv", lambda p: navinterp.read(p)),
    "fixes-csv": (FIXES, "fixes.csv", lambda p: navinterp.read_fixes(p)),
    "fixes-csv geodetic": (GEO_FIXES, "fixes.csv", lambda p: navinterp.read_fixes(p)),
    "rtklib-pos": (POS, "gnss.pos", lambda p: navinterp.read_fixes(p)),
    "gaitmap": (GAITMAP, "imu_sample.csv", lambda p: navinterp.read(p, format="gaitmap-example")),
    "ms-indoor": (MS_INDOOR, "trace.txt", lambda p: navinterp.read(p, format="ms-indoor")),
    "board-log": (BOARD, "board.log", lambda p: navinterp.read(p, format="board-log", rate=100.0)),
    "board-log skip": (BOARD, "board.log", lambda p: navinterp.read(p, format="board-log", duration=1.0,
                                                                    on_bad_line="skip")),
}

TOKENS = ["nan", "NaN", "inf", "-inf", "1e309", "-1", "0", "", ",", "\t", "\n", "\r\n", " ", "1_0", "0x1F", "é",
          "\ufeff", "[", "]", "t[s]", "t[ms]", "t[count]", "#", "%", "-", "9" * 25, "TYPE_WAYPOINT",
          "TYPE_ACCELEROMETER", "acc_x[g]", "x[m]", "sigma[m]", "lat[deg]", "FFF", "1000", "\x00", "2025/13/40"]


@st.composite
def mutated(draw, seed: str) -> bytes:
    """The seed text with a few mutations (replace, delete, insert a token, duplicate or drop a
    line, truncate), sometimes encoded other than UTF-8."""
    text = seed
    for _ in range(draw(st.integers(0, 6))):
        kind = draw(st.sampled_from(["replace", "delete", "insert", "dup", "drop", "truncate", "swap"]))
        n = len(text)
        at = draw(st.integers(0, max(n - 1, 0)))
        if kind == "replace" and n:
            text = text[:at] + draw(st.sampled_from(TOKENS)) + text[at + 1:]
        elif kind == "delete" and n:
            text = text[:at] + text[at + draw(st.integers(1, 12)):]
        elif kind == "insert":
            text = text[:at] + draw(st.one_of(st.sampled_from(TOKENS), st.text(max_size=8))) + text[at:]
        elif kind in ("dup", "drop", "swap"):
            lines = text.splitlines(keepends=True)
            if lines:
                i = draw(st.integers(0, len(lines) - 1))
                j = draw(st.integers(0, len(lines) - 1))
                if kind == "dup":
                    lines.insert(i, lines[i])
                elif kind == "drop":
                    del lines[i]
                else:
                    lines[i], lines[j] = lines[j], lines[i]
                text = "".join(lines)
        elif kind == "truncate":
            text = text[:at]
    encoding = draw(st.sampled_from(["utf-8"] * 6 + ["utf-8-sig", "latin-1", "utf-16"]))
    return text.encode(encoding, errors="replace")


def check_one_line(e: NavinterpError) -> None:
    msg = str(e)
    assert msg.strip(), f"{type(e).__name__} without a message"
    assert "\n" not in msg.strip(), f"more than one line: {msg!r}"


def read_fuzzed(name: str, data: bytes) -> None:
    _, fname, call = READERS[name]
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / fname
        p.write_bytes(data)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # numpy's warnings on odd numbers are not the test
            try:
                call(p)
            except NavinterpError as e:
                check_one_line(e)


@pytest.mark.parametrize("name", list(READERS))
def test_readers_take_their_seed(name):
    seed, fname, call = READERS[name]
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / fname
        p.write_text(seed, encoding="utf-8")
        call(p)  # the unmutated seed reads cleanly: the mutations start from a valid file


@pytest.mark.parametrize("name", list(READERS))
@FUZZ
@given(data=st.data())
def test_reader_fuzz_mutated(name, data):
    read_fuzzed(name, data.draw(mutated(READERS[name][0])))


@pytest.mark.parametrize("name", ["generic-csv detected", "fixes-csv", "rtklib-pos", "ms-indoor", "board-log"])
@FUZZ
@given(raw=st.one_of(st.binary(max_size=300), st.text(max_size=300).map(str.encode)))
def test_reader_fuzz_arbitrary(name, raw):
    read_fuzzed(name, raw)


# ------------------------------------------------------------------ interpolate

METHODS = ["auto", "parallel-double", "free-double", "free-strapdown", "parallel-heading", "free-heading",
           "smoother", "straight-line", "fit-tracks", "gundog"]
SPECIAL = [np.nan, np.inf, -np.inf, 0.0, 1e300, -1e-300]


@st.composite
def series(draw, n: int, scale: float, offset: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    kind = draw(st.sampled_from(["smooth", "smooth", "noise", "constant"]))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    t = np.arange(n)
    if kind == "smooth":
        a = scale * np.stack([np.sin(t * draw(st.floats(0.01, 1.0)) + k) for k in range(3)], axis=1)
    elif kind == "noise":
        a = scale * rng.standard_normal((n, 3))
    else:
        a = np.zeros((n, 3))
    a = a + np.asarray(offset)
    if n and draw(st.integers(0, 9)) == 0:  # a special value somewhere
        a[draw(st.integers(0, n - 1)), draw(st.integers(0, 2))] = draw(st.sampled_from(SPECIAL))
    return a


@st.composite
def recordings(draw) -> Recording:
    n = draw(st.integers(0, 60))
    dt = draw(st.sampled_from([0.01, 0.005, 0.1, 1e-4]))
    steps = np.full(max(n - 1, 0), dt)
    if n > 2 and draw(st.booleans()):  # a gap, or jitter
        steps[draw(st.integers(0, n - 2))] *= draw(st.sampled_from([3.0, 50.0, 1e5]))
    t = np.concatenate([[draw(st.sampled_from([0.0, 1.5, 1.7e9]))], steps]).cumsum()[:n]
    ch = {"accelerometer": Channel("accelerometer", draw(series(n, 1.0, (0.0, 0.0, 9.81))), "m/s^2", ("x", "y", "z"))}
    if draw(st.integers(0, 5)):
        ch["gyroscope"] = Channel("gyroscope", draw(series(n, 0.3)), "rad/s", ("x", "y", "z"))
    if draw(st.booleans()):
        ch["magnetometer"] = Channel("magnetometer", draw(series(n, 5.0, (20.0, 0.0, -40.0))), "uT",
                                     ("x", "y", "z"))
    if draw(st.integers(0, 3)) == 0:
        ch["speed"] = Channel("speed", np.full(n, draw(st.sampled_from([0.0, 1.2, np.nan]))), "m/s")
    return Recording(t, ch, {"source": "fuzz"})


@st.composite
def fixes_for(draw, rec: Recording) -> Fixes:
    k = draw(st.integers(0, 6))
    t0, t1 = (float(rec.t[0]), float(rec.t[-1])) if len(rec.t) else (0.0, 1.0)
    u = np.sort(np.array(draw(st.lists(st.floats(-0.2, 1.2), min_size=k, max_size=k))))
    t = t0 + u * (t1 - t0)
    if k and draw(st.booleans()):
        t = np.unique(t)
    k = len(t)
    pos = np.array(draw(st.lists(st.tuples(*[st.floats(-50, 50)] * 3), min_size=k, max_size=k))).reshape(k, 3)
    if k and draw(st.booleans()):
        pos[:, 2] = np.nan  # no height
    sigma = None
    if draw(st.booleans()):
        sigma = np.full((k, 3), draw(st.sampled_from([0.05, 0.5, 1e-6, 10.0])))
    try:
        return Fixes(t, pos, sigma)
    except NavinterpError:
        return Fixes(np.zeros(0), np.zeros((0, 3)))


# ------------------------------------------------------------------ tagtools NetCDF files, by structure

_NC_VALUES = st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=64),
                       st.sampled_from([0.0, -1.0, 1e300, 16.0, 5.0, 1.0]))
_NC_ATTRS = {
    # (no NUL and no lone surrogate: HDF5 cannot store them in a string attribute, so no file holds one)
    "sampling_rate": st.one_of(_NC_VALUES, st.text(st.characters(codec="utf-8", exclude_characters="\x00"), max_size=4),
                               st.just("16")),
    "units": st.sampled_from(["g", "m/s2", "m s-2", "microTesla", "uT", "nT", "m H2O", "m", "", "furlongs"]),
    "axes": st.sampled_from(["FRU", "FLU", "NED", "ENU", "XYZ", "FR", "", "frux"]),
    "frame": st.sampled_from(["animal", "tag", "", "sideways"]),
}


@st.composite
def tag_file(draw):
    """A NetCDF file in tagtools' layout with random variables, shapes, attributes and values (a
    missing attribute, a wrong shape, NaN samples, a string rate), or nothing valid at all."""
    spec = {}
    for name in draw(st.lists(st.sampled_from(["A", "M", "G", "P", "T", "S", "POS", "X"]), max_size=6, unique=True)):
        rows = draw(st.integers(0, 40))
        cols = draw(st.sampled_from([None, 1, 2, 3, 4]))
        values = draw(st.lists(_NC_VALUES, min_size=rows * (cols or 1), max_size=rows * (cols or 1)))
        attrs = {k: draw(v) for k, v in _NC_ATTRS.items() if draw(st.booleans())}
        spec[name] = (rows, cols, values, attrs)
    return spec


def _write_tag(path: Path, spec: dict) -> None:
    import h5netcdf

    with h5netcdf.File(path, "w") as nc:
        for name, (rows, cols, values, attrs) in spec.items():
            dims = (f"{name}_rows",) if cols is None else (f"{name}_rows", f"{name}_cols")
            nc.dimensions[f"{name}_rows"] = rows
            if cols is not None:
                nc.dimensions[f"{name}_cols"] = cols
            var = nc.create_variable(name, dims, float)
            shape = (rows,) if cols is None else (rows, cols)
            var[...] = np.asarray(values, dtype=float).reshape(shape)
            var.attrs.update(attrs)


def _read_tag(path: Path) -> str | None:
    """Read a tag file: None when it reads, else the message of its NavinterpError (one line);
    anything else raised is a bug and fails the test."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            navinterp.read(path, format="tagtools-nc")
        except NavinterpError as e:
            check_one_line(e)
            return str(e)
    return None


def _seed_tag(path: Path, rows: int = 20) -> None:
    """A valid small tag file: A (g, FRU) and P (m) at 5 Hz."""
    _write_tag(path, {"A": (rows, 3, [0.0, 0.0, 1.0] * rows, {"sampling_rate": 5.0, "units": "g", "axes": "FRU"}),
                      "P": (rows, None, [float(i) for i in range(rows)], {"sampling_rate": 5.0, "units": "m"})})


@FUZZ
@given(spec=tag_file())
def test_tagtools_nc_fuzz(spec):
    pytest.importorskip("h5netcdf")
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "tag.nc"
        _write_tag(p, spec)
        _read_tag(p)


@FUZZ
@given(data=st.data())
def test_tagtools_nc_bytes_fuzz(data):
    """A valid tag file with bytes flipped, cut or inserted: HDF5's own errors must come out as
    NavinterpError naming the file."""
    pytest.importorskip("h5netcdf")
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "tag.nc"
        _seed_tag(p)
        raw = bytearray(p.read_bytes())
        for _ in range(data.draw(st.integers(1, 8))):
            kind = data.draw(st.sampled_from(["flip", "cut", "insert"]))
            at = data.draw(st.integers(0, max(len(raw) - 1, 0)))
            if kind == "flip" and raw:
                raw[at] ^= 1 << data.draw(st.integers(0, 7))
            elif kind == "cut":
                del raw[at:at + data.draw(st.integers(1, 64))]
            else:
                raw[at:at] = data.draw(st.binary(min_size=1, max_size=16))
        p.write_bytes(bytes(raw))
        _read_tag(p)


@settings(FUZZ, max_examples=EXAMPLES * 3)
@given(data=st.data())
def test_interpolate_fuzz(data):
    rec = data.draw(recordings())
    try:
        fixes = data.draw(fixes_for(rec))
    except NavinterpError:
        return
    method = data.draw(st.sampled_from(METHODS))
    options = {}
    if data.draw(st.integers(0, 3)) == 0:
        options["fix_sigma_m"] = data.draw(st.sampled_from([0.1, 0.0, np.nan, 1e-300]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            sol = navinterp.interpolate(rec, fixes, method, history=data.draw(st.booleans()), **options)
        except NavinterpError as e:
            check_one_line(e)
            return
    assert sol.position.shape == (len(rec.t), 3)


# ------------------------------------------------------------------ what the fuzzing found (regressions)


def _read_text(tmp_path: Path, name: str, text: str, call):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return call(p), p


def test_rtklib_header_without_longitude(tmp_path):
    """A .pos header with latitude but no longitude column was a KeyError."""
    text = POS.replace("longitude(deg)", "nanongitude(deg)")
    with pytest.raises(navinterp.FormatError, match=r"line 2: position columns .*only latitude\(deg\) longitude"):
        _read_text(tmp_path, "gnss.pos", text, navinterp.read_fixes)


def test_ms_indoor_start_time_not_a_number(tmp_path):
    """`#\\tstartTime:nan574563469442` was a ValueError from int()."""
    text = MS_INDOOR.replace("startTime:1574563469442", "startTime:nan574563469442")
    with pytest.raises(navinterp.FormatError, match=r"line 1, field startTime: header startTime:'nan574563469442'"):
        _read_text(tmp_path, "trace.txt", text, lambda p: navinterp.read(p, format="ms-indoor"))


def _rec(t, acc, gyro) -> Recording:
    return Recording(np.asarray(t, float), {
        "accelerometer": Channel("accelerometer", np.asarray(acc, float), "m/s^2", ("x", "y", "z")),
        "gyroscope": Channel("gyroscope", np.asarray(gyro, float), "rad/s", ("x", "y", "z"))}, {"source": "fuzz"})


def test_smoother_core_error_is_a_navinterp_error():
    """The navigation filter's 'covariance not positive definite' (a 1000 s gap) was a ValueError."""
    rec = _rec([0.0, 1000.0, 1000.01], [[0, 0.84, 10.7], [0.84, 0.91, 9.95], [0.91, 0.14, 9.05]],
               [[0, 0.25, 0.27], [0.25, 0.27, 0.04], [0.27, 0.04, -0.23]])
    fixes = Fixes(np.array([500.005]), np.zeros((1, 3)))
    try:
        navinterp.interpolate(rec, fixes, "smoother")
    except NavinterpError as e:
        check_one_line(e)


def test_a_sensor_value_beyond_any_reading_is_named():
    """A gyro sample of 1e300 rad/s was a LinAlgError from parallel-heading's least squares."""
    rec = _rec([0.0, 0.01, 0.02], [[0, 0.84, 10.7], [0.84, 0.91, 9.95], [0.91, 0.14, 9.05]],
               [[0, 0.25, 0.27], [1e300, -0.04, 0.19], [0.27, 0.04, -0.23]])
    fixes = Fixes(np.array([0.0, 0.02]), np.zeros((2, 3)))
    with pytest.raises(NavinterpError, match=r"fuzz: gyroscope at sample 1 \(t = 0.01 s\) is .* beyond ±1e\+09"):
        navinterp.interpolate(rec, fixes, "parallel-heading")


@pytest.mark.parametrize("stamp", ["157415741574563469452", "1_574563469465", "+1574563469465"])
def test_ms_indoor_time_stamp_not_unix_ms(tmp_path, stamp):
    """A 21-digit stamp was an OverflowError (int64 arrays); int() took "1_..." and "+..."."""
    text = MS_INDOOR.replace("1574563469465\t", f"{stamp}\t", 1)
    with pytest.raises(navinterp.MalformedLinesError, match=r"line 4.*is not a time in ms"):
        _read_text(tmp_path, "trace.txt", text, lambda p: navinterp.read(p, format="ms-indoor"))


@pytest.mark.parametrize(("date", "time"), [("2025/00/08", "19:34:18.499"), ("2025/13/08", "19:34:18.499"),
                                            ("2025/02/30", "19:34:18.499"), ("2025/07/40", "19:34:18.499"),
                                            ("2025/07/08", "25:34:18.499"), ("2025/07/08", "19:61:18.499"),
                                            ("2025/07/08", "19:34:75.000"), ("2370", "nan"), ("2370", "700000")])
def test_rtklib_date_out_of_range(tmp_path, date, time):
    """Month 0 was a ValueError from calendar.timegm (found by the long hypothesis run); day 40 was
    taken as 9 August."""
    text = POS.replace("2025/07/08 19:34:18.499", f"{date} {time}", 1)
    with pytest.raises(navinterp.MalformedLinesError, match=r"line 3.*is not a GPST date and time"):
        _read_text(tmp_path, "gnss.pos", text, navinterp.read_fixes)


@pytest.mark.parametrize(("spec", "message"), [
    ({"A": (0, 3, [], {"sampling_rate": 1.0, "units": "g"})}, "has no samples"),
    ({"A": (1, 3, [0.0, 0.0, 0.0], {"sampling_rate": 1.0, "units": "microTesla"})}, "not a unit of acceleration"),
])
def test_tagtools_nc_found_by_fuzzing(tmp_path, spec, message):
    """Found by test_tagtools_nc_fuzz: an empty A was an IndexError, a magnetometer unit on A a
    ValueError from the unit conversion; both are now one-line errors naming the variable."""
    pytest.importorskip("h5netcdf")
    p = tmp_path / "tag.nc"
    _write_tag(p, spec)
    with pytest.raises(NavinterpError, match=message) as e:
        navinterp.read(p, format="tagtools-nc")
    check_one_line(e.value)
    assert "variable A" in str(e.value)


def test_a_damaged_tag_file_is_a_format_error(tmp_path):
    """Found by test_tagtools_nc_bytes_fuzz: a flipped byte in an object header was h5py's KeyError."""
    pytest.importorskip("h5netcdf")
    p = tmp_path / "tag.nc"
    _seed_tag(p)
    raw = bytearray(p.read_bytes())
    hits = 0
    for at in range(0, len(raw), max(1, len(raw) // 200)):
        bad = bytearray(raw)
        bad[at] ^= 0xFF
        p.write_bytes(bytes(bad))
        message = _read_tag(p) or ""
        hits += "damaged" in message or "not a readable" in message
    assert hits > 0  # some damage is seen as such (others leave the data readable)



def test_a_tag_file_that_hangs_the_hdf5_library_is_an_error(monkeypatch):
    """Found by test_tagtools_nc_bytes_fuzz: this damaged file (a byte-mutated tag file) makes the
    HDF5 library loop without end while it reads a dataset's attributes. The reader's child process
    is abandoned after READ_TIME_LIMIT_S and the read is a one-line error naming the file."""
    pytest.importorskip("h5netcdf")
    import multiprocessing as mp

    from navinterp.readers import tagtools_nc

    if "fork" not in mp.get_all_start_methods():
        pytest.skip("the time limit needs fork")
    monkeypatch.setattr(tagtools_nc, "READ_TIME_LIMIT_S", 3.0)
    path = Path(__file__).parent / "data" / "damaged_tag_hangs_hdf5.nc"
    t0 = time.perf_counter()
    with pytest.raises(NavinterpError, match="did not finish reading the file within 3 s") as e:
        navinterp.read(path, format="tagtools-nc")
    assert time.perf_counter() - t0 < 30.0
    check_one_line(e.value)
    assert str(path) in str(e.value)
    with pytest.raises(NavinterpError, match="did not finish reading the file within 3 s"):
        navinterp.read(path)  # format detection reads it too: bounded the same way
