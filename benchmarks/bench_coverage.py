"""Coverage of the path's σ: how often the truth lies within 1σ, 2σ, 3σ of the path, and the NEES
per axis (mean of (error/σ)²; 1 when σ is right), for every preset and method that runs on it.

    python benchmarks/bench_coverage.py                  # every preset, nominal and randomised, 20 seeds, real data
    python benchmarks/bench_coverage.py --quick          # 3 seeds, randomised only, no rtklib drive
    python benchmarks/bench_coverage.py --seeds 5 --presets thesis-walk stairs --methods free-strapdown
    python benchmarks/bench_coverage.py --calibrate      # the draws the defaults were set on (seeds 1000+)
    python benchmarks/bench_coverage.py --quick --cross-validate   # each method's σ tested at withheld fixes
    python benchmarks/bench_coverage.py --calibrate-smoother       # the smoother's bias walks ×1, ×3, ×10

Each simulated case runs the simulator (navinterp.sim presets), writes the log, reads it back as a
user would, fits each method to the preset's fixes (its GNSS where it has GNSS) and compares the
path and σ with the simulated truth at every sample, per axis (NaN axes skipped). "nominal" is the
preset's own error model; "randomised" draws per seed an error model the σ defaults were not set on
(`randomise`: every triad parameter's size ×⅓…×3, the bias's correlation time ×0.1…×10 and a bias
instability where the preset has none — its spectrum —, a mounting misalignment of ±2° per axis, a
time jitter of 0–2 ms, a temperature ramp of ±8 °C over the recording and a tilt drift of 0–3°
unseen by the gyro). The σ defaults (`navinterp.estimate.uncertainty.UNMODELLED`) were set with
`--calibrate`, whose draws come from seeds 1000 and up and never from the benchmark's 0–19.
The presets' reference fixes (start, end, a point passed at a known time) are the exact truth in
the simulator, declared with σ = 5 cm; here each is perturbed by N(0, σ) per axis of its declared
σ (`noisy_fixes`, seeded per seed), so that a σ that claims the fixes better than stated shows.
The GNSS presets' fixes (car, rectangle) already carry their noise and are left as they are.
`--exact-fixes` scores with the exact reference fixes (the benchmark before 2026-12-24).
Real recordings: the ms-indoor walks with every other waypoint withheld (both splits), and the
rtklib drive_0708 and walk_0827 with 30 s GNSS outages every 60 s; scored at the withheld positions.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

import navinterp
from bench_accuracy import BASELINE_SPEED, DATASETS, ms_indoor_splits, read_back
from navinterp.estimate.methods import METHODS, interpolate
from navinterp.estimate.uncertainty import coverage
from navinterp.model import Fixes
from navinterp.sim import imu as imu_models
from navinterp.sim import presets
from navinterp.sim.temperature import Ramp

NEAR_TARGET = 0.94  # --calibrate counts a row covered from 94 % within 3σ (the target is 95 %)
# --cross-validate: each method's σ tested at withheld fixes (`interpolate(cross_validate=True)`)
CROSS_VALIDATE = False
SIZE = 3.0  # each error parameter's size is multiplied by a log-uniform factor in [1/SIZE, SIZE]
# --exact-fixes: the reference fixes as the simulator writes them (the truth), not perturbed by their σ
EXACT_FIXES = False
# rows of a method run with options, as auto's candidates of that name are (`--methods "pdr (gyro heading)"`)
VARIANTS = {"pdr (gyro heading)": ("pdr", {"pdr_heading": "gyro"})}


def method_and_options(m: str) -> tuple[str, dict]:
    """The `interpolate` method and options of the benchmark's method name `m` (a METHODS name, or a
    `VARIANTS` one), the baselines' speed included."""
    name, opts = VARIANTS.get(m, (m, {}))
    return name, {**BASELINE_SPEED.get(name, {}), **opts}


def cross_validates(method: str, recording, fixes) -> bool:
    """--cross-validate, within the cost caps auto keeps to (free-strapdown sits out beyond 2·10⁶
    samples × folds or 400 fixes: 10 refits would take minutes per run)."""
    from navinterp.estimate.methods import MAX_CV_FIXES, MAX_CV_SAMPLE_FOLDS

    folds = min(10, max(len(fixes) - 2, 0))
    return CROSS_VALIDATE and len(recording) * folds <= MAX_CV_SAMPLE_FOLDS.get(method, np.inf) \
        and len(fixes) <= MAX_CV_FIXES.get(method, np.inf)


def _factor(rng: np.random.Generator, n: int | None = None):
    return np.exp(rng.uniform(-np.log(SIZE), np.log(SIZE), n))


def _triad(m: imu_models.TriadModel, rng: np.random.Generator, instability: float) -> imu_models.TriadModel:
    """A triad model with every error's size and the bias's spectrum perturbed."""
    def vec(v):
        return tuple(float(x) for x in np.asarray(v) * _factor(rng, len(v)))
    return replace(m, bias=vec(m.bias), scale_error=vec(m.scale_error), misalignment=vec(m.misalignment),
                   noise_density=m.noise_density * float(_factor(rng)),
                   bias_instability=(m.bias_instability or instability) * float(_factor(rng)),
                   bias_correlation_time=m.bias_correlation_time * float(np.exp(rng.uniform(np.log(0.1), np.log(10)))),
                   random_walk=m.random_walk * float(_factor(rng)), bias_tc=vec(m.bias_tc),
                   scale_tc=m.scale_tc * float(_factor(rng)))


def randomise(sc: presets.Scenario, rng: np.random.Generator) -> presets.Scenario:
    """The scenario with an error model drawn from `rng` (see the module's text)."""
    duration = sc.trajectory.duration
    t0 = sc.temperature(np.zeros(1))[0]
    return replace(sc, accelerometer=_triad(sc.accelerometer, rng, 5e-4 * imu_models.G),
                   gyroscope=_triad(sc.gyroscope, rng, 2e-3 * imu_models.DEG),
                   mounting_deg=tuple(float(x) for x in rng.uniform(-2.0, 2.0, 3)),
                   time_jitter_s=float(rng.uniform(0.0, 2e-3)),
                   temperature=Ramp(float(t0), float(t0 + rng.uniform(-8.0, 8.0)), 0.0, duration),
                   tilt_drift_deg=float(rng.uniform(0.0, 3.0)), tilt_drift_azimuth_deg=float(rng.uniform(0, 360)))


def noisy_fixes(fixes: Fixes, rng: np.random.Generator) -> Fixes:
    """`fixes` with every known axis moved by a draw of N(0, σ²), σ the axis's declared σ: fixes
    that carry the noise they state (the simulator's reference fixes are the exact truth)."""
    known = np.isfinite(fixes.position)
    if np.any(known & ~np.isfinite(fixes.sigma)):
        raise ValueError("noisy_fixes: a known fix axis has no declared σ to draw its noise from")
    noise = np.where(known, rng.standard_normal(fixes.position.shape) * np.where(known, fixes.sigma, 0.0), 0.0)
    return replace(fixes, position=fixes.position + noise)


def simulate(name: str, seed: int, randomised: bool, exact_fixes: bool | None = None):
    """The preset `name` at `seed` (its error model drawn when `randomised`), read back: (result,
    recording, fixes). The reference fixes carry their declared noise (seeded by `seed` alone, so
    nominal and randomised draws share it) unless `exact_fixes` (default: `--exact-fixes`); GNSS
    fixes are noisy from the simulator already."""
    sc = presets.scenario(name)
    if randomised:
        sc = randomise(sc, np.random.default_rng([seed, 18]))
    res = presets.run(sc, seed=seed)
    rec, fixes = read_back(res, bool(sc.gnss))
    if not sc.gnss and not (EXACT_FIXES if exact_fixes is None else exact_fixes):
        fixes = noisy_fixes(fixes, np.random.default_rng([seed, 18, 1]))
    return res, rec, fixes


class Rows:
    """Errors and σ pooled per (case, method); refusals counted with their first reason."""

    def __init__(self):
        self.z: dict[tuple[str, str], list[tuple[np.ndarray, np.ndarray]]] = {}
        self.refused: dict[tuple[str, str], str] = {}
        self.seconds: dict[tuple[str, str], float] = {}

    def add(self, key, err, sig, seconds: float):
        self.z.setdefault(key, []).append((err, sig))
        self.seconds[key] = self.seconds.get(key, 0.0) + seconds

    def table(self, case: str | None = None) -> list[str]:
        lines = ["| case | method | runs | samples | within 1σ | within 2σ | within 3σ | NEES x | NEES y | NEES z | "
                 "meets target |", "|---|---|---|---|---|---|---|---|---|---|---|"]
        for key in sorted(k for k in set(self.z) | set(self.refused) if case is None or k[0] == case):
            if key not in self.z:
                lines.append(f"| {key[0]} | {key[1]} | refused: {self.refused[key][:80]} | | | | | | | | |")
                continue
            err = np.vstack([e for e, _ in self.z[key]])
            sig = np.vstack([s for _, s in self.z[key]])
            c = coverage(err, sig)
            nees = c["nees"]
            assert isinstance(nees, list)
            finite = [v for v in nees if np.isfinite(v)]
            ok = c["within_3"] >= 0.95 and all(0.5 <= v <= 2.0 for v in finite)
            cells = " | ".join("" if not np.isfinite(v) else f"{v:.3g}" for v in nees)
            lines.append(f"| {key[0]} | {key[1]} | {len(self.z[key])} | {c['n']} | {c['within_1']:.1%} | "
                         f"{c['within_2']:.1%} | {c['within_3']:.1%} | {cells} | {'yes' if ok else 'no'} |")
        return lines


class Calibration:
    """For `--calibrate`: per run the error, the fit's σ (the misfit factor applied) and the variance
    of each unmodelled term at unit density (position, velocity, acceleration random walk), every
    10th sample; `scan` then tries densities on them without refitting (the conditioned variance is
    close to linear in the density's square while the process dwarfs the fixes' σ)."""

    def __init__(self):
        self.runs: list[tuple[str, str, str, np.ndarray, np.ndarray, np.ndarray]] = []  # grade, method, row, …

    def add(self, case: str, sol, rec, err: np.ndarray, default_fix_sigma: float) -> None:
        from navinterp.estimate import uncertainty as u

        if sol.method not in u.TERMS:
            return
        every = slice(None, None, 10)
        s = u.fix_sigmas(sol.fixes, default_fix_sigma)
        unit = np.full((3, len(sol.t[every]), 3), np.nan)  # term, sample, axis
        for a in range(3):
            known = np.isfinite(sol.fixes.position[:, a])
            for j, q in enumerate((u.Unmodelled(1.0, 0, 0), u.Unmodelled(0, 1.0, 0), u.Unmodelled(0, 0, 1.0))):
                unit[j, :, a] = u.unmodelled_variance(sol.t[every], sol.fixes.t[known], s[known, a], q)
        scale = u.misfit_scale(sol) if sol.method in u.SCALED_BY_MISFIT else 1.0
        base = sol.position_sigma
        if sol.method == "smoother":  # its σ with what its innovations add (the factor, the fitted walk)
            zero = {g: dict(m, smoother=u.Unmodelled()) for g, m in u.UNMODELLED.items()}
            saved, u.UNMODELLED = u.UNMODELLED, zero
            saved_default = u.SMOOTHER_DEFAULT
            u.SMOOTHER_DEFAULT = {g: (u.Unmodelled(), u.Unmodelled()) for g in saved_default}
            try:
                base, info = u.model_sigma(sol.method, u.grade(rec), sol.t, sol.position_sigma, sol.fixes,
                                           sol.metadata, default_fix_sigma)
            finally:
                u.UNMODELLED, u.SMOOTHER_DEFAULT = saved, saved_default
            # the scan's densities are the smoother's default walk (`uncertainty.SMOOTHER_DEFAULT`): only
            # on the axes its innovation fit could not fit
            fitted = info.get("innovation_fit") or {}
            for a in range(3):
                if "xyz"[a] in fitted:
                    unit[:, :, a] = 0.0
        fit_var = scale * base[every] ** 2
        if sol.method in u.MISFIT_AT_FIXES:  # the misfit at the fixes, which model_sigma adds unscaled
            for a in range(3):
                fit_var[:, a] += u.fix_misfit_variance(sol.t[every], sol.fixes, sol.residuals, s, a)
        self.runs.append((u.grade(rec), sol.method, f"{case} | {sol.method}", err[every], fit_var, scale * unit))

    def scan(self, axes: tuple[int, ...] = (0, 1), label: str = "horizontal (x, y)") -> list[str]:
        """The densities per grade and method that cover best on `axes` alone (x and y, or z: the
        unmodelled error differs between them — a drifting tilt leaks g·δθ of gravity into the
        horizontal acceleration and only g·δθ²/2 into the vertical)."""
        from itertools import product

        from navinterp.estimate.uncertainty import TERMS

        # up to what a model that plainly fails would need: 0.5 m/√s, 0.5 m/s/√s, 0.05 m/s²/√s (g·0.3°/√s)
        grid = np.concatenate([[0.0], np.geomspace(1e-4, 0.5, 24)])
        top = np.array([0.5, 0.5, 0.05])
        ax = list(axes)
        lines = []
        for g, fam in sorted({(r[0], r[1]) for r in self.runs}):
            runs = [r for r in self.runs if r[0] == g and r[1] == fam]
            keys = sorted({r[2] for r in runs})
            pooled = {k: (np.vstack([r[3][:, ax] for r in runs if r[2] == k]),
                          np.vstack([r[4][:, ax] for r in runs if r[2] == k]),
                          np.concatenate([r[5][:, :, ax] for r in runs if r[2] == k], axis=1)) for k in keys}
            best = None
            # the terms the method's model leaves out; the smoother's default (`SMOOTHER_DEFAULT`): the
            # velocity walk, the one its innovation fit keeps where it has innovations (the rtklib drive)
            terms = (1,) if fam == "smoother" else TERMS[fam]
            for qs in product(*[grid[grid <= top[tm]] for tm in terms]):
                dens = np.zeros(3)
                dens[list(terms)] = qs
                met = covered = 0
                logs = []
                for err, fit_var, unit in pooled.values():
                    c = coverage(err, np.sqrt(fit_var + np.tensordot(dens**2, unit, 1)))
                    nees = [v for v in c["nees"] if np.isfinite(v)]  # type: ignore[union-attr]
                    covered += c["within_3"] >= NEAR_TARGET
                    met += c["within_3"] >= 0.95 and all(0.5 <= v <= 2 for v in nees)
                    logs += [abs(np.log(v)) for v in nees if v > 0]
                # the most rows covered, then the NEES nearest 1: one row at 94.6 % is not worth
                # a σ ten times too large on the others
                score = (covered, -float(np.median(logs)) if logs else 0.0, met)
                if best is None or score > best[0]:
                    best = (score, dens.copy())
            assert best is not None
            (covered, neg, met), dens = best
            lines.append(f"{g} {fam} {label}: Unmodelled({', '.join(f'{v:.3g}' for v in dens)}) (position m/√s, "
                         f"velocity m/s/√s, acceleration m/s²/√s): {covered}/{len(keys)} rows ≥ {NEAR_TARGET:.0%} "
                         f"within 3σ, {met} also NEES 0.5–2; median |ln NEES| {-neg:.2f}")
        return lines


# --calibrate-smoother: the factors tried on the grades' bias random walks (accelerometer, gyro): the
# process noise for what the 15-state model leaves out (a bias that wanders or follows a temperature
# ramp, a tilt that drifts unseen by the gyro)
SMOOTHER_FACTORS = (1.0, 3.0, 10.0)


def calibrate_smoother(names, seeds) -> list[str]:
    """The smoother's coverage per IMU grade with its bias random walks scaled by each pair of
    `SMOOTHER_FACTORS`, on randomised draws of `seeds` (1000 and up: never the benchmark's): per
    grade and pair, the rows ≥ NEAR_TARGET within 3σ, those that also have NEES 0.5–2 per axis, and
    the median |ln NEES|. Each case is simulated once and refitted per pair."""
    from navinterp.estimate import navigation_filter as nf
    from navinterp.estimate.uncertainty import grade

    nominal = dict(nf.IMU_GRADES)
    cases = []
    for seed in seeds:
        for name in names:
            res, rec, fixes = simulate(name, seed, True)
            cases.append((name, grade(rec), rec, fixes, res.truth.p,
                          res.scenario.magnetometer.earth.declination_deg))
        print(f"  seed {seed} simulated", file=sys.stderr, flush=True)
    lines = []
    summary: dict[str, list[tuple]] = {}
    for fa in SMOOTHER_FACTORS:
        for fg in SMOOTHER_FACTORS:
            for g, base in nominal.items():
                nf.IMU_GRADES[g] = replace(base, accel_bias_walk=fa * base.accel_bias_walk,
                                           gyro_bias_walk=fg * base.gyro_bias_walk)
            pooled: dict[tuple[str, str], list[tuple[np.ndarray, np.ndarray]]] = {}
            for name, g, rec, fixes, truth, declination in cases:
                try:
                    sol = interpolate(rec, fixes, "smoother", history=False, declination_deg=declination)
                except navinterp.NavinterpError:
                    continue
                pooled.setdefault((g, name), []).append((sol.position - truth, sol.position_sigma))
            for g in sorted({k[0] for k in pooled}):
                covered = met = 0
                logs = []
                keys = sorted(k for k in pooled if k[0] == g)
                for k in keys:
                    c = coverage(np.vstack([e for e, _ in pooled[k]]), np.vstack([s for _, s in pooled[k]]))
                    nees = [v for v in c["nees"] if np.isfinite(v)]  # type: ignore[union-attr]
                    covered += c["within_3"] >= NEAR_TARGET
                    met += c["within_3"] >= 0.95 and all(0.5 <= v <= 2 for v in nees)
                    logs += [abs(np.log(v)) for v in nees if v > 0]
                summary.setdefault(g, []).append((covered, -float(np.median(logs)), met, fa, fg, len(keys)))
                lines.append(f"{g} accel bias walk ×{fa:g}, gyro bias walk ×{fg:g}: {covered}/{len(keys)} rows ≥ "
                             f"{NEAR_TARGET:.0%} within 3σ, {met} also NEES 0.5–2; median |ln NEES| "
                             f"{float(np.median(logs)):.2f}")
            print(f"  factors {fa:g}, {fg:g} done", file=sys.stderr, flush=True)
    nf.IMU_GRADES.update(nominal)
    for g, rows in sorted(summary.items()):
        covered, neg, met, fa, fg, n = max(rows)  # the most rows covered, then the NEES nearest 1
        lines.append(f"best for {g}: accel bias walk ×{fa:g}, gyro bias walk ×{fg:g} ({covered}/{n} rows, "
                     f"median |ln NEES| {-neg:.2f})")
    return lines


def run_sims(rows: Rows, names, methods, seeds, variants, calibration: Calibration | None = None,
             partial: str | None = None):
    """Seed by seed over every case, so that a run stopped early has every row at fewer seeds; the
    table so far is rewritten to `partial` after each seed."""
    for i, seed in enumerate(seeds):
        for name in names:
            for variant in variants:
                res, rec, fixes = simulate(name, seed, variant == "randomised")
                for m in methods:
                    mm, opts = method_and_options(m)
                    if m in ("free-strapdown", "smoother"):  # the simulated field's declination, as a user gives it
                        opts["declination_deg"] = res.scenario.magnetometer.earth.declination_deg
                    key = (f"{name} {variant}", m)
                    started = time.perf_counter()
                    try:
                        sol = interpolate(rec, fixes, mm, history=False,
                                          cross_validate=cross_validates(mm, rec, fixes), **opts)
                    except navinterp.NavinterpError as e:
                        rows.refused.setdefault(key, " ".join(str(e).split()))
                        continue
                    rows.add(key, sol.position - res.truth.p, sol.position_sigma, time.perf_counter() - started)
                    if calibration is not None:
                        from navinterp.estimate.methods import _default_fix_sigma

                        calibration.add(key[0], sol, rec, sol.position - res.truth.p, _default_fix_sigma(mm, opts))
                print(f"  {name} {variant} seed {seed} done", file=sys.stderr, flush=True)
        if partial:
            Path(partial).write_text(f"after {i + 1} seeds\n" + "\n".join(rows.table()) + "\n", encoding="utf-8")


def ms_indoor(rows: Rows, methods):
    for walk, split, recording, use, withheld in ms_indoor_splits():
        for m in methods:
            key = ("ms-indoor (withheld waypoints)", m)
            mm, opts = method_and_options(m)
            started = time.perf_counter()
            try:
                sol = interpolate(recording, use, mm, history=False,
                                  cross_validate=cross_validates(mm, recording, use), **opts)
            except navinterp.NavinterpError as e:
                rows.refused.setdefault(key, " ".join(str(e).split()))
                continue
            err = sol.position_at(withheld.t) - withheld.position
            sig = np.column_stack([np.interp(withheld.t, sol.t, sol.position_sigma[:, a]) for a in range(3)])
            err[:, 2] = np.nan  # the waypoints are on a floor plan: their z is not a measurement
            rows.add(key, err, sig, time.perf_counter() - started)
        print(f"  ms-indoor {walk} split {split} done", file=sys.stderr, flush=True)


RTKLIB = {"drive_0708": ("imu_1934.csv", "gnss_1934_sf.pos"), "walk_0827": ("imu_1730.csv", "gnss_1730_sf.pos")}


def drive(rows: Rows, methods, length: float = 30.0, spacing: float = 60.0, name: str = "drive_0708"):
    folder = DATASETS / "rtklib-gnss-imu" / name
    rec = navinterp.read(folder / RTKLIB[name][0]).recording
    full = navinterp.read_fixes(folder / RTKLIB[name][1], recording=rec)
    full = full.select((full.t >= rec.t[0]) & (full.t <= rec.t[-1]))
    start = full.t[0] + 60.0
    while start + length <= min(full.t[-1] - 5.0, rec.t[-1]):
        gone = (full.t > start) & (full.t < start + length)
        for m in methods:
            key = (f"rtklib {name} ({length:g} s outages)", m)
            mm, opts = method_and_options(m)
            started = time.perf_counter()
            try:
                kept = full.select(~gone)
                sol = interpolate(rec, kept, mm, history=False, cross_validate=cross_validates(mm, rec, kept),
                                  **opts)
            except navinterp.NavinterpError as e:
                rows.refused.setdefault(key, " ".join(str(e).split()))
                continue
            at = full.t[gone] - float(sol.metadata.get("time_offset_s", 0.0))
            est = np.column_stack([np.interp(at, sol.t, sol.position[:, a]) for a in range(3)])
            sig = np.column_stack([np.interp(at, sol.t, sol.position_sigma[:, a]) for a in range(3)])
            rows.add(key, est - full.position[gone], sig, time.perf_counter() - started)
        start += spacing
        print(f"  {name} window at {start - spacing:.0f} s done", file=sys.stderr, flush=True)


def main() -> None:
    global CROSS_VALIDATE, EXACT_FIXES
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=None, help="seeds per simulated case (20; --quick 3)")
    ap.add_argument("--quick", action="store_true", help="3 seeds, randomised error models only, no drive")
    ap.add_argument("--scan", metavar="RUNS.pickle", default=None,
                    help="scan the runs a --calibrate kept again, without refitting")
    ap.add_argument("--calibrate", metavar="RUNS.pickle", default=None,
                    help="the draws the defaults were set on (seeds 1000+), fitted with the fit σ alone; prints "
                         "the densities per grade and method that cover best, and keeps the runs in the file")
    ap.add_argument("--presets", nargs="*", default=None, help=f"of {', '.join(presets.PRESETS)}")
    ap.add_argument("--methods", nargs="*", default=None,
                    help=f"of auto, {', '.join(METHODS)}, {', '.join(repr(v) for v in VARIANTS)} (default: all but "
                         "auto and the variants, and auto on ms-indoor)")
    ap.add_argument("--no-real", action="store_true", help="simulations only")
    ap.add_argument("--partial", metavar="FILE", default=None, help="rewrite the table so far here after each seed")
    ap.add_argument("--real-only", action="store_true", help="the real recordings only")
    ap.add_argument("--exact-fixes", action="store_true",
                    help="the simulated reference fixes exact (the truth, declared σ 5 cm) instead of perturbed "
                         "by their declared σ (the benchmark before 2026-12-24)")
    ap.add_argument("--fit-sigma-only", action="store_true",
                    help="σ as the fits give it, without what the models leave out (the σ before issue 18)")
    ap.add_argument("--cross-validate", action="store_true",
                    help="each method cross-validated (a refit per withheld fix, up to 10) and its σ scaled where "
                         "the withheld errors exceed it (navinterp.estimate.loo_sigma), as auto does for its choice")
    ap.add_argument("--calibrate-smoother", action="store_true",
                    help="the smoother's coverage with its grades' bias random walks scaled ×1, ×3, ×10 (seeds 1000+, "
                         "randomised; --seeds, --presets)")
    ap.add_argument("--no-innovation-fit", action="store_true",
                    help="the smoother's σ scaled by its pooled NIS alone, without the fit to its forward innovations "
                         "(the σ before it; navinterp.estimate.uncertainty.INNOVATION_FIT)")
    a = ap.parse_args()
    EXACT_FIXES = a.exact_fixes
    if a.no_innovation_fit:
        from navinterp.estimate import uncertainty

        uncertainty.INNOVATION_FIT = False
    if a.scan:
        import pickle

        kept = Calibration()
        with open(a.scan, "rb") as f:
            kept.runs = pickle.load(f)
        print("\n".join(kept.scan((0, 1), "horizontal (x, y)") + kept.scan((2,), "vertical (z)")))
        return
    if a.calibrate_smoother:
        n = a.seeds or 3
        print("\n".join(calibrate_smoother(a.presets or list(presets.PRESETS), range(1000, 1000 + n))))
        return
    CROSS_VALIDATE = a.cross_validate
    if a.fit_sigma_only or a.calibrate:
        from navinterp.estimate import uncertainty

        uncertainty.account = lambda *args, **kwargs: None  # type: ignore[assignment]
    n = a.seeds or (3 if a.quick else 20)
    seeds = range(1000, 1000 + n) if a.calibrate else range(n)
    methods = a.methods or list(METHODS)
    variants = ["randomised"] if (a.quick or a.calibrate) else ["nominal", "randomised"]
    rows = Rows()
    started = time.perf_counter()
    calibration = Calibration() if a.calibrate else None
    if not a.real_only:
        run_sims(rows, a.presets or list(presets.PRESETS), methods, seeds, variants, calibration, a.partial)
    if not (a.no_real or a.calibrate):
        # auto as a user gets it: its choice's σ with the leave-one-out test of its cross-validation
        # (on ms-indoor seconds; on the drive its smoother refits would take an hour)
        ms_indoor(rows, methods + (["auto"] if a.methods is None else []))
        if not a.quick:  # free-strapdown's fits on 2000 RTK epochs take a minute or more each
            for name in RTKLIB:
                drive(rows, [m for m in methods if m not in ("free-strapdown", "auto")], name=name)
    print(f"coverage of σ, {n} seeds{' (calibration draws)' if a.calibrate else ''}; target: ≥ 95 % within 3σ "
          f"and NEES per axis 0.5–2 ({time.perf_counter() - started:.0f} s)")
    print("\n".join(rows.table()))
    if calibration is not None:
        import pickle

        with open(a.calibrate, "wb") as f:  # the runs, to scan again without refitting
            pickle.dump(calibration.runs, f)
        print("\nthe densities that cover best (fit σ alone above), horizontal and vertical apart:")
        print("\n".join(calibration.scan((0, 1), "horizontal (x, y)") + calibration.scan((2,), "vertical (z)")))


if __name__ == "__main__":
    main()
