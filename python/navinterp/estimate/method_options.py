"""Which options each method takes, so that an option a method does not take is an error naming
the method and its valid options (not a `TypeError` from deep inside), and so that `auto` can pass
the user's options to the cross-validation candidates that take them.

A method's options are the keyword parameters of its registered function (`attitude`, `heading`,
`speed_values`, …) plus the fields of the options dataclasses it builds from `**options`
(each `Method`'s `options_type`, imported when asked: those modules load scipy)."""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from dataclasses import fields, is_dataclass

from ..errors import NavinterpError


def accepted_options(method: str) -> dict[str, object] | None:
    """Option name -> default of `method` (a name in METHODS); None when they cannot be told (a
    registered function taking `**options` whose Method states no `option_specs`)."""
    from .methods import METHODS

    params = inspect.signature(METHODS[method].fit).parameters
    out: dict[str, object] = {}
    open_ended = False
    for i, (name, p) in enumerate(params.items()):
        if p.kind is inspect.Parameter.VAR_KEYWORD:
            open_ended = True
        elif i >= 2 and p.kind in (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY):
            out[name] = p.default
    if open_ended:
        if not METHODS[method].option_specs:
            return None
        for cls in METHODS[method].options_type:
            for f in fields(cls):
                out.setdefault(f.name, f.default)
    return out


def describe(method: str) -> str:
    """`name=default, …` of a method's options, for messages."""
    opts = accepted_options(method)
    if opts is None:
        return "(not stated)"
    return ", ".join(f"{k}={v!r}" if v is not inspect.Parameter.empty else k for k, v in sorted(opts.items()))


def check_options(method: str, options: dict) -> None:
    """An error naming `method` and its valid options when `options` holds one it does not take."""
    opts = accepted_options(method)
    if opts is None:
        return
    unknown = sorted(k for k in options if k not in opts)
    if unknown:
        raise NavinterpError(f"{method} takes no option {', '.join(map(repr, unknown))}; its options are: "
                             f"{describe(method)}")


def options_for(method: str, options: dict) -> dict:
    """The part of `options` that `method` takes (all of them when that cannot be told)."""
    opts = accepted_options(method)
    return dict(options) if opts is None else {k: v for k, v in options.items() if k in opts}


def as_option_dict(options: object) -> dict:
    """`options` as the keyword options `interpolate` takes: None → {}; a mapping → a copy; an
    options dataclass instance (e.g. `SmootherOptions(imu_grade="industrial")`, a method's
    `options_type`) → its fields; a list or tuple of them → their fields together (a field given
    twice with different values is an error)."""
    if options is None:
        return {}
    if isinstance(options, Mapping):
        return dict(options)
    if is_dataclass(options) and not isinstance(options, type):
        return {f.name: getattr(options, f.name) for f in fields(options)}
    if isinstance(options, list | tuple):
        out: dict = {}
        for part in options:
            for k, v in as_option_dict(part).items():
                if k in out and out[k] is not v and out[k] != v:
                    raise NavinterpError(f"option {k!r} given twice with different values ({out[k]!r}, {v!r})")
                out[k] = v
        return out
    raise NavinterpError(f"options must be a dict, an options dataclass (a method's options_type) or a list of "
                         f"them, got {type(options).__name__}")
