"""The interpolation methods by name, and `auto`: the best method the data supports, with the
reason. Each entry states its unknowns and the fixes it needs; the implementations live in their
own modules (double_integration, heading_integration, baselines).

The method contract: each registered `Method` has
- `options_type`: its typed options dataclasses (`option_specs`, "module:Class" in
  navinterp.estimate, imported when asked: those modules load scipy); its options are their fields
  plus the keyword parameters of `fit` (`method_options.accepted_options`, `check_options`);
- `requirements(recording, fixes, options=None) -> Requirements`: what it needs that the data lacks
  (`missing`, sentences such as "a gyroscope channel" or "fixes at 3 or more distinct times on x
  (2 given)") and what it does without (`can_do_without`, "no magnetometer: …"), from the channels
  and fix counts its fit code checks (`navinterp.estimate.requirements`); `ok` when nothing is
  missing. `interpolate` with a named method fails with those sentences before fitting; `auto`
  skips the candidates whose requirements fail and names them in its note; `explain` tabulates
  them for every method;
- `fit(recording, fixes, **options) -> Solution` (the bare fit), and `solve(recording, fixes,
  options)` with `options` an instance of its options dataclasses (or a dict, or a list of them),
  checked against the method's options and requirements first, as `interpolate` does."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from itertools import pairwise
from typing import TYPE_CHECKING

import numpy as np
from threadpoolctl import threadpool_limits

from ..errors import NavinterpError
from ..model import Fixes, Recording, gap_note
from ..solution import Solution
from . import requirements as req
from .requirements import Requirements

if TYPE_CHECKING:
    from .loo_sigma import Fold


@dataclass(frozen=True)
class Method:
    """A registered method: its `--method` name, what it models, its options dataclasses
    (`option_specs`, "module:Class"), what it needs of the data (`requirements`) and its `fit`."""

    name: str
    description: str
    unknowns: str
    minimum_fixes: str
    fit: Callable[..., Solution]
    option_specs: tuple[str, ...] = ()
    requirements: Callable[..., Requirements] = req.unstated

    @property
    def options_type(self) -> tuple[type, ...]:
        """The options dataclasses the method's `**options` go to (imports their modules)."""
        import importlib

        out = []
        for spec in self.option_specs:
            module, cls = spec.split(":")
            out.append(getattr(importlib.import_module(f"{__package__}.{module}"), cls))
        return tuple(out)

    def solve(self, recording: Recording, fixes: Fixes, options: object = None) -> Solution:
        """This method's path through `fixes` (`interpolate(recording, fixes, self.name, options=options)`):
        `options` an instance of one of `options_type` (or a dict, or a list of them)."""
        return interpolate(recording, fixes, self.name, options=options)


METHODS: dict[str, Method] = {}


def register(name: str, description: str, unknowns: str, minimum_fixes: str, *, options: tuple[str, ...],
             requirements: Callable[..., Requirements]):
    def deco(fn: Callable[..., Solution]) -> Callable[..., Solution]:
        METHODS[name] = Method(name, description, unknowns, minimum_fixes, fn, options, requirements)
        return fn

    return deco


def explain(recording: Recording, fixes: Fixes, options: dict | None = None) -> str:
    """One line per method: whether it can run on these data, what it lacks, what it does without."""
    lines = []
    for name, m in METHODS.items():
        r = m.requirements(recording, fixes, options or {})
        text = f"{name}: " + ("can run" if r.ok else "needs " + "; ".join(r.missing))
        if r.can_do_without:
            text += " (" + "; ".join(r.can_do_without) + ")"
        lines.append(text)
    return "\n".join(lines)


def check_requirements(name: str, recording: Recording, fixes: Fixes, options: dict) -> None:
    """An error naming what `name` needs and the data lack, before any fitting: a TooFewFixesError
    when only fixes are lacking, else a NavinterpError."""
    r = METHODS[name].requirements(recording, fixes, options)
    if r.ok:
        return
    text = f"{name} needs {'; '.join(r.missing)}"
    if all(m.startswith(("fixes ", "a fix ")) for m in r.missing):
        from .fix_checks import TooFewFixesError

        raise TooFewFixesError(text)
    raise NavinterpError(text)


def _attitude(recording: Recording, smoothing: bool | str = "auto", declination_deg: float = 0.0):
    """Attitude body → ENU per sample from the gyro-aided filter (with magnetic-disturbance
    detection), as the orient stage gives it. `smoothing` "auto": the forward-backward smoother
    when the recording starts and ends at rest and never moves for more than 45 s without a rest
    (the smoother re-estimates the gyro offsets at rests and runs gyro-only between them)."""
    from ..attitude import orient

    if smoothing == "auto":
        from .stillness import still_intervals

        rests = still_intervals(recording)
        t0, t1 = recording.t[0], recording.t[-1]
        ends = bool(rests) and rests[0][0] <= t0 + 0.5 and rests[-1][1] >= t1 - 0.5
        gaps = [b[0] - a[1] for a, b in pairwise(rests)]
        smoothing = ends and max(gaps, default=0.0) <= 45.0
    from ..attitude.options import FilterOptions

    # the complementary filter, not orient's default real-time filter: double integration needs the
    # tilt under a sustained centripetal acceleration, which the real-time filter's 3 s low-pass of
    # the specific force lets through (MEMS circle, free-double: 5.06 m with this filter, 13.85 m
    # with the real-time one; benchmarks/README.md). Explicit so that it does not hinge on `options`.
    est = orient(recording, smooth=bool(smoothing), realtime=False,
                 options=FilterOptions(declination_deg=declination_deg))
    est.notes.append("forward-backward smoothed between rests" if smoothing else "forward filter (not smoothed)")
    return est


def _with_attitude(sol: Solution, est) -> Solution:
    """Carry the orient stage's notes and disturbance mask into a solution."""
    sol.notes.extend(f"attitude: {n}" for n in est.notes)
    if est.disturbance is not None:
        sol.metadata["magnetic_disturbance"] = est.disturbance.mask
    return sol


@register("parallel-double", "parallel board, double integration: the board keeps its orientation, its axes "
          "are those of the fixes' frame", "per axis: scale, offset, start position (start velocity 0 at rest)",
          "3 distinct fix times per estimated axis (4 if not starting at rest)",
          options=("double_integration:Options",), requirements=req.parallel_double)
def _parallel_double(recording: Recording, fixes: Fixes, **options) -> Solution:
    from .double_integration import DoubleIntegration, Options

    return DoubleIntegration("parallel-double", Options(**options)).fit(recording, fixes)


@register("free-double", "free-moving board, double integration: attitude from the gyro-aided filter, specific "
          "force rotated into ENU before gravity is removed", "per body axis: scale, offset; start position and "
          "velocity", "3 distinct fix times per estimated axis (4 if not starting at rest)",
          options=("double_integration:Options",), requirements=req.free_double)
def _free_double(recording: Recording, fixes: Fixes, attitude: np.ndarray | None = None,
                 attitude_smoothing: bool | str = "auto", **options) -> Solution:
    from .double_integration import DoubleIntegration, Options

    if attitude is not None:
        return DoubleIntegration("free-double", Options(**options)).fit(recording, fixes, attitude=attitude)
    est = _attitude(recording, attitude_smoothing)
    return _with_attitude(DoubleIntegration("free-double", Options(**options)).fit(recording, fixes, attitude=est.q),
                          est)


@register("free-strapdown", "free-moving board, strapdown: the gyro integrated once, its errors (initial attitude, "
          "offset, scale, misalignment) and the magnetometer's hard iron solved from the fixes and the compass "
          "with the accelerometer calibration (Levenberg–Marquardt)", "as free-double, plus initial attitude, gyro "
          "offset, scale and cross-axis terms (priors), hard iron", "as free-double",
          options=("double_integration:Options", "strapdown_fit:StrapdownOptions"), requirements=req.free_strapdown)
def _free_strapdown(recording: Recording, fixes: Fixes, **options) -> Solution:
    from ..attitude import orient
    from ..attitude.options import FilterOptions
    from .strapdown_fit import StrapdownFit, split_options

    options.setdefault("segment_bias_sigma_m_s2", 0.1)  # the attitude errors are modelled: a small residual bias
    di_options, options_ = split_options(options)
    est = orient(recording, options=FilterOptions(declination_deg=options_.declination_deg))
    if est.initial_offset is not None:
        offset = est.initial_offset.offset
    else:  # no initial rest: the filter's offset estimate over the recording
        offset = np.median(est.bias, axis=0)
    mask = est.disturbance.mask if est.disturbance is not None else None
    sol = StrapdownFit(di_options, options_).fit(recording, fixes, est.q[0], offset, mask)
    return _with_attitude(sol, est)


@register("parallel-heading", "parallel board, single integration with heading: speed × tilt-compensated compass "
          "heading", "speed (constant, scale of a speed channel, or scale/offset/start of the integrated "
          "along-track accelerometer), heading offset, start position, optional current",
          "2 fixes with x and y (3 with speed from the accelerometer)",
          options=("heading_integration:HeadingOptions",), requirements=req.parallel_heading)
def _parallel_heading(recording: Recording, fixes: Fixes, heading: np.ndarray | None = None,
                      speed_values: np.ndarray | None = None, **options) -> Solution:
    from .heading_integration import HeadingIntegration, HeadingOptions

    return HeadingIntegration(HeadingOptions(**options)).fit(recording, fixes, heading=heading, speed=speed_values)


@register("free-heading", "free-moving board, single integration with heading: the travel axis's azimuth from the "
          "attitude filter", "as parallel-heading", "as parallel-heading",
          options=("heading_integration:HeadingOptions",), requirements=req.free_heading)
def _free_heading(recording: Recording, fixes: Fixes, attitude: np.ndarray | None = None,
                  speed_values: np.ndarray | None = None, attitude_smoothing: bool | str = "auto",
                  **options) -> Solution:
    from .heading_integration import FreeHeadingIntegration, HeadingOptions

    method = FreeHeadingIntegration(HeadingOptions(**options))
    if attitude is not None:
        return method.fit(recording, fixes, attitude=attitude, speed=speed_values)
    # the declination turns the filter's magnetic heading into a true one
    est = _attitude(recording, attitude_smoothing, float(options.get("declination_deg", 0.0)))
    return _with_attitude(method.fit(recording, fixes, attitude=est.q, speed=speed_values), est)


@register("smoother", "navigation filter and smoother: error-state Kalman filter forward, Rauch–Tung–Striebel "
          "smoother backward, aided by the fixes, zero velocity (stances, rests), the non-holonomic constraint of "
          "vehicles and fix velocities; needs no magnetometer", "position, velocity, attitude, accelerometer and gyro "
          "bias per sample (15 error states); heading by hypotheses; IMU-to-fix clock offset", "1 fix",
          options=("navigation_filter:SmootherOptions",), requirements=req.smoother)
def _smoother(recording: Recording, fixes: Fixes, **options) -> Solution:
    from .navigation_filter import NavigationSmoother, options_from

    return NavigationSmoother(options_from(**options)).fit(recording, fixes)


@register("straight-line", "baseline: straight lines between the fixes, linear in time", "none",
          "2 fixes",
          options=("baselines:BaselineOptions",), requirements=req.straight_line)
def _straight_line(recording: Recording, fixes: Fixes, **options) -> Solution:
    from .baselines import BaselineOptions, StraightLine

    return StraightLine(BaselineOptions(**options)).fit(recording, fixes)


@register("fit-tracks", "baseline: dead reckoning with the misfit spread linearly in time between fixes "
          "(tagtools fit_tracks)", "none (speed given or assumed)", "2 fixes with x and y",
          options=("baselines:BaselineOptions",), requirements=req.fit_tracks)
def _fit_tracks(recording: Recording, fixes: Fixes, heading: np.ndarray | None = None, **options) -> Solution:
    from .baselines import BaselineOptions, DeadReckoningLinear

    return DeadReckoningLinear(BaselineOptions(**options)).fit(recording, fixes, heading=heading)


@register("gundog", "baseline: dead reckoning rotated and scaled per segment onto the fixes (Gundog.Tracks)",
          "per segment: rotation and scale", "2 fixes with x and y",
          options=("baselines:BaselineOptions",), requirements=req.gundog)
def _gundog(recording: Recording, fixes: Fixes, heading: np.ndarray | None = None,
            speed_values: np.ndarray | None = None, **options) -> Solution:
    from .baselines import BaselineOptions, RotateScale

    return RotateScale(BaselineOptions(**options)).fit(recording, fixes, heading=heading, speed=speed_values)


@register("pdr", "pedestrian dead reckoning: steps detected in the accelerometer, Weinberg step lengths with one "
          "coefficient per walker calibrated from the fixes, the gyro heading fused with the magnetometer where it is "
          "undisturbed; bounded rotate-and-scale per segment onto the fixes", "step coefficient (per walker); per "
          "segment: rotation and scale near the neighbours' (priors)", "2 fixes with x and y",
          options=("baselines:BaselineOptions", "pedestrian:StepOptions"), requirements=req.pdr)
def _pdr(recording: Recording, fixes: Fixes, heading: np.ndarray | None = None,
         attitude: np.ndarray | None = None, **options) -> Solution:
    from dataclasses import fields

    from .baselines import BaselineOptions
    from .pedestrian import PedestrianDeadReckoning, StepOptions

    step_names = {f.name for f in fields(StepOptions)}
    steps = StepOptions(**{k: v for k, v in options.items() if k in step_names})
    base = BaselineOptions(**{k: v for k, v in options.items() if k not in step_names})
    return PedestrianDeadReckoning(base, steps).fit(recording, fixes, heading=heading, attitude=attitude)


def _turning(recording: Recording) -> bool:
    from .stillness import turning

    return turning(recording)


# the fraction of the samples on which the depth-rate speed must be measured (steep, below 1 m) for
# auto to try it: below, what fit-tracks integrates is mostly the bridge between those samples, each
# segment's scaled to its chord — a speed per segment from the fixes, which parallel-heading (speed per
# segment) fits with their σ. Set after seeing the fur seal's scores (15 %: in one of its folds the
# candidate won the 3 inner folds by chance and missed by 558 m); the simulated whale's is 40–44 %.
MIN_DEPTH_RATE_COVERAGE = 0.25


def _depth_rate_coverage(recording: Recording) -> float:
    """The fraction of the samples with a depth-rate speed (`animal_speed.depth_rate_speed`)."""
    from .animal_speed import depth_rate_speed

    try:
        return float(np.isfinite(depth_rate_speed(recording)).mean())
    except NavinterpError:  # a depth channel it cannot read (unit, too few samples): none
        return 0.0


def candidates(recording: Recording) -> dict[str, dict]:
    """Method variants worth trying on this recording: name -> options."""
    out: dict[str, dict] = {"parallel-double": {}}
    turning = _turning(recording)
    if turning:
        out["free-double"] = {}
        out["free-strapdown"] = {}
    if "magnetometer" in recording or "gyroscope" in recording:
        from .heading_integration import step_activity

        steps = step_activity(recording)
        out["parallel-heading"] = {}
        if not ("gyroscope" in recording and "accelerometer" in recording):
            # a walker carries no current: on step activity the constant drift velocity only absorbed the
            # heading offset and step-length errors that pdr (below) models as such, per segment; kept
            # where pdr cannot run. As a candidate beside pdr it won the cross-validation by chance on
            # ms-indoor 5dd9efa7 (4 folds; 0.96 m at the withheld waypoints against pdr's 0.64 m)
            out["parallel-heading (step activity, current)"] = {
                "speed_values": steps, "options": {"speed": "channel", "current": True}}
        if "gyroscope" in recording:
            out["free-heading (step activity)"] = {"speed_values": steps, "options": {"speed": "channel"}}
        if "magnetometer" in recording:  # dead reckoning with the misfit spread linearly; skipped without a speed
            out["fit-tracks"] = {}
        if "depth" in recording and "accelerometer" in recording and "magnetometer" in recording:
            # a diving animal: a speed per segment between the surface fixes, and the depth-rate speed
            out["parallel-heading (speed per segment)"] = {"options": {"speed": "segments"}}
            if _depth_rate_coverage(recording) >= MIN_DEPTH_RATE_COVERAGE:
                out["fit-tracks (depth-rate speed)"] = {"options": {"speed_channel": "depth-rate"}}
        # per-segment rotate-and-scale: its scale absorbs the speed, so any constant will do
        out["gundog (1 m/s)"] = {"options": {"speed_m_s": 1.0}}
        if "gyroscope" in recording:
            # pedestrian dead reckoning: step activity as the speed (no distance while standing), the
            # gyro's heading (no magnetic disturbances); rotation and scale solved per segment
            out["gundog (step activity, gyro heading)"] = {"speed_values": steps,
                                                           "options": {"heading_source": "gyro"}}
            if "accelerometer" in recording:
                # detected steps and their lengths; the heading fused with the compass, or the gyro's alone
                out["pdr"] = {}
                out["pdr (gyro heading)"] = {"options": {"pdr_heading": "gyro"}}
        if "magnetometer" in recording and "accelerometer" in recording and "speed" not in recording:
            # fit-tracks without a speed channel: the compass heading at a walker's pace, the misfit spread linearly
            out["fit-tracks (1 m/s)"] = {"options": {"speed_m_s": 1.0}}
    if "gyroscope" in recording and "accelerometer" in recording:
        out["smoother"] = {}
    out["straight-line"] = {}
    return out


def _fit_variant(recording: Recording, fixes: Fixes, name: str, spec: dict) -> Solution:
    base = name.split(" (")[0]
    extra = {k: v for k, v in spec.items() if k != "options"}
    return METHODS[base].fit(recording, fixes, **extra, **spec.get("options", {}))


def _with_user_options(name: str, spec: dict, options: dict) -> dict:
    """A candidate's spec with the user's options that its method takes (the user's win)."""
    from .method_options import options_for

    extra = {k: v for k, v in spec.items() if k != "options"}
    opts = dict(spec.get("options", {}))
    for k, v in options_for(name.split(" (")[0], options).items():
        if k in extra:
            extra[k] = v
        else:
            opts[k] = v
    return {**extra, "options": opts}


MAX_CV_WORK = 3e8  # samples × folds × candidates beyond which auto decides by rules alone
# samples × folds beyond which a costly candidate sits out the cross-validation (free-strapdown: 4–7 µs
# per sample and fit at 10⁵ samples, more on a walk in a local frame's eight start headings — 2·10⁶
# is 10–30 s of fits)
MAX_CV_SAMPLE_FOLDS = {"free-strapdown": 2e6}
# fixes beyond which a candidate sits out: free-strapdown's unknowns and equations grow with the
# fixes (a knot and rows per fix): on the rtklib drive's 2000 RTK epochs one fit took 90 s
MAX_CV_FIXES = {"free-strapdown": 400}


# span (s) withheld per fold where the fixes are dense: one epoch of 4 Hz GNSS is bridged by any
# method to centimetres, a gap of this length tells them apart
GAP_S = 10.0


def _unfit(recording: Recording, fixes: Fixes, cands: dict[str, dict]) -> dict[str, str]:
    """The candidates whose method's requirements fail on these data: name -> what is missing."""
    out = {}
    for name, spec in cands.items():
        flat = {k: v for k, v in spec.items() if k != "options"} | spec.get("options", {})
        r = METHODS[name.split(" (")[0]].requirements(recording, fixes, flat)
        if not r.ok:
            out[name] = "; ".join(r.missing)
    return out


def _dense(fixes: Fixes) -> bool:
    """Fixes dense enough that a fold withholds a span of them (≥ 20, median spacing ≤ 1 s)."""
    return len(fixes) >= 20 and float(np.median(np.diff(fixes.t))) <= 1.0


# The σ of the smoother and of free-strapdown is tested at withheld fixes by default
# (`_cross_validate`, as `cross_validate` does) where their fixes are sparse (not `_dense`) and there
# are at least loo_sigma.MIN_FOLDS interior fixes to withhold, within this many samples × folds
# (their refits at ~1 µs per sample: seconds). Their fits meet the fixes, so the misfit at a few
# fixes cannot tell a drift that grows between them from a factor: on the ms-indoor phone walks
# (6–8 waypoints 9–14 s apart) the smoother's fitted σ held the withheld waypoints within 3σ on 68 %
# (NEES 12, 11.5) and free-strapdown's on 55 % (NEES 29, 25), the leave-one-out scale on 100 % for
# both (benchmarks/README.md). Dense fixes keep the fit alone: a fold withholds a 10 s span there,
# shorter than the outages σ is read in, and the refits cost a run each. The other methods' σ
# already holds their withheld fixes (free-double: the scale changed no row of bench_coverage
# --quick) or is left to `cross_validate`.
SPARSE_LOO_SAMPLE_FOLDS = 5e6
SPARSE_LOO_METHODS = frozenset({"smoother", "free-strapdown"})  # empty: σ as before (the benchmarks' "before")


def _loo_by_default(method: str, recording: Recording, fixes: Fixes) -> bool:
    from .loo_sigma import MIN_FOLDS

    if method not in SPARSE_LOO_METHODS or _dense(fixes):
        return False
    folds = len(_fold_plan(fixes))
    return folds >= MIN_FOLDS and len(recording) * folds <= SPARSE_LOO_SAMPLE_FOLDS


def _withheld_sets(fixes: Fixes, folds: np.ndarray) -> list[np.ndarray]:
    """The fixes each fold withholds: the fold's fix alone, or — where the fixes are dense (≥ 20,
    median spacing ≤ 1 s) — every fix within GAP_S / 2 of it (never the first or last)."""
    if not _dense(fixes):
        return [np.array([k]) for k in folds]
    inner = np.arange(1, len(fixes) - 1)
    return [inner[np.abs(fixes.t[inner] - fixes.t[k]) <= GAP_S / 2] for k in folds]


def _fold_plan(fixes: Fixes) -> list[np.ndarray]:
    """The fixes each cross-validation fold withholds: each interior fix with x and y (up to 10
    spread over the recording), or the dense fixes around it (`_withheld_sets`)."""
    known = np.isfinite(fixes.position[:, :2]).all(axis=1)
    interior = np.flatnonzero(known)[1:-1]
    folds = interior if len(interior) <= 10 else interior[np.linspace(0, len(interior) - 1, 10).astype(int)]
    return _withheld_sets(fixes, folds) if len(folds) else []


def _refits(fixes: Fixes, withheld: list[np.ndarray], default_fix_sigma_m: float,
            fit: Callable[[Fixes], Solution]) -> list[Fold]:
    """Each fold's refit by `fit` (of the fixes kept) at the fixes it withheld; a NavinterpError
    when a fold cannot be fitted."""
    from .loo_sigma import fold

    out = []
    for gone in withheld:
        keep = np.ones(len(fixes), bool)
        keep[gone] = False
        out.append(fold(fit(fixes.select(keep)), fixes, gone, default_fix_sigma_m))
    return out


def _bracket(fixes: Fixes, gone: np.ndarray) -> float:
    """The distance between the kept fixes with x and y around a withheld set (m)."""
    keep = np.ones(len(fixes), bool)
    keep[gone] = False
    keep &= np.isfinite(fixes.position[:, :2]).all(axis=1)
    kt = fixes.t[keep]
    a = np.searchsorted(kt, fixes.t[gone].min()) - 1
    b = np.searchsorted(kt, fixes.t[gone].max(), side="right")
    if a < 0 or b >= len(kt):
        return float("inf")
    idx = np.flatnonzero(keep)
    return float(np.linalg.norm(fixes.position[idx[b], :2] - fixes.position[idx[a], :2]))


def cv_score(errors: np.ndarray, spacing: np.ndarray) -> float:
    """A cross-validation score that sees the rare blow-up the median hides: the mean of the median
    and the 90th percentile of the withheld errors (m), plus every metre by which an error exceeds
    the distance between the fixes around it (a path worse there than standing at either fix)."""
    beyond = np.maximum(errors - spacing, 0.0)
    return float(0.5 * (np.median(errors) + np.percentile(errors, 90)) + np.sum(beyond))


def choose(recording: Recording, fixes: Fixes, options: dict | None = None,
           scores: dict[str, float] | None = None,
           refits: dict[str, list[Fold]] | None = None) -> tuple[str, dict, str]:
    """The method `auto` picks, its options, and why. With 5 or more fixes, by cross-validation:
    each interior fix (of up to 10 spread over the recording) is withheld in turn — with dense
    fixes the GAP_S seconds around it — every candidate is fitted to the others (with those of the
    user's `options` its method takes), and the one with the smallest `cv_score` of the largest
    horizontal errors at the withheld fixes wins (median and 90th percentile, and a penalty on
    errors beyond the fixes' spacing). Otherwise by rules. `scores`, when given, is filled with
    each cross-validated candidate's `cv_score` (m), `refits` with its folds' predictions at the
    withheld fixes (`loo_sigma.Fold`: the σ's leave-one-out check)."""
    scores = {} if scores is None else scores
    options = options or {}
    cands = {n: _with_user_options(n, s, options) for n, s in candidates(recording).items()}
    withheld = _fold_plan(fixes)
    if len(fixes) >= 5 and withheld and len(recording) * len(withheld) * len(cands) <= MAX_CV_WORK:
        folds = withheld
        costly = [n for n, cap in MAX_CV_SAMPLE_FOLDS.items() if n in cands and len(recording) * len(folds) > cap]
        many = [n for n, cap in MAX_CV_FIXES.items() if n in cands and n not in costly and len(fixes) > cap]
        for name in costly + many:
            del cands[name]
        skipped = "".join(f"; {n} sat out ({len(recording)} samples × {len(folds)} folds: its fits would take "
                          f"half a minute or more; run it with --method {n})" for n in costly)
        skipped += "".join(f"; {n} sat out ({len(fixes)} fixes: a fit would take a minute or more; run it with "
                           f"--method {n})" for n in many)
        unfit = _unfit(recording, fixes, cands)
        for name in unfit:
            del cands[name]
        skipped += "".join(f"; {n} skipped (needs {m})" for n, m in unfit.items())
        spans = np.array([_bracket(fixes, gone) for gone in withheld])
        for name, spec in cands.items():
            def refit(kept: Fixes, name: str = name, spec: dict = spec) -> Solution:
                return _fit_variant(recording, kept, name, spec)

            try:
                fits = _refits(fixes, withheld, _default_fix_sigma(name, spec.get("options", {})), refit)
            except NavinterpError as e:  # the fixes left in a fold, or their geometry
                skipped += f"; {name} failed with a fix withheld ({' '.join(str(e).split())})"
                continue
            errs = [float(np.max(np.hypot(*f.error.T))) for f in fits]
            if errs and np.all(np.isfinite(errs)):
                scores[name] = cv_score(np.array(errs), spans)
                if refits is not None:
                    refits[name] = fits
        if scores:
            best = min(scores, key=lambda n: scores[n])
            table = ", ".join(f"{n} {v:.3g} m" for n, v in sorted(scores.items(), key=lambda kv: kv[1]))
            what = (f"leave-one-out over {len(folds)} withheld fixes, score of the horizontal errors" if
                    all(len(g) == 1 for g in withheld) else
                    f"{len(withheld)} withheld spans of {GAP_S:g} s of the dense fixes (a gap each), score of "
                    "their largest horizontal errors")
            what += " (mean of the median and the 90th percentile, plus the errors beyond the fixes' spacing)"
            return best, cands[best], f"{what}: {table}{skipped}"
    return _rule(recording, fixes, options)


# a smoother chosen by rule (too few fixes to cross-validate) is replaced by straight lines when its
# dead reckoning plainly failed: its forward filter missed the fixes by 10σ (NIS per row > 100), or
# its own σ grew beyond this many metres and the fixes' span (the 2006 board's strapdown: 560 m)
FAILED_NIS_PER_ROW = 100.0
FAILED_SIGMA_M = 100.0


def _unless_dead_reckoning_failed(recording, fixes, sol, reason, options):
    nis = float(sol.metadata.get("nis_per_row", np.nan))
    sigma = float(np.nanmax(np.hypot(sol.position_sigma[:, 0], sol.position_sigma[:, 1])))
    xy = fixes.position[np.isfinite(fixes.position[:, :2]).all(axis=1), :2]
    span = float(np.max(np.linalg.norm(xy[:, None] - xy[None], axis=2))) if len(xy) else 0.0
    if not (nis > FAILED_NIS_PER_ROW or sigma > max(FAILED_SIGMA_M, span)) or len(xy) < 2:
        return "smoother", {}, sol, reason
    why = (f"its forward filter missed the fixes by {np.sqrt(nis):.0f}σ (NIS per row {nis:.0f})"
           if nis > FAILED_NIS_PER_ROW else f"its σ grew to {sigma:.0f} m between fixes {span:.0f} m apart")
    line = _fit_variant(recording, fixes, "straight-line", _with_user_options("straight-line", {}, options))
    line.notes.append(f"warning: the navigation smoother's dead reckoning failed here ({why}): straight lines "
                      "between the fixes instead; more fixes would let auto cross-validate, and --method smoother "
                      "gives its path anyway")
    return "straight-line", {}, line, f"{reason}; but {why}"


def _rule(recording: Recording, fixes: Fixes, options: dict) -> tuple[str, dict, str]:
    """Too few fixes to cross-validate: the method whose model fits what the recording has; where its
    requirements fail on these data (e.g. parallel-double with fixes at 2 times), the first of the
    smoother and straight lines that can run, with the reason saying so."""
    name, spec, reason = _rule_by_model(recording, fixes, options)
    lacking = METHODS[name].requirements(recording, fixes, options)
    if lacking.ok:
        return name, spec, reason
    for fallback in RULE_FALLBACKS:
        if fallback != name and METHODS[fallback].requirements(recording, fixes, options).ok:
            return (fallback, _with_user_options(fallback, {}, options),
                    f"{reason}; but {name} needs {'; '.join(lacking.missing)}, so {fallback}")
    return name, spec, reason  # nothing runs: the named method's own error says what is missing


# the rule's fallbacks, in order, where the model's method cannot run on the fixes given
RULE_FALLBACKS = ("smoother", "straight-line")


def _rule_by_model(recording: Recording, fixes: Fixes, options: dict) -> tuple[str, dict, str]:
    imu = "gyroscope" in recording and "accelerometer" in recording
    if not _turning(recording):
        why = ("no gyroscope" if "gyroscope" not in recording
               else "the gyroscope shows no turning (95th percentile of the rate about its median < 0.2 rad/s)")
        return ("parallel-double", _with_user_options("parallel-double", {}, options),
                f"{why}: the board kept its orientation, so the parallel-board model applies")
    times = [len(np.unique(fixes.t[np.isfinite(fixes.position[:, a])])) for a in range(2)]
    if imu and "magnetometer" in recording and min(times) >= 3:
        return ("free-strapdown", _with_user_options("free-strapdown", {}, options),
                "the board turns (gyro rate > 0.2 rad/s): the gyro integrated once, its errors solved from the fixes "
                "and the compass with the accelerometer calibration")
    if imu:
        why = "no magnetometer" if "magnetometer" not in recording else "fixes at fewer than 3 distinct times"
        return ("smoother", _with_user_options("smoother", {}, options),
                f"the board turns, {why}: the navigation filter and smoother, aided by the fixes, zero velocity and "
                "the recording's other constraints")
    return ("parallel-double", _with_user_options("parallel-double", {}, options),
            "no gyroscope: the parallel-board model")


def interpolate(recording: Recording, fixes: Fixes | None, method: str = "auto", *, options: object = None,
                history: bool = True, cross_validate: bool = False, **kw_options) -> Solution:
    """The path travelled during `recording`, through `fixes`, by `method` (a `--method` name, see
    METHODS, or "auto"); the method's options (units in their names; an option it does not take is
    an error that lists the ones it does) as keywords, or as `options`: a dict, the method's typed
    options dataclass (`METHODS[name].options_type`, e.g. `SmootherOptions(imu_grade="industrial")`)
    or a list of them; keywords override `options`. Under "auto" each cross-validated candidate gets
    those of the options its method takes. This is what `navinterp run` does, step for step:

    1. fixes at the recording's edges (`navinterp.estimate.edges`): within two median sample
       intervals (at least 1 ms, at most 1 s) of the first or last sample they are taken at that sample; farther
       outside they are dropped with a note; an error only when none is left inside (or fewer than
       the method needs: its error says how many);
    2. the fit; its σ with what the model leaves out (`navinterp.estimate.uncertainty`), and —
       where auto cross-validated its choice, or a named method with `cross_validate` — scaled
       when the errors at the withheld fixes exceed the σ the refits predicted there
       (`navinterp.estimate.loo_sigma`; `cross_validate` costs a refit per fold, up to 10);
    3. for the double-integration methods (parallel-double, free-double, free-strapdown) and
       `history`: the calibration as it stood after each fix (`metadata["parameter_history"]`,
       the ongoing calibration the report plots).

    Positions in m in the fixes' frame (ENU unless `fixes.frame_name` says otherwise), times in s
    on the recording's time base.

    BLAS runs single-threaded meanwhile: the least-squares problems here are small (thousands of
    rows × hundreds of unknowns at most), and on them BLAS's threads cost more than they give — on
    a 2-core machine QR and SVD of 3600 × 200 are 1.25× faster on one thread, and the free-strapdown
    fit of a 10-minute walk is 1.5–2× faster (benchmarks/README.md). The caller's setting is restored after."""
    from .method_options import as_option_dict

    options = {**as_option_dict(options), **kw_options}
    check_inputs(recording, fixes, options)
    assert isinstance(fixes, Fixes)  # check_inputs raised otherwise
    from .edges import fixes_inside

    used, edge_notes, edges = fixes_inside(recording, fixes)
    with threadpool_limits(limits=1, user_api="blas"):
        try:
            try:
                sol = _in_pieces(recording, used, method, options, cross_validate)
                if sol is None:
                    sol = _interpolate(recording, used, method, cross_validate, **options)
            except np.linalg.LinAlgError as e:  # degenerate inputs the checks above let through
                raise NavinterpError(f"{method}: the least-squares problem broke down numerically ({e}); the "
                                     "recording or the fixes are degenerate for this method") from None
        except NavinterpError as e:
            if edges["dropped"]:  # the error is about the fixes left: say which were not
                raise type(e)(f"{e} ({edge_notes[-1]})") from None
            raise
        sol.notes[1 if method == "auto" else 0:0] = edge_notes
        gaps = gap_note(recording.t)
        if gaps is not None and "pieces" not in sol.metadata:
            sol.notes.append(f"warning: {gaps}; the path across a gap is the model's extrapolation, not measured")
        sol.metadata["fix_edges"] = edges
        if "pieces" not in sol.metadata:  # the pieces had theirs (`_in_pieces`)
            _honest_sigma(sol, recording, options)
        if history and sol.method in DOUBLE_INTEGRATION and "pieces" not in sol.metadata:
            _parameter_history(sol, recording, used, options)
    return sol


def _in_pieces(recording: Recording, fixes: Fixes, method: str, options: dict,
               cross_validate: bool = False) -> Solution | None:
    """The solution solved piece by piece between the recording's gaps (`navinterp.estimate.gaps`),
    or None when it has none to split at."""
    from .edges import fixes_inside
    from .gaps import solve_in_pieces
    from .method_options import check_options

    if method != "auto":
        if method not in METHODS:
            return None  # _interpolate names the methods there are
        check_options(method, options)

    def lacks(name: str, piece: Recording, used: Fixes, opts: dict) -> str | None:
        r = METHODS[name].requirements(piece, used, opts)
        return None if r.ok else "needs " + "; ".join(r.missing)

    def solve(piece: Recording, used: Fixes, name: str, opts: dict) -> Solution:
        sol = _interpolate(piece, used, name, cross_validate, **opts)
        _honest_sigma(sol, piece, opts)
        return sol

    return solve_in_pieces(recording, fixes, method, options, solve=solve, fixes_inside=fixes_inside, meets=lacks)


def _default_fix_sigma(method: str, options: dict) -> float:
    """The σ (m) `method` gives a fix that states none: the user's `fix_sigma_m`, else its options' default."""
    from dataclasses import MISSING, fields

    if "fix_sigma_m" in options:
        return float(options["fix_sigma_m"])
    for cls in METHODS[method.split(" (")[0]].options_type:
        for f in fields(cls):
            if f.name == "fix_sigma_m" and f.default is not MISSING:
                return float(f.default)  # type: ignore[arg-type]
    return 0.05


def _honest_sigma(sol: Solution, recording: Recording, options: dict) -> None:
    """What the model leaves out added to σ, and a warning when the residuals at the fixes are
    inconsistent with their σ (`navinterp.estimate.uncertainty`)."""
    from .loo_sigma import inflate
    from .uncertainty import account, fix_consistency

    default = _default_fix_sigma(sol.method, options)
    account(sol, recording, default)
    if "loo_sigma" in sol.metadata:  # the errors at withheld fixes, against the σ just accounted
        inflate(sol)
    check = fix_consistency(sol, default)
    if check is not None:
        sol.metadata["fix_consistency"] = {"chi2": check.chi2, "dof": check.dof, "p": check.p,
                                           "worst": list(check.worst)}
        if not check.consistent:
            sol.notes.append(check.warning())


def _parameter_history(sol: Solution, recording: Recording, fixes: Fixes, options: dict) -> None:
    """The calibration as it stood after each fix (ongoing calibration), for the report; for
    free-strapdown the accelerometer's, with the final attitude held."""
    from dataclasses import fields

    from .double_integration import DoubleIntegration, Options
    from .parameters import parameter_history

    names = {f.name for f in fields(Options)}
    di = Options(**{k: v for k, v in options.items() if k in names})
    try:
        steps = DoubleIntegration(sol.method, di).ongoing(recording, fixes, attitude=sol.attitude)
    except NavinterpError as e:
        sol.notes.append(f"no parameter history (the calibration after each fix): {e}")
        return
    sol.metadata["parameter_history"] = parameter_history(steps, np.array(sol.metadata["center_m_s2"]))


# the smallest fix standard deviation taken seriously (m): below it the weights 1/sigma^2 overflow
MIN_FIX_SIGMA_M = 1e-6
# no sensor reads beyond this in any unit navinterp takes (m/s², rad/s, µT or counts): larger values
# are corrupt, and would overflow the least-squares products
MAX_SENSOR_VALUE = 1e9
# the fewest samples any method is given (the rests, rates and integrals need a few intervals)
MIN_SAMPLES = 3
# channels the methods read sample by sample: a NaN there poisons a fit, or (the magnetometer of the
# heading methods) would be skipped without a word
_CHECKED_CHANNELS = ("accelerometer", "gyroscope", "magnetometer")


def check_inputs(recording: Recording, fixes: Fixes | None, options: dict) -> None:
    """The checks at the API's boundary, each a NavinterpError naming what is wrong: the types, a
    non-finite time or sensor sample (by its index and time), a fix sigma that is not > 1e-6 m."""
    if not isinstance(recording, Recording):
        raise NavinterpError(f"interpolate needs a Recording as its first argument, got {type(recording).__name__}")
    if fixes is None:  # a Dataset read from a file without fixes (`Dataset.fixes` is then None)
        raise NavinterpError(f"{recording.metadata.get('source', 'the recording')}: no fixes given (the file holds "
                             "none): read them from a fixes file (navinterp.read_fixes) and pass them")
    if not isinstance(fixes, Fixes):
        raise NavinterpError(f"interpolate needs Fixes as its second argument, got {type(fixes).__name__}")
    source = recording.metadata.get("source", "recording")
    t = np.asarray(recording.t, dtype=np.float64)
    bad_t = np.flatnonzero(~np.isfinite(t))
    if bad_t.size:
        raise NavinterpError(f"{source}: time not finite at sample {int(bad_t[0])}")
    if t.size < MIN_SAMPLES:
        raise NavinterpError(f"{source}: {t.size} sample{'' if t.size == 1 else 's'}; every method needs at least "
                             f"{MIN_SAMPLES} (a recording of some duration)")
    for name in _CHECKED_CHANNELS:
        if name not in recording.channels:
            continue
        data = np.asarray(recording[name].data, dtype=np.float64).reshape(len(t), -1)
        ok = np.isfinite(data).all(axis=1)
        if not ok.all():
            i = int(np.argmin(ok))
            raise NavinterpError(f"{source}: {name} not finite at sample {i} (t = {float(t[i])!r} s): "
                                 f"{data[i].tolist()}; drop or repair that sample")
        ok = (np.abs(data) <= MAX_SENSOR_VALUE).all(axis=1)
        if not ok.all():
            i = int(np.argmin(ok))
            raise NavinterpError(f"{source}: {name} at sample {i} (t = {float(t[i])!r} s) is {data[i].tolist()} "
                                 f"{recording[name].unit}, beyond ±{MAX_SENSOR_VALUE:g}: not a sensor reading")
    sigma = options.get("fix_sigma_m")
    if sigma is not None and not (np.isfinite(sigma) and sigma >= MIN_FIX_SIGMA_M):
        raise NavinterpError(f"fix_sigma_m = {sigma!r}: a standard deviation must be finite and at least "
                             f"{MIN_FIX_SIGMA_M:g} m")
    if fixes.sigma is not None:
        s = np.asarray(fixes.sigma, dtype=np.float64)
        bad = np.isfinite(s) & ~(s >= MIN_FIX_SIGMA_M) | np.isinf(s)
        if bad.any():
            i, j = np.argwhere(bad)[0]
            raise NavinterpError(f"fix {int(i)} (t = {float(fixes.t[i])!r} s): sigma {'xyz'[j]} = "
                                 f"{float(s[i, j])!r} m; a standard deviation must be finite and at least "
                                 f"{MIN_FIX_SIGMA_M:g} m")


def _interpolate(recording: Recording, fixes: Fixes, method: str, cross_validate: bool = False,
                 **options) -> Solution:
    from .method_options import accepted_options, check_options

    if method == "auto":
        taken: dict[str, list[str]] = {}  # option: the methods that take it
        for name in METHODS:
            accepted = accepted_options(name)
            for k in options if accepted is None else accepted:
                taken.setdefault(k, []).append(name)
        unknown = sorted(k for k in options if k not in taken)
        if unknown:
            raise NavinterpError(f"no method takes option {', '.join(map(repr, unknown))}; each method's options: "
                                 "navinterp.estimate.method_options.describe(name)")
        scores: dict[str, float] = {}
        refits: dict[str, list[Fold]] = {}
        name, spec, reason = choose(recording, fixes, options, scores, refits)
        sol = _fit_variant(recording, fixes, name, spec)
        if name in scores:  # the winner's cross-validation error, for calibration.json and batch summaries
            sol.metadata["cross_validation_error_m"] = scores[name]
        if name in refits:  # its σ tested at the withheld fixes (`_honest_sigma` applies it)
            _loo_check(sol, refits[name], recording, _default_fix_sigma(name, spec.get("options", {})))
        if name == "smoother" and "cross-validation" not in reason and "withheld" not in reason:
            name, spec, sol, reason = _unless_dead_reckoning_failed(recording, fixes, sol, reason, options)
        sol.method = name
        sol.notes.insert(0, f"method auto chose {name}: {reason}")
        base = name.split(" (")[0]
        for k in options:
            if base not in taken[k]:
                sol.notes.append(f"option {k!r} is not one of {base}'s; it went to the candidates that take it "
                                 f"({', '.join(taken[k])})")
        _say_unused_velocities(sol, fixes)
        _say_far_from_priors(sol)
        return sol
    if method not in METHODS:
        raise NavinterpError(f"unknown method {method!r}; methods are auto, {', '.join(METHODS)}")
    check_options(method, options)
    check_requirements(method, recording, fixes, options)
    try:
        sol = METHODS[method].fit(recording, fixes, **options)
    except TypeError as e:  # a method whose options cannot be told beforehand
        if "unexpected keyword argument" not in str(e):
            raise
        raise NavinterpError(f"{method}: {e}") from None
    sol.method = method
    if cross_validate or _loo_by_default(method, recording, fixes):
        _cross_validate(sol, recording, fixes, method, options)
    _say_unused_velocities(sol, fixes)
    _say_far_from_priors(sol)
    return sol


def _cross_validate(sol: Solution, recording: Recording, fixes: Fixes, method: str, options: dict) -> None:
    """A named method's σ tested at withheld fixes as `auto` tests its choice (`choose`'s folds):
    `metadata["loo_sigma"]`, or a note saying why there was no test."""
    withheld = _fold_plan(fixes)
    if not withheld:
        sol.notes.append("σ not cross-validated: no interior fix with x and y to withhold")
        return

    def fit(kept: Fixes) -> Solution:
        check_requirements(method, recording, kept, options)
        return METHODS[method].fit(recording, kept, **options)

    try:
        fits = _refits(fixes, withheld, _default_fix_sigma(method, options), fit)
    except NavinterpError as e:
        sol.notes.append(f"σ not cross-validated: {method} cannot be fitted with a fix withheld "
                         f"({' '.join(str(e).split())})")
        return
    _loo_check(sol, fits, recording, _default_fix_sigma(method, options))


def _loo_check(sol: Solution, fits: list[Fold], recording: Recording, default_fix_sigma_m: float) -> None:
    from .loo_sigma import check
    from .uncertainty import grade

    result = check(fits, grade(recording), default_fix_sigma_m)
    if result is not None:
        sol.metadata["loo_sigma"] = result.record()


# a parameter this many prior standard deviations from its prior's mean is not believable
FAR_FROM_PRIOR = 5.0


def _say_far_from_priors(sol: Solution) -> None:
    """A fit whose parameters left their priors far behind (an accelerometer scale of 0.2 where the
    board says 1 ± 0.05) has bent the model to the fixes: the path is not to be trusted, and the
    note says so, naming them (`metadata["far_from_prior"]`: name → prior standard deviations)."""
    far = {}
    for p in sol.parameters.values():
        if p.prior_sigma and p.prior_mean is not None and np.isfinite(p.prior_sigma):
            z = abs(p.value - p.prior_mean) / p.prior_sigma
            if z > FAR_FROM_PRIOR:
                far[p.name] = float(z)
    if far:
        worst = sorted(far, key=lambda n: far[n], reverse=True)
        named = ", ".join(f"{n} = {sol.parameters[n].value:.4g} (prior {sol.parameters[n].prior_mean:.4g} ± "
                          f"{sol.parameters[n].prior_sigma:.3g}, {far[n]:.0f}σ)" for n in worst[:4])
        sol.notes.append(f"warning: {len(far)} parameters lie more than {FAR_FROM_PRIOR:g} prior standard deviations "
                         f"from their priors ({named}{' …' if len(far) > 4 else ''}): the model does not hold for "
                         "this recording and its path is not to be trusted; compare another method or add fixes")
        sol.metadata["far_from_prior"] = far


# the methods whose model takes a fix's velocity as an equation
DOUBLE_INTEGRATION = ("parallel-double", "free-double", "free-strapdown")  # with a parameter history
USES_FIX_VELOCITY = (*DOUBLE_INTEGRATION, "smoother")


def _say_unused_velocities(sol: Solution, fixes: Fixes) -> None:
    """Nothing silently dropped: fix velocities a method's model has no place for are named."""
    if fixes.velocity is None or sol.method.split(" (")[0] in USES_FIX_VELOCITY:
        return
    n = int(np.isfinite(fixes.velocity).any(axis=1).sum())
    if n:
        sol.notes.append(f"{n} fixes state a velocity; {sol.method} does not use fix velocities "
                         f"(these do: {', '.join(USES_FIX_VELOCITY)})")
