"""``--solver KEY=VALUE`` options: parsed and checked once, for the ``g4g`` command line and the
scripts of ``experiments/``.

    from g4g_torch.solver.options import parse_options, solver_cfg
    opts = parse_options(["tune_malloc=false", "T=5"], "--solver")    # {"tune_malloc": False, "T": 5}
    cfg = solver_cfg(opts, "--solver", method="player1")              # a GraspSolverCfg

Values are JSON where they parse as JSON (``true``, ``5``, ``1e-3``, ``null``),
else the string itself (``dtype=float64``). :func:`solver_cfg` checks every key against the
fields of :class:`~g4g_torch.solver.config.GraspSolverCfg` and every value against the field's
type annotation (read from the dataclass, so fields added or removed there need no change
here), and names the key and value of the first it refuses.
"""
from __future__ import annotations

import dataclasses
import json
import typing
from typing import Dict, Iterable, Optional

__all__ = ["parse_options", "solver_cfg", "check_value"]


def parse_options(items: Optional[Iterable[str]], flag: str = "--solver") -> Dict[str, object]:
    """``KEY=VALUE`` strings to a dict (values parsed as JSON where they are, else kept as strings).

    ValueError, naming ``flag`` and the item, for an item without ``=``, an empty key or a key
    given twice."""
    out: Dict[str, object] = {}
    for it in items or []:
        if not isinstance(it, str) or "=" not in it:
            raise ValueError(f"{flag} {it!r}: expected KEY=VALUE")
        k, v = it.split("=", 1)
        k = k.strip()
        if not k:
            raise ValueError(f"{flag} {it!r}: the key before '=' is empty")
        if k in out:
            raise ValueError(f"{flag} {k}: given twice ({k}={out[k]!r} and {it!r})")
        try:
            out[k] = json.loads(v)
        except json.JSONDecodeError:
            out[k] = v
    return out


def _describe(tp) -> str:
    if tp is type(None):
        return "null"
    origin = typing.get_origin(tp)
    if origin is typing.Union:
        return " or ".join(_describe(a) for a in typing.get_args(tp))
    names = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}
    return names.get(tp, getattr(tp, "__name__", str(tp)))


_MISMATCH = object()


def _coerce(value, tp):
    """``value`` as type ``tp`` (ints accepted for floats), or _MISMATCH."""
    if tp is typing.Any:
        return value
    if tp is type(None):
        return None if value is None else _MISMATCH
    origin = typing.get_origin(tp)
    if origin is typing.Union:
        for a in typing.get_args(tp):
            v = _coerce(value, a)
            if v is not _MISMATCH:
                return v
        return _MISMATCH
    if tp is bool:
        return value if isinstance(value, bool) else _MISMATCH
    if tp is int:
        return value if isinstance(value, int) and not isinstance(value, bool) else _MISMATCH
    if tp is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        return float(value) if ok else _MISMATCH
    if tp is str:
        return value if isinstance(value, str) else _MISMATCH
    if isinstance(tp, type):
        return value if isinstance(value, tp) else _MISMATCH
    return value  # an annotation this check does not know: left to the dataclass


def check_value(cls, key: str, value, flag: str = "--solver"):
    """``value`` checked (and converted: int -> float) against the annotation of
    field ``key`` of dataclass ``cls``; ValueError naming ``flag``, the key and the value."""
    hints = typing.get_type_hints(cls)
    v = _coerce(value, hints.get(key, typing.Any))
    if v is _MISMATCH:
        raise ValueError(f"{flag} {key}={value!r}: {key} must be {_describe(hints[key])}, "
                         f"got {type(value).__name__} {value!r}")
    return v


def solver_cfg(options: Optional[Dict[str, object]] = None, flag: str = "--solver", **fixed):
    """A :class:`~g4g_torch.solver.GraspSolverCfg` from ``options`` (e.g. :func:`parse_options`'s
    dict) and the caller's ``fixed`` fields (those its own flags set, e.g. ``method``).

    Refused, with a ValueError naming ``flag``, the key and the value: a key that is no field of
    GraspSolverCfg, a key among ``fixed`` (its own flag sets it), a value of the wrong type for
    the field's annotation, and a value the config itself rejects."""
    from g4g_torch.solver.config import GraspSolverCfg

    options = dict(options or {})
    names = [f.name for f in dataclasses.fields(GraspSolverCfg) if f.init]
    settable = sorted(set(names) - set(fixed))
    kw = {}
    for k, v in options.items():
        if k in fixed:
            raise ValueError(f"{flag} {k}={v!r}: {k!r} is set by its own option here (to {fixed[k]!r}); "
                             f"give it there")
        if k not in names:
            raise ValueError(f"{flag} {k}={v!r}: {k!r} is not a GraspSolverCfg field to set here; "
                             f"fields: {', '.join(settable)}")
        kw[k] = check_value(GraspSolverCfg, k, v, flag)
    bad_fixed = [k for k in fixed if k not in names]
    if bad_fixed:  # a caller's mistake (or a field that was removed), not the user's
        raise ValueError(f"{bad_fixed[0]!r} is not a GraspSolverCfg field")
    try:
        return GraspSolverCfg(**fixed, **kw)
    except (TypeError, ValueError) as e:  # a value the config's own checks refuse (e.g. T=0)
        if not kw:
            raise
        given = " ".join(f"{k}={v!r}" for k, v in options.items())
        raise ValueError(f"{flag} {given}: {e}") from None
