"""The report in headless Chromium: it renders without JavaScript errors, the plan view holds the
expected points, and a screenshot is not blank.

Chromium: Debian's `chromium` package. Without it the test skips, or fails when
NAVINTERP_REQUIRE_BROWSER=1 (CI)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import zlib

import numpy as np
import pytest
from plotly.offline import get_plotlyjs

from navinterp.report import write_report
from navinterp.report.example import simulated
from navinterp.report.html import ellipses

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run", "--virtual-time-budget=30000"]

# collects uncaught errors, rejected promises and console.error calls into the DOM
ERROR_HOOK = """<script>
window.__errors = [];
window.addEventListener('error', function (e) { window.__errors.push('error: ' + e.message); });
window.addEventListener('unhandledrejection', function (e) { window.__errors.push('rejection: ' + e.reason); });
(function () { var ce = console.error; console.error = function () {
  window.__errors.push('console.error: ' + Array.prototype.join.call(arguments, ' '));
  ce.apply(console, arguments); }; })();
window.addEventListener('load', function () { setTimeout(function () {
  var pre = document.createElement('pre'); pre.id = 'js-errors'; pre.textContent = JSON.stringify(window.__errors);
  document.body.appendChild(pre); }, 3000); });
</script>"""


def chromium() -> str:
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        msg = "chromium not found: install Debian's package (apt-get install -y chromium) to run the browser test"
        if os.environ.get("NAVINTERP_REQUIRE_BROWSER") == "1":
            pytest.fail(msg)
        pytest.skip(msg)
    return exe


def run_chromium(exe, tmp_path, *args):
    profile = tmp_path / f"profile{len(list(tmp_path.iterdir()))}"
    profile.mkdir()
    r = subprocess.run([exe, *FLAGS, f"--user-data-dir={profile}", "--enable-logging=stderr", "--v=0", *args],
                       capture_output=True, text=True, timeout=180)
    assert r.returncode == 0, r.stderr[-3000:]
    return r


def png_pixels(path) -> np.ndarray:
    """Decode an 8-bit RGB/RGBA, non-interlaced PNG with zlib (what Chromium writes)."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, w = 8, b"", 0
    while pos < len(data):
        n = int.from_bytes(data[pos:pos + 4], "big")
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, ctype, interlace = (int.from_bytes(body[0:4], "big"), int.from_bytes(body[4:8], "big"),
                                             body[8], body[9], body[12])
            assert depth == 8 and ctype in (2, 6) and interlace == 0
            ch = 3 if ctype == 2 else 4
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw = np.frombuffer(zlib.decompress(idat), dtype=np.uint8).reshape(h, 1 + w * ch)
    out = np.zeros((h, w * ch), dtype=np.int32)
    prev = np.zeros(w * ch, dtype=np.int32)
    for y in range(h):  # undo the PNG row filters
        f, line = raw[y, 0], raw[y, 1:].astype(np.int32)
        cur = np.zeros_like(prev)
        if f == 0:
            cur = line
        elif f == 2:
            cur = (line + prev) & 255
        else:
            for x in range(w * ch):
                a = cur[x - ch] if x >= ch else 0
                b, c = prev[x], (prev[x - ch] if x >= ch else 0)
                if f == 1:
                    p = a
                elif f == 3:
                    p = (a + b) // 2
                else:
                    pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                    p = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                cur[x] = (line[x] + p) & 255
        out[y], prev = cur, cur
    return out.reshape(h, w, ch)[:, :, :3]


@pytest.fixture(scope="module")
def example():
    return simulated("free-path", seed=1)


def test_report_renders_in_chromium(tmp_path, example):
    exe = chromium()
    sol = example.solution
    report = write_report(sol, tmp_path / "report.html", recording=example.recording, reference=example.checkpoints)
    text = report.read_text(encoding="utf-8")
    assert "<script src=" not in text.replace(get_plotlyjs(), "")  # nothing fetched: plotly.js is inline
    hooked = tmp_path / "hooked.html"
    hooked.write_text(text.replace("<head>", "<head>" + ERROR_HOOK, 1), encoding="utf-8")

    r = run_chromium(exe, tmp_path, "--dump-dom", hooked.as_uri())
    dom = r.stdout
    assert re.search(r'<body[^>]*data-rendered="(\d+)"', dom), "plotly did not finish drawing every plot"
    errors = re.search(r'<pre id="js-errors">(.*?)</pre>', dom, re.S)
    assert errors is not None, "the error hook did not run"
    assert errors.group(1) == "[]", f"JavaScript errors: {errors.group(1)}"
    assert not re.findall(r"CONSOLE.*(Uncaught|Error)", r.stderr)

    plan = dom[dom.index('id="plan-view"'):dom.index('id="position-time"')]
    lines = [d.count("L") + 1 for d in re.findall(r'class="js-line"[^>]*?d="([^"]+)"', plan)
             + re.findall(r'd="([^"]+)"[^>]*?class="js-line"', plan) if "L" in d]
    n_interp = int((~sol.extrapolated).sum())
    n_extrap = int(sol.extrapolated.sum())
    _, _, n_ellipses = ellipses(sol.position, sol.position_sigma, max(1, len(sol.t) // 60))
    assert lines.count(n_interp) == 1, sorted(set(lines))
    assert lines.count(n_extrap + 1) == 1  # joined to the last interpolated sample
    assert lines.count(33) == n_ellipses > 50
    # markers: every fix and every withheld reference point
    assert plan.count('class="point"') == len(sol.fixes) + len(example.checkpoints)
    for pid in ("position-time", "velocity-time", "attitude-time", "residuals", "magnetic-disturbance",
                "error-time", "sensor-data"):
        assert f'id="{pid}"' in dom and "main-svg" in dom[dom.index(f'id="{pid}"'):][:20000], pid


def test_screenshot_is_not_blank(tmp_path, example):
    exe = chromium()
    report = write_report(example.solution, tmp_path / "report.html", reference=example.reference)
    shot = tmp_path / "shot.png"
    run_chromium(exe, tmp_path, f"--screenshot={shot}", "--window-size=1000,900", report.as_uri())
    px = png_pixels(shot)
    assert px.shape[:2] == (900, 1000)
    assert px.std() > 20  # a blank page has ~0
    # the blue of the path is drawn (plotly's #1f77b4)
    blue = (np.abs(px[:, :, 0] - 0x1F) < 30) & (np.abs(px[:, :, 1] - 0x77) < 30) & (np.abs(px[:, :, 2] - 0xB4) < 30)
    assert blue.sum() > 200
    dest = os.environ.get("NAVINTERP_SCREENSHOT")
    if dest:
        shutil.copy(shot, dest)
