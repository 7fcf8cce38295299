"""Every public function and class of the API has a docstring (the API reference is built from
them: mkdocs.yml, docs/api/), and so do their public methods and properties."""

import importlib
import inspect

# the packages' public names (their __all__, else the names not starting with "_" defined in
# navinterp), and the modules whose classes the API reference shows
PACKAGES = ["navinterp", "navinterp.estimate", "navinterp.attitude", "navinterp.readers"]
DOCUMENTED = {
    "navinterp.estimate.double_integration": ["Options", "DoubleIntegration", "TooFewFixesError"],
    "navinterp.estimate.strapdown_fit": ["StrapdownOptions"],
    "navinterp.estimate.heading_integration": ["HeadingOptions"],
    "navinterp.estimate.baselines": ["BaselineOptions"],
    "navinterp.estimate.navigation_filter": ["SmootherOptions", "NavigationSmoother"],
    "navinterp.attitude.smoother": ["SmootherOptions"],
    "navinterp.export": ["write_recording", "write_fixes"],
    "navinterp.export.path": ["write_path", "read_path", "write_residuals", "read_residuals", "PathTable"],
    "navinterp.export.calibration": ["write_calibration", "read_calibration"],
    "navinterp.export.geo": ["write_geojson", "read_geojson", "write_gpx", "read_gpx"],
    "navinterp.export.manifest": ["verify_set", "OutputSet"],
}


def _objects():
    for name in PACKAGES:
        mod = importlib.import_module(name)
        names = getattr(mod, "__all__", None) or [n for n in vars(mod) if not n.startswith("_")]
        for n in names:
            yield f"{name}.{n}", getattr(mod, n)
    for name, names in DOCUMENTED.items():
        mod = importlib.import_module(name)
        for n in names:
            yield f"{name}.{n}", getattr(mod, n)


def _undocumented() -> list[str]:
    missing, seen = [], set()
    for qualname, obj in _objects():
        if not (inspect.isclass(obj) or inspect.isfunction(obj)) or id(obj) in seen:
            continue
        if not obj.__module__.startswith("navinterp"):
            continue  # an imported helper (typing, dataclasses)
        seen.add(id(obj))
        doc = (obj.__doc__ or "").strip()
        if not doc or (inspect.isclass(obj) and doc.startswith(f"{obj.__name__}(")):  # a dataclass's generated one
            missing.append(qualname)
        if inspect.isclass(obj):
            for attr, value in vars(obj).items():
                f = value.fget if isinstance(value, property) else getattr(value, "__func__", value)
                if not attr.startswith("_") and inspect.isfunction(f) and not (f.__doc__ or "").strip():
                    missing.append(f"{qualname}.{attr}")
    return missing


def test_public_api_has_docstrings():
    # navinterp.interpolate and navinterp.orient (imported on first use) are among them
    assert _undocumented() == []

