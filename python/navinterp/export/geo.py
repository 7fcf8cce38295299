"""The path and the fixes in geodetic coordinates (WGS-84), for maps: GeoJSON (RFC 7946: a
LineString of the path, a Point per fix; coordinates longitude, latitude degrees, height m) and GPX
1.1 (a track of the path, a waypoint per fix). Needs the geodetic origin of the local ENU frame:
`solution.fixes.geodetic_origin` or one the caller gives (`LocalFrame.to_geodetic`, pymap3d).

Samples whose x or y is not estimated are left out. When the method has no height (z NaN), the
height of the origin is used and the files say so (`height: "origin"`). Coordinates are written at
full float64 precision (`repr`), so converting them back to ENU gives the path within well under 1 mm.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from datetime import datetime, timedelta, timezone
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import NavinterpError
from ..estimate.solution import Solution
from ..model import LocalFrame

GPX_NS = "http://www.topografix.com/GPX/1/1"


def geodetic_origin(solution: Solution, origin: LocalFrame | None = None) -> LocalFrame | None:
    """The origin given, else the fixes' one, else None."""
    return origin if origin is not None else solution.fixes.geodetic_origin


def _require_origin(solution: Solution, origin: LocalFrame | None, what: str) -> LocalFrame:
    o = geodetic_origin(solution, origin)
    if o is None:
        raise NavinterpError(f"{what} needs a geodetic origin: the fixes have none (they are local ENU); give the "
                             "latitude, longitude and height of the ENU origin")
    if solution.frame_name != "ENU":
        raise NavinterpError(f"{what}: the solution is in frame {solution.frame_name!r}, not ENU")
    return o


def _geodetic(enu: np.ndarray, origin: LocalFrame) -> tuple[np.ndarray, np.ndarray, bool]:
    """(lat/lon/h rows, kept mask, height known) for the rows with finite x and y."""
    keep = np.isfinite(enu[:, 0]) & np.isfinite(enu[:, 1])
    sel = enu[keep].copy()
    has_height = bool(np.isfinite(sel[:, 2]).all()) if len(sel) else False
    if not has_height:
        sel[:, 2] = np.where(np.isfinite(sel[:, 2]), sel[:, 2], 0.0)
    return origin.to_geodetic(sel), keep, has_height


def geojson_dict(solution: Solution, origin: LocalFrame | None = None) -> dict[str, Any]:
    """The path (WGS-84 longitude, latitude in degrees, height in m) and the fixes as a GeoJSON
    FeatureCollection; local positions are placed about `origin` (default: the fixes' own)."""
    o = _require_origin(solution, origin, "GeoJSON")
    llh, keep, has_h = _geodetic(solution.position, o)
    coords = [[lon, lat, h] for lat, lon, h in llh.tolist()]
    features: list[dict[str, Any]] = [{
        "type": "Feature",
        "geometry": {"type": "LineString", "coordinates": coords},
        "properties": {"kind": "path", "method": solution.method, "n_points": len(coords),
                       "t_start_s": float(solution.t[keep][0]) if len(coords) else None,
                       "t_end_s": float(solution.t[keep][-1]) if len(coords) else None,
                       "last_fix_time_s": solution.last_fix_time,
                       "height": "estimated" if has_h else "origin"},
    }]
    f = solution.fixes
    fllh, fkeep, _ = _geodetic(f.position, o)
    idx = np.flatnonzero(fkeep)
    for (lat, lon, h), k in zip(fllh.tolist(), idx, strict=True):
        props = {"kind": "fix", "index": int(k), "t_s": float(f.t[k]), "height": "given" if np.isfinite(
            f.position[k, 2]) else "origin"}
        for j, a in enumerate("xyz"):
            if np.isfinite(f.sigma[k, j]):
                props[f"sigma_{a}_m"] = float(f.sigma[k, j])
            if np.isfinite(solution.residuals[k, j]):
                props[f"residual_{a}_m"] = float(solution.residuals[k, j])
        features.append({"type": "Feature", "geometry": {"type": "Point", "coordinates": [lon, lat, h]},
                         "properties": props})
    return {"type": "FeatureCollection", "features": features,
            "properties": {"origin": {"lat_deg": o.lat0, "lon_deg": o.lon0, "h_m": o.h0},
                           "coordinates": "longitude degrees, latitude degrees, height m (WGS-84)"}}


def write_geojson(solution: Solution, path: str | Path, origin: LocalFrame | None = None) -> Path:
    """Write the path (LineString) and the fixes (Points) as GeoJSON. Returns the path."""
    path = Path(path)
    from .atomic import write_text

    write_text(path, json.dumps(geojson_dict(solution, origin), allow_nan=False) + "\n")
    return path


def read_geojson(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """(path lat/lon/h (N, 3), fixes lat/lon/h (M, 3)) degrees, degrees, metres from `write_geojson`'s file."""
    d = json.loads(Path(path).read_text(encoding="utf-8"))
    line, points = None, []
    for feat in d["features"]:
        g = feat["geometry"]
        if g["type"] == "LineString":
            line = np.array(g["coordinates"], dtype=np.float64).reshape(-1, 3)
        elif g["type"] == "Point":
            points.append(g["coordinates"])
    if line is None:
        raise NavinterpError(f"{path}: no LineString in the GeoJSON")
    pts = np.array(points, dtype=np.float64).reshape(-1, 3)
    return line[:, [1, 0, 2]], pts[:, [1, 0, 2]]


def write_gpx(solution: Solution, path: str | Path, origin: LocalFrame | None = None,
              epoch: datetime | None = None) -> Path:
    """Write the path as a GPX 1.1 track and the fixes as waypoints. With `epoch` (the absolute time
    of t = 0, timezone-aware) every point gets its UTC time; without, the times are left out (GPX
    times are absolute) and the track's description says so. Returns the path."""
    path = Path(path)
    o = _require_origin(solution, origin, "GPX")
    ET.register_namespace("", GPX_NS)
    root = ET.Element(f"{{{GPX_NS}}}gpx", {"version": "1.1", "creator": "navinterp"})
    meta = ET.SubElement(root, f"{{{GPX_NS}}}metadata")
    ET.SubElement(meta, f"{{{GPX_NS}}}desc").text = (
        f"navinterp {solution.method}; ENU origin lat {o.lat0!r} deg, lon {o.lon0!r} deg, h {o.h0!r} m (WGS-84)")

    def stamp(el: ET.Element, t: float) -> None:
        if epoch is not None:  # a naive epoch is taken as UTC
            base = epoch if epoch.tzinfo is not None else epoch.replace(tzinfo=timezone.utc)
            when = (base + timedelta(seconds=float(t))).astimezone(timezone.utc)
            ET.SubElement(el, f"{{{GPX_NS}}}time").text = when.strftime("%Y-%m-%dT%H:%M:%S.%fZ")

    f = solution.fixes
    fllh, fkeep, _ = _geodetic(f.position, o)
    for (lat, lon, h), k in zip(fllh.tolist(), np.flatnonzero(fkeep), strict=True):
        w = ET.SubElement(root, f"{{{GPX_NS}}}wpt", {"lat": repr(lat), "lon": repr(lon)})
        ET.SubElement(w, f"{{{GPX_NS}}}ele").text = repr(h)
        stamp(w, f.t[k])
        ET.SubElement(w, f"{{{GPX_NS}}}name").text = f"fix {int(k)}"
        ET.SubElement(w, f"{{{GPX_NS}}}desc").text = f"t = {float(f.t[k])!r} s"
    trk = ET.SubElement(root, f"{{{GPX_NS}}}trk")
    ET.SubElement(trk, f"{{{GPX_NS}}}name").text = f"navinterp path ({solution.method})"
    llh, keep, has_h = _geodetic(solution.position, o)
    desc = f"t {float(solution.t[0])!r} .. {float(solution.t[-1])!r} s; last fix at {solution.last_fix_time!r} s"
    if epoch is None:
        desc += "; no absolute time known, point times left out"
    if not has_h:
        desc += "; height not estimated: the origin's height"
    ET.SubElement(trk, f"{{{GPX_NS}}}desc").text = desc
    seg = ET.SubElement(trk, f"{{{GPX_NS}}}trkseg")
    for (lat, lon, h), t in zip(llh.tolist(), solution.t[keep], strict=True):
        p = ET.SubElement(seg, f"{{{GPX_NS}}}trkpt", {"lat": repr(lat), "lon": repr(lon)})
        ET.SubElement(p, f"{{{GPX_NS}}}ele").text = repr(h)
        stamp(p, t)
    from .atomic import atomic_write

    with atomic_write(path) as tmp:
        ET.ElementTree(root).write(tmp, encoding="utf-8", xml_declaration=True)
    return path


def read_gpx(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """(track lat/lon/h (N, 3), waypoints lat/lon/h (M, 3)) from a GPX file."""
    root = ET.parse(path).getroot()
    ns = {"g": GPX_NS}

    def rows(elements):
        return np.array([[float(e.get("lat")), float(e.get("lon")), float(e.findtext("g:ele", "nan", ns))]
                         for e in elements], dtype=np.float64).reshape(-1, 3)

    return rows(root.iterfind(".//g:trkpt", ns)), rows(root.iterfind("g:wpt", ns))
