"""What each method needs of a recording and its fixes, told before fitting: the channels and fix
counts the method's own code checks (`double_integration.check_fixes`, `baselines.horizontal_fixes`,
the channel checks of `orient`, the heading and speed resolution, the smoother's preparation), as
sentences. `Requirements.missing` names what is missing ("a gyroscope channel", "fixes at 3 or more
distinct times on x (2 given)"); `can_do_without` what the method does in the absence of something
it would otherwise use ("no magnetometer: …"). A fit can still fail on the fixes' geometry (fixes
too close in time, a board that did not move): these checks are the counts, not the conditioning.

Each function takes the method's options as `run`/`interpolate` pass them (the option dataclass's
fields plus the registered function's own keywords: `heading`, `attitude`, `speed_values`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import Fixes, Recording

AXES = ("x", "y", "z")


@dataclass(frozen=True)
class Requirements:
    """`missing`: sentences of what the method needs and the data lacks (empty: it can run);
    `can_do_without`: sentences of what it does without, and how."""

    missing: tuple[str, ...] = ()
    can_do_without: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        """True when nothing is missing."""
        return not self.missing


def unstated(recording: Recording, fixes: Fixes, options: dict | None = None) -> Requirements:
    """A method that states no requirements: nothing known to be missing (its fit tells)."""
    return Requirements()


def _channels(recording: Recording, names: tuple[str, ...], why: str = "") -> list[str]:
    return [f"{'an' if n[0] in 'aeiou' else 'a'} {n} channel{why}" for n in names if n not in recording]


def _at(times: np.ndarray) -> str:
    return (": " + ", ".join(f"{v:g} s" for v in times)) if len(times) else ""


def _distinct_per_axis(fixes: Fixes, needed: int, why: str = "") -> list[str]:
    """`check_fixes`: every axis with a coordinate needs fixes at `needed` distinct times (axes
    short of them at the same times in one sentence)."""
    short: dict[tuple[float, ...], list[str]] = {}
    any_axis = False
    for a, name in enumerate(AXES):
        known = np.isfinite(fixes.position[:, a])
        if not known.any():
            continue
        any_axis = True
        times = np.unique(fixes.t[known])
        if len(times) < needed:
            short.setdefault(tuple(times.tolist()), []).append(name)
    if not any_axis:
        return ["a fix with a coordinate"]
    return [f"fixes at {needed} or more distinct times on {', '.join(axes)} ({len(times)} given{_at(np.array(times))})"
            f"{why}" for times, axes in short.items()]


def _horizontal(fixes: Fixes, needed: int) -> list[str]:
    """`horizontal_fixes`: fixes with both x and y at `needed` distinct times."""
    both = np.isfinite(fixes.position[:, 0]) & np.isfinite(fixes.position[:, 1])
    times = np.unique(fixes.t[both])
    if len(times) < needed:
        return [f"fixes with both x and y at {needed} or more distinct times ({len(times)} given{_at(times)})"]
    return []


def _pick(options: dict, cls) -> object:
    from dataclasses import fields

    names = {f.name for f in fields(cls)}
    return cls(**{k: v for k, v in options.items() if k in names})


def _double(recording: Recording, fixes: Fixes, options: dict, channels: tuple[str, ...]) -> list[str]:
    """Double integration's channels and its fix count: 3 distinct times per axis when the
    recording starts at rest (detected or `start_at_rest`), else 4."""
    missing = _channels(recording, channels)
    if "accelerometer" not in recording:
        return missing
    from .fix_checks import detect_rest

    at_rest = options.get("start_at_rest")
    at_rest = detect_rest(recording) if at_rest is None else bool(at_rest)
    why = "" if at_rest else " — 4, not 3, as the recording does not start at rest: its start velocity is unknown too"
    return missing + _distinct_per_axis(fixes, 3 if at_rest else 4, why)


_NO_MAG_ATTITUDE = "no magnetometer: the attitude filter on the gyroscope and accelerometer alone (its heading " \
                   "relative to the start)"


def parallel_double(recording: Recording, fixes: Fixes, options: dict | None = None) -> Requirements:
    """parallel-double: an accelerometer; fixes per axis at 3 distinct times (4 not starting at rest)."""
    return Requirements(tuple(_double(recording, fixes, options or {}, ("accelerometer",))))


def free_double(recording: Recording, fixes: Fixes, options: dict | None = None) -> Requirements:
    """free-double: as parallel-double, plus the gyroscope for the attitude (unless `attitude` is given)."""
    options = options or {}
    if options.get("attitude") is not None:
        return Requirements(tuple(_double(recording, fixes, options, ("accelerometer",))))
    missing = _double(recording, fixes, options, ("accelerometer", "gyroscope"))
    without = () if "magnetometer" in recording else (_NO_MAG_ATTITUDE,)
    return Requirements(tuple(missing), without)


def free_strapdown(recording: Recording, fixes: Fixes, options: dict | None = None) -> Requirements:
    """free-strapdown: as free-double; the magnetometer when `compass=True`."""
    options = options or {}
    missing = _double(recording, fixes, options, ("accelerometer", "gyroscope"))
    without: tuple[str, ...] = ()
    if "magnetometer" not in recording:
        if options.get("compass") is True:
            missing.append("a magnetometer channel (compass=True)")
        else:
            without = ("no magnetometer: no compass equations; the heading from the gyro and the fixes alone",)
    return Requirements(tuple(missing), without)


def _heading_fix_count(fixes: Fixes, options: dict) -> list[str]:
    """The heading methods: fixes with x and y at max(2, ⌈unknowns without a prior / 2⌉) times."""
    from .heading_integration import HeadingIntegration, HeadingOptions, _names

    o = _pick(options, HeadingOptions)
    assert isinstance(o, HeadingOptions)
    _, sigma = HeadingIntegration(o)._prior(_names(o.speed, o.current))
    free = int(np.sum(~np.isfinite(sigma)))
    return _horizontal(fixes, max(2, -(-free // 2)))


def _speed_channel_missing(recording: Recording, channel: str) -> list[str]:
    """A speed channel, or for "depth-rate" (the speed from the depth rate) a depth channel and an
    accelerometer."""
    if channel == "depth-rate":
        return _channels(recording, ("depth", "accelerometer"), " (for the depth-rate speed)")
    return [] if channel in recording else [f"a {channel!r} channel in m/s"]


def _heading_speed(recording: Recording, options: dict) -> list[str]:
    speed = options.get("speed", "constant")
    if speed == "channel" and options.get("speed_values") is None:
        ch = options.get("speed_channel", "speed")
        return [f"{m} (speed='channel'; or speed_values)" for m in _speed_channel_missing(recording, ch)]
    if speed == "accelerometer":
        return _channels(recording, ("accelerometer",), " (speed='accelerometer')")
    return []


def parallel_heading(recording: Recording, fixes: Fixes, options: dict | None = None) -> Requirements:
    """parallel-heading: a heading (compass or gyro, with the accelerometer), a speed, fixes with x and y."""
    options = options or {}
    missing: list[str] = []
    without: tuple[str, ...] = ()
    if options.get("heading") is None:
        if "magnetometer" in recording:
            missing += _channels(recording, ("accelerometer",), " (for the compass's tilt)")
        elif "gyroscope" in recording:
            missing += _channels(recording, ("accelerometer",), " (for the gyro's heading)")
            without = ("no magnetometer: the gyro's heading, relative to the start, its offset solved from the fixes",)
        else:
            missing.append("a magnetometer or a gyroscope channel (for the heading), or a given heading")
    missing += _heading_speed(recording, options)
    missing += _heading_fix_count(fixes, options)
    return Requirements(tuple(dict.fromkeys(missing)), without)


def free_heading(recording: Recording, fixes: Fixes, options: dict | None = None) -> Requirements:
    """free-heading: the attitude's channels (unless `attitude` or `heading` is given), a speed, fixes."""
    options = options or {}
    missing: list[str] = []
    without: tuple[str, ...] = ()
    if options.get("attitude") is None and options.get("heading") is None:
        missing += _channels(recording, ("accelerometer", "gyroscope"), " (for the attitude)")
        if "magnetometer" not in recording:
            without = (_NO_MAG_ATTITUDE + "; the heading offset solved from the fixes",)
    missing += _heading_speed(recording, options)
    missing += _heading_fix_count(fixes, options)
    return Requirements(tuple(dict.fromkeys(missing)), without)


def smoother(recording: Recording, fixes: Fixes, options: dict | None = None) -> Requirements:
    """smoother: a gyroscope, an accelerometer and 1 fix with a position."""
    options = options or {}
    missing = _channels(recording, ("gyroscope", "accelerometer"))
    if not np.isfinite(fixes.position).any(axis=1).any():
        missing.append("a fix with a position (0 given)")
    without: tuple[str, ...] = ()
    if "magnetometer" not in recording:
        if options.get("magnetometer") == "on":
            missing.append("a magnetometer channel (magnetometer='on')")
        else:
            without = ("no magnetometer: heading by hypotheses, resolved by the fixes",)
    return Requirements(tuple(missing), without)


def straight_line(recording: Recording, fixes: Fixes, options: dict | None = None) -> Requirements:
    """straight-line: a fix time per axis it estimates; no channel."""
    return Requirements(tuple(_distinct_per_axis(fixes, 1)),
                        ("no sensor channel: straight lines between the fixes, linear in time",))


def _dead_reckoning(recording: Recording, fixes: Fixes, options: dict, relative_heading: bool) -> Requirements:
    """fit-tracks (absolute heading) and gundog (a rotation per segment absorbs the heading's offset)."""
    missing: list[str] = []
    without: tuple[str, ...] = ()
    source = options.get("heading_source", "compass")
    if options.get("heading") is None:
        if source == "compass" and relative_heading and "magnetometer" not in recording:
            source = "gyro"
            without = ("no magnetometer: the gyro's heading, relative to the start (each segment's rotation "
                       "absorbs its offset)",)
        if source == "gyro" and relative_heading:
            missing += _channels(recording, ("gyroscope", "accelerometer"), " (for the gyro's heading)")
        elif source == "compass":
            missing += _channels(recording, ("magnetometer", "accelerometer"), " (for the compass heading)")
    channel = options.get("speed_channel", "speed")
    lacking = _speed_channel_missing(recording, channel)
    if options.get("speed_values") is None and lacking and options.get("speed_m_s") is None:
        missing.append(f"{' and '.join(lacking)} or a constant speed (speed_m_s, --speed)")
    missing += _horizontal(fixes, 2)
    return Requirements(tuple(missing), without)


def fit_tracks(recording: Recording, fixes: Fixes, options: dict | None = None) -> Requirements:
    """fit-tracks: a compass heading (or a given one), a speed, fixes with x and y at 2 times."""
    return _dead_reckoning(recording, fixes, options or {}, relative_heading=False)


def gundog(recording: Recording, fixes: Fixes, options: dict | None = None) -> Requirements:
    """gundog: a compass or gyro heading (or a given one), a speed, fixes with x and y at 2 times."""
    return _dead_reckoning(recording, fixes, options or {}, relative_heading=True)


def pdr(recording: Recording, fixes: Fixes, options: dict | None = None) -> Requirements:
    """pdr: an accelerometer (steps) and a gyroscope (heading) unless a heading is given; the
    magnetometer is used where present; fixes with x and y at 2 times."""
    options = options or {}
    missing = _channels(recording, ("accelerometer",), " (for the steps)")
    without: tuple[str, ...] = ()
    if options.get("heading") is None and options.get("attitude") is None:
        missing += _channels(recording, ("gyroscope",), " (for the heading)")
        if "magnetometer" not in recording and options.get("pdr_heading", "fused") == "fused":
            without = ("no magnetometer: the gyro's heading alone, relative to the start (each segment's rotation "
                       "absorbs its offset)",)
    return Requirements(tuple(missing + _horizontal(fixes, 2)), without)
